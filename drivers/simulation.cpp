#include "drivers/simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <unordered_set>

#include "bdem/version.hpp"

namespace bdem {

namespace {
/// State of one traced particle, sent to rank 0.
struct TraceParticle {
  Gid id;
  double x, y, r, vx, vy, w, fx, fy, tq;
};
/// State of one traced pair, sent to rank 0 by the owner of its lower id.
struct TracePair {
  PairKey key;
  double un, us, fn, fs;
  std::int32_t bonded;
};
}  // namespace

Simulation::Simulation(const Scene& scene, const Comm& comm)
    : scene_(scene),
      comm_(comm),
      domain_(comm,
              DomainOptions{scene.parallel.repartition, scene.parallel.imbalance, scene.parallel.blocks_per_rank}) {}

void Simulation::setup() {
  engine_.configure(scene_.model);
  auto& p = engine_.particles;
  const auto& mat = scene_.model.material;
  // The interaction range of a ghost layer: the widest pair reach at a rebuild.
  double rmax = 0.0;
  std::vector<double> xs, ys;
  xs.reserve(scene_.particles.size());
  ys.reserve(scene_.particles.size());
  for (const auto& s : scene_.particles) {
    rmax = std::max(rmax, s.r);
    xs.push_back(s.x);
    ys.push_back(s.y);
  }
  // The block grid covers the particles and the walls' anchor points (a box of walls anchored
  // at its corners is covered whole), so that particles moving inside the box stay on the grid.
  std::vector<double> gx = xs, gy = ys;
  for (const auto& w : scene_.walls) {
    gx.push_back(w.px);
    gy.push_back(w.py);
  }
  domain_.initial_partition(gx, gy, 2.0 * rmax + scene_.model.skin, xs.size());
  for (const auto& s : scene_.particles) {
    if (domain_.owner(s.x, s.y) != comm_.rank()) continue;
    const double mass = mat.density * M_PI * s.r * s.r * mat.thickness;
    p.add_owned(s.id, s.x, s.y, s.r, mass, s.motion, s.vx, s.vy, s.w);
  }
  for (const auto& w : scene_.walls) {
    Wall wall;
    wall.name = w.name;
    wall.px = w.px;
    wall.py = w.py;
    wall.nx = w.nx;
    wall.ny = w.ny;
    wall.vx = w.vx;
    wall.vy = w.vy;
    wall.kn = w.kn;
    engine_.walls.push_back(std::move(wall));
  }
  domain_.rebuild(engine_);
  std::vector<PairKey> to_bond = scene_.bond_pairs;
  if (scene_.bond_all_contacts) {
    auto t = engine_.touching_pairs();
    to_bond.insert(to_bond.end(), t.begin(), t.end());
  }
  if (!to_bond.empty()) engine_.form_bonds(to_bond);
  engine_.compute_forces(0.0, 0);

  traced_ids_ = scene_.trace_particles;
  for (const auto& k : scene_.trace_pairs) {
    traced_ids_.push_back(k.lo);
    traced_ids_.push_back(k.hi);
  }
  std::sort(traced_ids_.begin(), traced_ids_.end());
  traced_ids_.erase(std::unique(traced_ids_.begin(), traced_ids_.end()), traced_ids_.end());
}

Stats Simulation::gather_stats() {
  const auto& p = engine_.particles;
  const auto& c = engine_.contacts;
  const std::size_t n = p.n_owned();
  ExactSum sums[3];                                 // ke, sum |F_net| (free disks), sum |F_contact|
  std::int64_t ints[8] = {0, 0, 0, 0, 0, 0, 0, 0};  // contacts, intact, broken x4, free disks
  for (std::size_t k = 0; k < n; ++k) {
    const double v2 = p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k];
    sums[0].add(0.5 * p.m[k] * v2 + 0.25 * p.m[k] * p.r[k] * p.r[k] * p.w[k] * p.w[k]);
    if (p.motion[k] == Motion::Free) {
      sums[1].add(std::hypot(p.fx[k], p.fy[k]));
      ++ints[6];
    }
  }
  double ov_max = 0.0;
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (c.i[k] >= n) continue;  // each pair is counted by the owner of its lower id
    if (c.flags[k] & ContactStore::kBonded) ++ints[1];
    if (c.fn[k] == 0.0 && c.fs[k] == 0.0) continue;
    ++ints[0];
    sums[2].add(std::hypot(c.fn[k], c.fs[k]));
    const double dx = p.x[c.j[k]] - p.x[c.i[k]], dy = p.y[c.j[k]] - p.y[c.i[k]];
    ov_max = std::max(ov_max, p.r[c.i[k]] + p.r[c.j[k]] - std::sqrt(dx * dx + dy * dy));
  }
  for (int m = 0; m < 4; ++m) ints[2 + m] = engine_.counts.broken[m];
  comm_.sum(sums, 3);
  comm_.sum(ints, 8);
  Stats st;
  st.ke = sums[0].value();
  st.contacts = ints[0];
  st.bonds_intact = ints[1];
  for (int m = 0; m < 4; ++m) st.broken[m] = ints[2 + m];
  const double mean_net = ints[6] > 0 ? sums[1].value() / static_cast<double>(ints[6]) : 0.0;
  const double mean_contact = ints[0] > 0 ? sums[2].value() / static_cast<double>(ints[0]) : 0.0;
  st.unbalanced = mean_contact > 0 ? mean_net / mean_contact : 0.0;
  st.overlap_max = comm_.max(ov_max);
  return st;
}

