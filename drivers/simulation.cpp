#include "drivers/simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <unordered_map>

#include "bdem/version.hpp"

namespace bdem {

Simulation::Simulation(const Scene& scene, const Comm& comm) : scene_(scene), comm_(comm) {}

void Simulation::setup() {
  if (comm_.size() > 1)
    throw SceneError(
        fmt::format("this build of bdem runs on one rank only (asked for {}): run it without mpirun "
                    "or with mpirun -n 1",
                    comm_.size()));
  engine_.configure(scene_.model);
  auto& p = engine_.particles;
  const auto& mat = scene_.model.material;
  p.reserve(scene_.particles.size());
  for (const auto& s : scene_.particles) {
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
  engine_.rebuild();
  std::vector<PairKey> to_bond = scene_.bond_pairs;
  if (scene_.bond_all_contacts) {
    auto t = engine_.touching_pairs();
    to_bond.insert(to_bond.end(), t.begin(), t.end());
  }
  if (!to_bond.empty()) engine_.form_bonds(to_bond);
  engine_.compute_forces(0.0, 0);
  // One rank: the store order never changes, so the index of a traced particle stays valid.
  for (std::size_t k = 0; k < p.n_owned(); ++k) {
    const Gid g = p.id[k];
    if (std::find(scene_.trace_particles.begin(), scene_.trace_particles.end(), g) != scene_.trace_particles.end() ||
        std::any_of(scene_.trace_pairs.begin(), scene_.trace_pairs.end(),
                    [g](const PairKey& q) { return q.lo == g || q.hi == g; }))
      trace_index_[g] = k;
  }
}

Stats Simulation::gather_stats() {
  const auto& p = engine_.particles;
  const auto& c = engine_.contacts;
  const std::size_t n = p.n_owned();
  ExactSum sums[3];                                 // ke, sum |F_net| (free disks), sum |F_contact|
  std::int64_t ints[8] = {0, 0, 0, 0, 0, 0, 0, 0};  // contacts, intact, broken x4, free disks, touching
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
    if (c.i[k] >= n) continue;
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
  if (particles_.open()) {
    for (const Gid g : scene_.trace_particles) {
      const std::size_t k = trace_index_.at(g);
      particles_.row(fmt::format("{},{},{},{},{},{},{},{},{},{},{}", step, t, g, p.x[k], p.y[k], p.vx[k], p.vy[k],
                                 p.w[k], p.fx[k], p.fy[k], p.tq[k]));
    }
  }
  if (pairs_.open()) {
    const auto& c = engine_.contacts;
    for (const auto& key : scene_.trace_pairs) {
      const auto row = c.find(key);
      double un = 0, us = 0, fn = 0, fs = 0;
      int bonded = 0;
      if (row >= 0) {
        const auto k = static_cast<std::size_t>(row);
        const double dx = p.x[c.j[k]] - p.x[c.i[k]], dy = p.y[c.j[k]] - p.y[c.i[k]];
        un = p.r[c.i[k]] + p.r[c.j[k]] - std::sqrt(dx * dx + dy * dy);
        us = c.us[k];
        fn = c.fn[k];
        fs = c.fs[k];
        bonded = (c.flags[k] & ContactStore::kBonded) ? 1 : 0;
      } else {
        const std::size_t a = trace_index_.at(key.lo), b = trace_index_.at(key.hi);
        un = p.r[a] + p.r[b] - std::hypot(p.x[b] - p.x[a], p.y[b] - p.y[a]);
      }
      pairs_.row(fmt::format("{},{},{},{},{},{},{},{},{}", step, t, key.lo, key.hi, un, us, fn, fs, bonded));
    }
  }
}

void Simulation::run(const RunOptions& opt) {
  namespace fs = std::filesystem;
  setup();
  const auto t0 = std::chrono::steady_clock::now();
  if (comm_.root()) {
    prepare_output_dir(opt.out_dir, opt.overwrite);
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
    const Stats st = gather_stats();
    if (!std::isfinite(st.ke))
      throw InstabilityError(
          fmt::format("step {}: the kinetic energy is not finite; the time step {:.6g} s may be "
                      "too large (critical {:.6g} s)",
                      step, scene_.model.dt, scene_.critical.dt));
    write_history(step, st);
  };
  output(0);
  if (traces) write_traces(0);

  const std::int64_t steps = scene_.steps;
  for (std::int64_t step = 1; step <= steps; ++step) {
    const double d2 = engine_.kick_drift();
    if (comm_.any(engine_.needs_rebuild(d2))) engine_.rebuild();
    engine_.compute_forces(scene_.model.dt, step);
    engine_.kick();
    if (breakage_.open())
      for (const auto& ev : engine_.events)
        breakage_.row(fmt::format("{},{},{},{},{},{},{},{}", ev.step, ev.key.lo, ev.key.hi, ev.x, ev.y,
                                  static_cast<int>(ev.mode), ev.fn, ev.fs));
    if (step % scene_.output_every == 0 || step == steps) output(step);
    if (traces && (step % scene_.trace_every == 0 || step == steps)) write_traces(step);
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (comm_.root()) {
    history_.flush();
    const double n = static_cast<double>(engine_.particles.size());
    const std::string json = fmt::format(
        "{{\n  \"version\": \"{}\",\n  \"scene\": \"{}\",\n  \"ranks\": {},\n  \"particles\": {},\n  \"steps\": {},\n"
        "  \"wall_seconds\": {:.6f},\n  \"particle_steps_per_second\": {:.6g},\n  \"dt\": {},\n  \"critical_dt\": {},\n"
        "  \"neighbour_rebuilds\": {},\n  \"bonds_formed\": {}\n}}\n",
        kVersion, scene_.path, comm_.size(), engine_.particles.size(), steps, secs,
        secs > 0 ? n * static_cast<double>(steps) / secs : 0.0, scene_.model.dt, scene_.critical.dt, engine_.rebuilds(),
        engine_.counts.bonds_formed);
    write_file_atomic((fs::path(opt.out_dir) / "summary.json").string(), json);
    if (!opt.quiet)
      fmt::print("bdem: {} steps of {} particles in {:.3f} s ({:.3g} particle-steps/s); output in {}\n", steps,
                 engine_.particles.size(), secs, secs > 0 ? n * static_cast<double>(steps) / secs : 0.0, opt.out_dir);
  }
}

}  // namespace bdem