void Simulation::write_history(std::int64_t step, const Stats& st) {
  if (!history_.open()) return;
  const std::int64_t broken = st.broken[1] + st.broken[2] + st.broken[3];
  history_.row(fmt::format("{},{},{},{},{},{},{},{},{},{},{}", step, static_cast<double>(step) * scene_.model.dt, st.ke,
                           st.contacts, st.bonds_intact, broken, st.broken[1], st.broken[2], st.broken[3],
                           st.unbalanced, st.overlap_max));
}

void Simulation::write_traces(std::int64_t step) {
  const double t = static_cast<double>(step) * scene_.model.dt;
  const auto& p = engine_.particles;
  const auto& c = engine_.contacts;
  std::vector<TraceParticle> mine;
  for (std::size_t k = 0; k < p.n_owned(); ++k)
    if (std::binary_search(traced_ids_.begin(), traced_ids_.end(), p.id[k]))
      mine.push_back({p.id[k], p.x[k], p.y[k], p.r[k], p.vx[k], p.vy[k], p.w[k], p.fx[k], p.fy[k], p.tq[k]});
  std::vector<TracePair> rows;
  for (const auto& key : scene_.trace_pairs) {
    const auto row = c.find(key);
    if (row < 0 || c.i[static_cast<std::size_t>(row)] >= p.n_owned()) continue;
    const auto k = static_cast<std::size_t>(row);
    const double dx = p.x[c.j[k]] - p.x[c.i[k]], dy = p.y[c.j[k]] - p.y[c.i[k]];
    rows.push_back({key, p.r[c.i[k]] + p.r[c.j[k]] - std::sqrt(dx * dx + dy * dy), c.us[k], c.fn[k], c.fs[k],
                    (c.flags[k] & ContactStore::kBonded) ? 1 : 0});
  }
  const auto all = comm_.gather(mine);
  const auto all_rows = comm_.gather(rows);
  if (!comm_.root()) return;
  auto find_p = [&](Gid g) -> const TraceParticle& {
    for (const auto& q : all)
      if (q.id == g) return q;
    throw std::logic_error("traced particle " + std::to_string(g) + " is owned by no rank");
  };
  if (particles_.open())
    for (const Gid g : scene_.trace_particles) {
      const auto& q = find_p(g);
      particles_.row(
          fmt::format("{},{},{},{},{},{},{},{},{},{},{}", step, t, g, q.x, q.y, q.vx, q.vy, q.w, q.fx, q.fy, q.tq));
    }
  if (pairs_.open())
    for (const auto& key : scene_.trace_pairs) {
      auto it = std::find_if(all_rows.begin(), all_rows.end(), [&](const TracePair& r) { return r.key == key; });
      TracePair r{key, 0, 0, 0, 0, 0};
      if (it != all_rows.end()) {
        r = *it;
      } else {  // not in any neighbour list: an open, unbonded pair
        const auto& a = find_p(key.lo);
        const auto& b = find_p(key.hi);
        r.un = a.r + b.r - std::sqrt((b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y));
      }
      pairs_.row(fmt::format("{},{},{},{},{},{},{},{},{}", step, t, key.lo, key.hi, r.un, r.us, r.fn, r.fs, r.bonded));
    }
}

void Simulation::flush_events() {
  if (!scene_.bonds_possible) return;
  auto all = comm_.gather(pending_events_);
  pending_events_.clear();
  if (!comm_.root() || !breakage_.open()) return;
  std::sort(all.begin(), all.end());
  for (const auto& ev : all)
    breakage_.row(fmt::format("{},{},{},{},{},{},{},{}", ev.step, ev.key.lo, ev.key.hi, ev.x, ev.y,
                              static_cast<int>(ev.mode), ev.fn, ev.fs));
  breakage_.flush();
}

void Simulation::write_final_state(const std::string& path) {
  const auto& p = engine_.particles;
  std::vector<ParticleRecord> mine;
  mine.reserve(p.n_owned());
  for (std::size_t k = 0; k < p.n_owned(); ++k) mine.push_back(p.record(k));
  auto all = comm_.gather(mine);
  if (!comm_.root()) return;
  std::sort(all.begin(), all.end(), [](const ParticleRecord& a, const ParticleRecord& b) { return a.id < b.id; });
  CsvFile f(path, {"id", "x", "y", "r", "vx", "vy", "omega", "theta", "fx", "fy", "torque"});
  for (const auto& q : all)
    f.row(fmt::format("{},{},{},{},{},{},{},{},{},{},{}", q.id, q.x, q.y, q.r, q.vx, q.vy, q.w, q.theta, q.fx, q.fy,
                      q.tq));
}

void Simulation::run(const RunOptions& opt) {
  namespace fs = std::filesystem;
  // The output folder is checked before any work, so a refused run leaves it untouched.
  int dir_ok = 1;
  std::string dir_error;
  if (comm_.root()) try {
      prepare_output_dir(opt.out_dir, opt.overwrite);
    } catch (const OutputError& e) {
      dir_ok = 0;
      dir_error = e.what();
    }
  MPI_Bcast(&dir_ok, 1, MPI_INT, 0, comm_.raw());
  if (!dir_ok) throw OutputError(comm_.root() ? dir_error : "output folder refused");

  const auto t0 = std::chrono::steady_clock::now();
  setup();
  if (comm_.root()) {
    const fs::path d(opt.out_dir);
    history_ = CsvFile((d / "history.csv").string(),
                       {"step", "time", "ke", "contacts", "bonds_intact", "bonds_broken", "broken_tension",
                        "broken_tension_shear", "broken_compression_shear", "unbalanced", "overlap_max"});
    if (!scene_.trace_particles.empty())
      particles_ = CsvFile((d / "particles.csv").string(),
                           {"step", "time", "id", "x", "y", "vx", "vy", "omega", "fx", "fy", "torque"});
    if (!scene_.trace_pairs.empty())
      pairs_ = CsvFile((d / "pairs.csv").string(), {"step", "time", "id1", "id2", "un", "us", "fn", "fs", "bonded"});
    if (scene_.bonds_possible)
      breakage_ = CsvFile((d / "breakage.csv").string(), {"step", "id1", "id2", "x", "y", "mode", "fn", "fs"});
    write_file_atomic((d / "scene.resolved.toml").string(), scene_.resolved);
  }
  const bool traces = !scene_.trace_particles.empty() || !scene_.trace_pairs.empty();
  auto output = [&](std::int64_t step) {
    flush_events();
    const Stats st = gather_stats();
    if (!std::isfinite(st.ke))
      throw InstabilityError(fmt::format(
          "step {}: the kinetic energy is not finite; the time step {:.6g} s may be too large (critical {:.6g} s)",
          step, scene_.model.dt, scene_.critical.dt));
    write_history(step, st);
  };
  output(0);
  if (traces) write_traces(0);

  const auto t_loop = std::chrono::steady_clock::now();
  const std::int64_t steps = scene_.steps;
  for (std::int64_t step = 1; step <= steps; ++step) {
    const double d2 = engine_.kick_drift();
    domain_.update_ghosts(engine_);
    if (comm_.any(engine_.needs_rebuild(d2))) domain_.rebuild(engine_);
    engine_.compute_forces(scene_.model.dt, step);
    engine_.kick();
    if (!engine_.events.empty())
      pending_events_.insert(pending_events_.end(), engine_.events.begin(), engine_.events.end());
    if (step % scene_.output_every == 0 || step == steps) output(step);
    if (traces && (step % scene_.trace_every == 0 || step == steps)) write_traces(step);
  }
  const auto t_end = std::chrono::steady_clock::now();
  if (scene_.final_state) write_final_state((fs::path(opt.out_dir) / "final.csv").string());

  std::int64_t totals[2] = {static_cast<std::int64_t>(engine_.particles.n_owned()), engine_.counts.bonds_formed};
  comm_.sum(totals, 2);
  const double secs = std::chrono::duration<double>(t_end - t0).count();
  const double loop_secs = std::chrono::duration<double>(t_end - t_loop).count();
  if (comm_.root()) {
    history_.flush();
    const double n = static_cast<double>(totals[0]);
    const double rate = loop_secs > 0 ? n * static_cast<double>(steps) / loop_secs : 0.0;
    const std::string json = fmt::format(
        "{{\n  \"version\": \"{}\",\n  \"scene\": \"{}\",\n  \"ranks\": {},\n  \"particles\": {},\n"
        "  \"steps\": {},\n  \"wall_seconds\": {:.6f},\n  \"step_loop_seconds\": {:.6f},\n"
        "  \"particle_steps_per_second\": {:.6g},\n  \"dt\": {},\n  \"critical_dt\": {},\n"
        "  \"neighbour_rebuilds\": {},\n  \"repartitions\": {},\n  \"bonds_formed\": {}\n}}\n",
        kVersion, scene_.path, comm_.size(), totals[0], steps, secs, loop_secs, rate, scene_.model.dt,
        scene_.critical.dt, engine_.rebuilds(), domain_.repartitions(), totals[1]);
    write_file_atomic((fs::path(opt.out_dir) / "summary.json").string(), json);
    if (!opt.quiet)
      fmt::print("bdem: {} steps of {} particles on {} rank(s) in {:.3f} s ({:.3g} particle-steps/s); output in {}\n",
                 steps, totals[0], comm_.size(), secs, rate, opt.out_dir);
  }
}

}  // namespace bdem
