#include "drivers/simulation.hpp"

#include <fmt/format.h>
#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <unordered_set>

#include "bdem/version.hpp"
#include "drivers/specimen.hpp"
#include "drivers/stepper.hpp"

namespace bdem {

namespace {
/// The outputs a continued run appends to (their lengths are in every checkpoint).
const char* const kOutputFiles[] = {"history.csv", "particles.csv", "pairs.csv", "breakage.csv", "stages.csv"};

/// State of one traced particle, sent to rank 0: what particles.csv writes and the radius.
struct TraceParticle {
  Record<kTrace> fields;
  double r;
  [[nodiscard]] Gid id() const { return get<&ParticleStore::id>(fields); }
  [[nodiscard]] double x() const { return get<&ParticleStore::x>(fields); }
  [[nodiscard]] double y() const { return get<&ParticleStore::y>(fields); }
};
/// State of one traced pair, sent to rank 0 by the owner of its lower id.
struct TracePair {
  PairKey key;
  double un, us, fn, fs;
  std::int32_t bonded;
};
}  // namespace

Simulation::Simulation(Scene scene, const Comm& comm)
    : scene_(std::move(scene)),
      comm_(comm),
      domain_(comm, scene_.parallel) {}  // the [parallel] settings of the decomposition

void Simulation::release_scene_disks() {
  std::vector<ParticleSpec>().swap(scene_.particles);
  std::vector<ParticleSpec>().swap(specimen_.particles);
}

void Simulation::setup() {
  engine_.configure(scene_.model);
  const bool expansion = scene_.specimen && scene_.specimen->method == SpecimenMethod::Expansion;
  const auto t0 = std::chrono::steady_clock::now();
  if (scene_.specimen && !expansion) {
    // A stop signal during the generation ends the run there: there is no state to checkpoint
    // yet, and the generation is repeated from the start when the run is started again.
    progress_.set_task("specimen");
    std::int64_t polls = 0;
    specimen_ = generate_ucm(*scene_.specimen, scene_.model, scene_.walls.front().kn, [&](const std::string& where) {
      if (const int sig = stop_signal())
        throw InterruptedAlone(
            fmt::format("stopped by signal {} during the specimen generation ({}); no checkpoint "
                        "was written: run the scene again (without --resume) to start over",
                        sig, where));
      // Called every 1,000 generation steps.
      progress_.show(where, 1000 * ++polls);
    });
    report_specimen(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  if (expansion) specimen_ = place_expansion(*scene_.specimen);
  const auto& disks = scene_.specimen ? specimen_.particles : scene_.particles;
  auto& p = engine_.particles;
  // The partition needs every disk's centre on every rank; those copies go before the engine's
  // particle arrays are filled. (An expanding specimen is partitioned for its disks' full size.)
  const DiskSums sums = partition_disks(disks, scene_.walls);
  std::size_t mine = 0;
  for (const auto& s : disks) mine += domain_.owner(s.x, s.y) == comm_.rank() ? 1 : 0;
  p.reserve(mine);
  const double scale = expansion ? specimen_.start_scale : 1.0;
  for (const auto& s : disks) {
    if (domain_.owner(s.x, s.y) != comm_.rank()) continue;
    const double r = scale * s.r;
    p.add_owned(s.id, s.x, s.y, r, scene_.model.disk_mass(s.type, r), s.motion, s.vx, s.vy, s.w, 0.0, s.type);
  }
  std::vector<double> full_radius;  // expansion: the full radius of disk id, at id - 1
  if (expansion)
    for (const auto& s : disks) full_radius.push_back(s.r);
  release_scene_disks();
  for (const auto& w : scene_.walls) engine_.walls.push_back(to_wall(w));
  domain_.rebuild(engine_);
  derive_run_constants(sums);
  if (expansion) {
    grow_specimen(full_radius);
    report_specimen(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  if (!scene_.bond_pairs.empty()) engine_.form_bonds(scene_.bond_pairs);
  if (scene_.bond_all_contacts) engine_.form_touching_bonds();
  engine_.compute_forces(0.0, 0);
  bonds_formed_ = engine_.counts.bonds_formed;
  comm_.sum(&bonds_formed_, 1);
  if (boundary_) {
    boundary_->measure();
    boundary_->set_strain_reference();
  }
}

void Simulation::report_specimen(double seconds) {
  if (!comm_.root()) return;
  progress_.restart("run");  // the generation's progress line gives way to the specimen's
  const auto& g = specimen_;
  CsvFile f((std::filesystem::path(out_dir_) / "specimen.csv").string(),
            {"layer", "y_bottom", "y_top", "e", "y_bottom_interior", "y_top_interior", "e_interior"});
  const auto n = g.layer_void_ratio.size();
  // A box too small for an interior (at most four largest diameters across) leaves its columns
  // empty, and so does an interior band without a disk.
  const double hi = (g.height - 2.0 * g.interior_trim) / static_cast<double>(n);
  const bool inner = has_interior(g.width, g.height, g.interior_trim);
  const auto field = [](bool given, double v) { return given && std::isfinite(v) ? fmt::format("{}", v) : ""; };
  for (std::size_t b = 0; b < n; ++b)
    f.row(fmt::format("{},{},{},{},{},{},{}", b + 1, g.height * static_cast<double>(b) / static_cast<double>(n),
                      g.height * static_cast<double>(b + 1) / static_cast<double>(n), g.layer_void_ratio[b],
                      field(inner, g.interior_trim + hi * static_cast<double>(b)),
                      field(inner, g.interior_trim + hi * static_cast<double>(b + 1)),
                      field(inner, g.interior_void_ratio[b])));
  // Even quiet: the specimen is not the one the scene's friction alone makes.
  if (g.last_layer_friction >= 0)
    fmt::print(stderr,
               "bdem: note: specimen: at the generation's friction {} the packing jams before its target void ratio; "
               "its last layer was compacted at friction {:.4g} instead (docs/scene-format.md, \"Preparing loose "
               "specimens\")\n",
               generation_model(scene_.model, *scene_.specimen).material.mu, g.last_layer_friction);
  if (quiet_) return;
  const bool expansion = scene_.specimen->method == SpecimenMethod::Expansion;
  fmt::print("bdem: specimen of {} disks by {}: e = {:.4f} ({} {:.4f}), C = {:.3f}, {} steps, {:.1f} s\n",
             scene_.specimen->count,
             expansion ? fmt::format("radius expansion from {:.3f} r", g.start_scale)
                       : fmt::format("undercompaction in {} layers", n),
             g.void_ratio, expansion ? fmt::format("{} bands", n) : std::string("layers"),
             fmt::join(g.layer_void_ratio, ", "), g.coordination, g.steps, seconds);
}

void Simulation::grow_specimen(const std::vector<double>& full_radius) {
  const SpecimenSpec& spec = *scene_.specimen;
  const ModelParams gm = generation_model(scene_.model, spec);
  engine_.configure(gm);
  progress_.set_task("specimen");
  engine_.frame = DampingFrame{};
  auto& p = engine_.particles;
  const double dt = gm.dt, s0 = specimen_.start_scale;
  const double r_max = 0.5 * spec.d_max;
  // The scale s of every radius grows linearly in time, the largest diameter at compaction_speed;
  // the last growth step sets s = 1 exactly, so the disks end at their full radii.
  const auto growth_steps = std::max<std::int64_t>(
      1, static_cast<std::int64_t>(std::ceil(spec.d_max * (1.0 - s0) / (spec.compaction_speed * dt))));
  auto scale_at = [&](std::int64_t n) {
    return n >= growth_steps ? 1.0 : s0 + (1.0 - s0) * static_cast<double>(n) / static_cast<double>(growth_steps);
  };
  constexpr std::int64_t kRelaxSteps = 200000;  // as each layer of undercompaction
  double s_rebuilt = s0;                        // the scale at the last rebuild
  std::int64_t n = 0;
  double s = s0;
  StepHooks grow;
  grow.after_drift = [&](double d2) {
    // The disks (owned and ghosts) grow between the drift and the forces.
    s = scale_at(n);
    if (n <= growth_steps)
      for (std::size_t k = 0; k < p.size(); ++k) {
        const double r = full_radius[static_cast<std::size_t>(p.id[k] - 1)] * s;
        p.set_size(k, r, gm.disk_mass(p.type[k], r));
      }
    // Growth closes a gap as motion does: a disk's surface has advanced by at most
    // r_max (s - s_rebuilt) since the last rebuild.
    const double reach = std::sqrt(std::isnan(d2) ? 0.0 : d2) + r_max * (s - s_rebuilt);
    return reach * reach;
  };
  engine_.compute_forces(0.0, 0);
  for (;;) {
    ++n;
    grow.stop = stop_signal() != 0;
    const StepVote vote = parallel_step(engine_, domain_, comm_, n, grow);
    if (vote.ran_away)
      throw DivergedError(
          fmt::format("step {} of the specimen generation: a disk ran away (its position is not "
                      "finite or beyond any bound); nothing was written",
                      n));
    if (vote.stop)
      throw Interrupted(
          fmt::format("stopped by a signal during the specimen generation (radius expansion, step {} "
                      "of at least {}); no checkpoint was written: run the scene again (without "
                      "--resume) to start over",
                      n, growth_steps));
    if (vote.rebuild) s_rebuilt = s;
    if (progress_.on() && (n & 63) == 0)
      progress_.show(n <= growth_steps ? fmt::format("growing the disks, step {} of {}", n, growth_steps)
                                       : fmt::format("relaxing the grown packing, step {}", n),
                     n);
    if (n > growth_steps && (n - growth_steps) % 500 == 0 &&
        (gather_stats(false).unbalanced < 0.01 || n - growth_steps >= kRelaxSteps))
      break;
  }
  specimen_.steps = n;
  // The specimen at rest, in the run's own model.
  for (std::size_t k = 0; k < p.n_owned(); ++k) p.vx[k] = p.vy[k] = p.w[k] = p.theta[k] = 0.0;
  engine_.configure(scene_.model);
  domain_.update_ghosts(engine_);  // ghosts at rest too
  engine_.compute_forces(0.0, 0);
  // Coordination, void ratio of `layers` bands of equal height (exact sums over the ranks), and
  // a packing jammed short of the target (as undercompaction reports them).
  const int bands = spec.layers;
  std::vector<ExactSum> solid(static_cast<std::size_t>(bands));
  for (std::size_t k = 0; k < p.n_owned(); ++k)
    for_each_band_area(p.y[k], p.r[k], specimen_.height, bands,
                       [&](int b, double area) { solid[static_cast<std::size_t>(b)].add(area); });
  comm_.sum(solid.data(), bands);
  std::vector<double> solid_v;
  for (const auto& v : solid) solid_v.push_back(v.value());
  specimen_.void_ratio = band_void_ratios(specimen_.width, specimen_.height, solid_v, specimen_.layer_void_ratio);
  specimen_.interior_trim = 2.0 * spec.d_max;
  std::vector<ExactSum> inner(static_cast<std::size_t>(bands));
  for (std::size_t k = 0; k < p.n_owned(); ++k)
    for_each_interior_band_area(p.x[k], p.y[k], p.r[k], specimen_.width, specimen_.height, specimen_.interior_trim,
                                bands, [&](int b, double area) { inner[static_cast<std::size_t>(b)].add(area); });
  comm_.sum(inner.data(), bands);
  std::vector<double> inner_v;
  for (const auto& v : inner) inner_v.push_back(v.value());
  specimen_.interior_void_ratio =
      interior_void_ratios(specimen_.width, specimen_.height, specimen_.interior_trim, inner_v);
  specimen_.coordination = 2.0 * static_cast<double>(gather_stats(false).contacts) / static_cast<double>(spec.count);
  if (boundary_) boundary_->measure();
  const double sigma = boundary_ ? 0.5 * (boundary_->sxx() + boundary_->syy()) : 0.0;
  if (sigma > 5e6)
    throw SceneError(
        fmt::format("specimen: the target void ratio {} is too dense for these {} disks at the generation's "
                    "friction {}: the packing jams first (mean wall stress {:.3g} Pa at full size); choose a "
                    "lower specimen.friction or a larger void_ratio (docs/scene-format.md, \"Preparing loose "
                    "specimens\")",
                    spec.void_ratio, spec.count, gm.material.mu, sigma));
}

void Simulation::partition_over(std::vector<double> x, std::vector<double> y, double rmax,
                                const std::vector<double>& wall_x, const std::vector<double>& wall_y) {
  // The interaction range of a ghost layer: the widest pair reach at a rebuild. The block grid
  // covers the particles and the walls' anchor points (a box of walls anchored at its corners is
  // covered whole), so that particles moving inside the box stay on the grid.
  const std::size_t n = x.size();
  x.insert(x.end(), wall_x.begin(), wall_x.end());
  y.insert(y.end(), wall_y.begin(), wall_y.end());
  domain_.initial_partition(x, y, 2.0 * rmax + scene_.model.skin, n);
}

void Simulation::derive_run_constants(const DiskSums& disks) {
  const WallBox box = find_wall_box(engine_.walls);
  if (box.complete()) boundary_ = std::make_unique<WallBoundary>(engine_, comm_, scene_.model, box);
  // Walls that move with the specimen need not trigger rebuilds (from the next rebuild on).
  engine_.set_rebuild_box(scene_.rebuild_box ? box : WallBox{}, disks.r_max);
  engine_.simd = scene_.parallel.simd;
  // The wall measurements are a collective reduction: every step only where they are used every
  // step (servo-controlled stages, and the macroscopic state stamped on breakage rows).
  box_every_step_ = boundary_ && (!scene_.stages.empty() || scene_.bonds_possible);
  solid_area_ = disks.area.value();
  d_mean_ = disks.diameter.value() / static_cast<double>(disks.n);
  d_min_ = disks.d_min;
  set_traced_ids();
}

void Simulation::set_traced_ids() {
  traced_ids_ = scene_.trace_particles;
  for (const auto& k : scene_.trace_pairs) {
    traced_ids_.push_back(k.lo);
    traced_ids_.push_back(k.hi);
  }
  std::sort(traced_ids_.begin(), traced_ids_.end());
  traced_ids_.erase(std::unique(traced_ids_.begin(), traced_ids_.end()), traced_ids_.end());
}

Stats Simulation::gather_stats(bool network) {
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
  auto lw = love_weber_sums(engine_);
  comm_.sum(lw.data(), 4);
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
  st.free_disks = ints[6];
  const NetworkBound nb = network ? engine_.network_bound() : NetworkBound{};
  const double w2 = network ? comm_.max(nb.omega2) : 0.0;
  if (w2 > 0.0) {
    const auto& dmp = scene_.model.damping;
    st.dt_bound = network_critical_step(w2, dmp.normal_ratio, dmp.shear_ratio);
    const double id = nb.omega2 == w2 ? -static_cast<double>(nb.disk) : -std::numeric_limits<double>::infinity();
    st.bound_disk = static_cast<Gid>(-comm_.max(id));
  }
  if (boundary_) {
    if (!box_every_step_) boundary_->measure();
    const double vol = boundary_->area() * scene_.model.material.thickness;
    st.lw[0] = lw[0].value() / vol;
    st.lw[1] = lw[3].value() / vol;
    st.lw[2] = 0.5 * (lw[1].value() + lw[2].value()) / vol;
    const DampingFrame field = boundary_->affine_field();
    AffineEnergySums es = affine_energy_sums(engine_, field);
    std::array<ExactSum, 7> all;
    auto fields = es.fields();
    for (std::size_t k = 0; k < all.size(); ++k) all[k] = *fields[k];
    comm_.sum(all.data(), static_cast<int>(all.size()));
    for (std::size_t k = 0; k < all.size(); ++k) *fields[k] = all[k];
    st.energy = affine_energy(es, field);
  }
  return st;
}

std::string Simulation::history_row(std::int64_t step, const Stats& st) {
  const std::int64_t broken = st.broken[1] + st.broken[2] + st.broken[3];
  // dt_bound is empty while nothing touches: the contact network then bounds no step.
  std::string row =
      fmt::format("{},{},{},{},{},{},{},{},{},{},{},{}", step, static_cast<double>(step) * scene_.model.dt, st.ke,
                  st.contacts, st.bonds_intact, broken, st.broken[1], st.broken[2], st.broken[3], st.unbalanced,
                  st.overlap_max, std::isfinite(st.dt_bound) ? fmt::format("{}", st.dt_bound) : std::string());
  if (boundary_) {
    const Macroscopic s = macroscopic();
    const Coordination z = coordination(st);
    const double inertial =
        strain_rate_ > 0 && s.p > 0 ? strain_rate_ * d_mean_ * std::sqrt(scene_.model.material.density / s.p) : 0.0;
    row += fmt::format(",{},{},{},{},{},{},{},{},{},{},{},{},{},{}", s.eps_a, s.eps_v, s.e, st.lw[0], st.lw[1],
                       st.lw[2], boundary_->sxx(), boundary_->syy(), s.p, s.q, z.contacts, z.bonds, z.m, inertial);
    const double ratio = st.ke_ratio();
    row += fmt::format(",{},{},{},{}", st.energy.affine, st.energy.mean, st.energy.fluct,
                       std::isnan(ratio) ? std::string() : fmt::format("{}", ratio));
  }
  return row;
}

Macroscopic Simulation::macroscopic() const {
  Macroscopic s;
  const double area = boundary_ ? boundary_->area() : 0.0;
  s.e = (area - solid_area_) / solid_area_;
  if (!boundary_) {
    s.eps_v = (0.0 - area) / area;
    return s;
  }
  s.eps_a = boundary_->eps_a();
  s.eps_v = boundary_->eps_v();
  s.p = boundary_->p();
  s.q = boundary_->q();
  return s;
}

Coordination Simulation::coordination(const Stats& st) const {
  const double n = static_cast<double>(std::max<std::int64_t>(st.free_disks, 1));
  Coordination z;
  z.contacts = 2.0 * static_cast<double>(st.contacts) / n;
  z.bonds = 2.0 * static_cast<double>(st.bonds_intact) / n;
  z.m = bonds_formed_ > 0 ? 1.0 - static_cast<double>(st.bonds_intact) / static_cast<double>(bonds_formed_) : 0.0;
  return z;
}

void Simulation::write_history(std::int64_t step, const Stats& st) {
  last_history_step_ = step;
  if (!history_.open()) return;
  history_.row(history_row(step, st));
  history_.flush();
}

void Simulation::write_traces(std::int64_t step) {
  const double t = static_cast<double>(step) * scene_.model.dt;
  const auto& p = engine_.particles;
  const auto& c = engine_.contacts;
  std::vector<TraceParticle> mine;
  for (std::size_t k = 0; k < p.n_owned(); ++k)
    if (std::binary_search(traced_ids_.begin(), traced_ids_.end(), p.id[k]))
      mine.push_back({p.record<kTrace>(k), p.r[k]});
  std::vector<TracePair> rows;
  for (const auto& key : scene_.trace_pairs) {
    const auto row = c.find(p, key);
    if (row < 0 || c.i[static_cast<std::size_t>(row)] >= p.n_owned()) continue;
    const auto k = static_cast<std::size_t>(row);
    const double dx = p.x[c.j[k]] - p.x[c.i[k]], dy = p.y[c.j[k]] - p.y[c.i[k]];
    rows.push_back({key, p.r[c.i[k]] + p.r[c.j[k]] - std::sqrt(dx * dx + dy * dy), c.history[ContactStore::kShear][k],
                    c.fn[k], c.fs[k], (c.flags[k] & ContactStore::kBonded) ? 1 : 0});
  }
  const auto all = comm_.gather(mine);
  const auto all_rows = comm_.gather(rows);
  if (!comm_.root()) return;
  auto find_p = [&](Gid g) -> const TraceParticle& {
    for (const auto& q : all)
      if (q.id() == g) return q;
    throw std::logic_error("traced particle " + std::to_string(g) + " is owned by no rank");
  };
  if (particles_.open())
    for (const Gid g : scene_.trace_particles)
      particles_.row(fmt::format("{},{},", step, t) + csv_row(find_p(g).fields));
  if (pairs_.open())
    for (const auto& key : scene_.trace_pairs) {
      auto it = std::find_if(all_rows.begin(), all_rows.end(), [&](const TracePair& r) { return r.key == key; });
      TracePair r{key, 0, 0, 0, 0, 0};
      if (it != all_rows.end()) {
        r = *it;
      } else {  // not in any neighbour list: an open, unbonded pair
        const auto& a = find_p(key.lo);
        const auto& b = find_p(key.hi);
        r.un = a.r + b.r - std::sqrt((b.x() - a.x()) * (b.x() - a.x()) + (b.y() - a.y()) * (b.y() - a.y()));
      }
      pairs_.row(fmt::format("{},{},{},{},{},{},{},{},{}", step, t, key.lo, key.hi, r.un, r.us, r.fn, r.fs, r.bonded));
    }
  particles_.flush();
  pairs_.flush();
}

void Simulation::flush_events() {
  if (!scene_.bonds_possible) return;
  auto all = comm_.gather(pending_events_);
  pending_events_.clear();
  if (!comm_.root() || !breakage_.open()) return;
  std::sort(all.begin(), all.end());
  for (const auto& r : all) {
    const auto& ev = r.ev;
    // Without a box of walls there is no axial strain or wall stress: the fields are empty.
    const std::string macro = boundary_ ? fmt::format("{},{},{}", r.eps_a, r.p, r.q) : std::string(",,");
    breakage_.row(fmt::format("{},{},{},{},{},{},{},{},{}", ev.step, macro, ev.key.lo, ev.key.hi, ev.x, ev.y,
                              static_cast<int>(ev.mode), ev.fn, ev.fs));
  }
  breakage_.flush();
}

void Simulation::write_final_state(const std::string& path) {
  const auto& p = engine_.particles;
  using Final = Record<kOutput>;
  std::vector<Final> mine;
  mine.reserve(p.n_owned());
  for (std::size_t k = 0; k < p.n_owned(); ++k) mine.push_back(p.record<kOutput>(k));
  auto all = comm_.gather(mine);
  if (!comm_.root()) return;
  std::sort(all.begin(), all.end(),
            [](const Final& a, const Final& b) { return get<&ParticleStore::id>(a) < get<&ParticleStore::id>(b); });
  CsvFile f(path, csv_columns<kOutput>());
  for (const auto& q : all) f.row(csv_row(q));
}

void Simulation::set_damping_frame() {
  if (affine_damping_ && boundary_)
    engine_.frame = boundary_->affine_field();
  else
    engine_.frame.on = false;
}

void Simulation::advance() {
  ++step_;
  // The vote also carries a stop request (SIGTERM/SIGINT on any rank) and rank 0's wall clock
  // saying a timed checkpoint is due, so that every rank acts on them at the same step.
  StepHooks hooks;
  hooks.before_kick = [this] { set_damping_frame(); };
  hooks.max_step = 0.5 * scene_.model.skin;
  hooks.stop = stop_signal() != 0;
  hooks.checkpoint_due =
      comm_.root() && scene_.checkpoint.seconds > 0 &&
      std::chrono::duration<double>(std::chrono::steady_clock::now() - last_checkpoint_time_).count() >=
          scene_.checkpoint.seconds;
  const StepVote vote = parallel_step(engine_, domain_, comm_, step_, hooks, &step_times_);
  if (vote.stop) stop_requested_ = true;
  if (vote.checkpoint_due) checkpoint_due_ = true;
  if (vote.ran_away) diverged("a disk ran away (its position is not finite or beyond any bound)");
  if (vote.too_fast)
    diverged(
        fmt::format("a disk moved more than half the neighbour skin ({:.4g} m) in one step, so contacts "
                    "may have been missed: the motion has exploded or dt is too large",
                    0.5 * scene_.model.skin));
  if (box_every_step_) boundary_->measure();
  if (!engine_.events.empty()) {
    const Macroscopic s = macroscopic();
    for (const auto& ev : engine_.events) pending_events_.push_back({ev, s.eps_a, s.p, s.q});
  }
  if (step_ % scene_.output_every == 0) {
    flush_events();
    const Stats st = gather_stats();
    check_stats(st);
    write_history(step_, st);
  }
  if (traces_ && step_ % scene_.trace_every == 0) write_traces(step_);
  if (scene_.snapshot_every > 0 && step_ % scene_.snapshot_every == 0) snapshot();
  if (progress_.on() && (step_ & 63) == 0) show_progress();
}

void Simulation::check_stats(const Stats& st) {
  if (!std::isfinite(st.ke)) diverged("the kinetic energy is not finite");
  if (st.overlap_max > 0.5 * d_min_)
    diverged(fmt::format("the largest overlap, {:.4g} m, exceeds half the smallest diameter", st.overlap_max));
  // The model assumes small overlaps (docs/physics.md: at most 5 % of d_min); say so once when
  // a run goes beyond, since the stresses are then set by a compliance the bonds do not have.
  if (!overlap_warned_ && st.overlap_max > 0.05 * d_min_) {
    overlap_warned_ = true;
    if (comm_.root())
      std::fprintf(stderr,
                   "bdem: warning: step %lld: the largest overlap, %.4g m, is %.3g %% of the smallest diameter, "
                   "beyond the 5 %% the contact model assumes (stiffer contacts or lower stresses keep it "
                   "smaller)\n",
                   static_cast<long long>(step_), st.overlap_max, 100.0 * st.overlap_max / d_min_);
  }
  // The two-disk critical step does not see that a disk has several contacts; the network's
  // bound does (conservatively: Gershgorin). Say once when dt passes it.
  dt_bound_min_ = std::min(dt_bound_min_, st.dt_bound);
  if (!bound_warned_ && scene_.model.dt > st.dt_bound) {
    bound_warned_ = true;
    if (comm_.root())
      std::fprintf(stderr,
                   "bdem: warning: step %lld: dt = %.4g s is %.3g times the stability bound of the contact "
                   "network as it stands, %.4g s (highest at disk %llu); the bound is conservative (a "
                   "Gershgorin bound, docs/model.md), but if the run diverges, lower run.dt_factor\n",
                   static_cast<long long>(step_), scene_.model.dt, scene_.model.dt / st.dt_bound, st.dt_bound,
                   static_cast<unsigned long long>(st.bound_disk));
  }
}

void Simulation::diverged(const std::string& check) {
  // Which disks: those of every rank, in id order (rank 0 reports the first few).
  auto bad = comm_.gather(engine_.runaway(0.5 * scene_.model.skin));
  std::sort(bad.begin(), bad.end());
  std::string which;
  if (!bad.empty()) {
    which = fmt::format("; disks that ran away or move more than half the skin a step: {}:", bad.size());
    for (std::size_t k = 0; k < std::min<std::size_t>(bad.size(), 5); ++k) which += fmt::format(" {}", bad[k]);
    if (bad.size() > 5) which += " ...";
  }
  std::string last = "none written";
  if (comm_.root())
    if (const auto all = numbered_files(std::filesystem::path(out_dir_) / "checkpoints", "ckpt_"); !all.empty())
      last = all.back().second.string();
  flush_events();
  throw DivergedError(fmt::format(
      "step {}: the motion diverged: {}{} (time step {:.6g} s, critical estimate {:.6g} s); history.csv holds "
      "the state up to step {}; last checkpoint: {}",
      step_, check, which, scene_.model.dt, scene_.critical.dt, last_history_step_, last));
}

void Simulation::show_progress() {
  const double eps_a = boundary_ ? boundary_->eps_a() : 0.0;
  progress_.show_step(step_, boundary_ != nullptr, boundary_ ? boundary_->p() : 0.0, boundary_ ? boundary_->q() : 0.0,
                      eps_a, strain_rate_, scene_.model.dt);
}

void Simulation::record_stage(std::size_t index, const StageSpec& g, double target, const ShearStats* shear) {
  flush_events();
  const Stats st = gather_stats();
  // The end of every stage is also a row of history.csv (unless it falls on the interval).
  if (step_ % scene_.output_every != 0 && step_ != last_history_step_) write_history(step_, st);
  if (!comm_.root() || !stages_.open()) return;
  const Macroscopic s = macroscopic();
  const Coordination z = coordination(st);
  stages_.row(fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{}", index + 1, g.kind_name(), target, s.p, s.q, s.e,
                          s.eps_v, z.contacts, z.bonds, z.m, st.broken[1], st.broken[2], st.broken[3], step_) +
              (shear ? fmt::format(",{},{},{},{},{},{},{},{}", shear->unbalanced_mean(), shear->ke_ratio_mean(),
                                   shear->servo_rms(), shear->servo_max, shear->drift_rms(), shear->drift_max,
                                   shear->centre_max, shear->cm_max)
                     : std::string(",,,,,,,,")));
  stages_.flush();
}

double Simulation::stress_mismatch(const Stats& st) const {
  const Boundary& b = *boundary_;
  return std::max(std::fabs(st.lw[0] - b.sxx()) / std::fabs(b.sxx()),
                  std::fabs(st.lw[1] - b.syy()) / std::fabs(b.syy()));
}

void Simulation::stage_failed(const StageSpec& g, double target, double worst, double unbalanced, double mismatch) {
  throw StageError(
      fmt::format("{}: stage '{}' did not reach equilibrium at {:.6g} Pa within {} steps (stress error "
                  "{:.3g} %, contact stress off the wall stress by {:.3g} %, unbalanced-force ratio {:.3g}); "
                  "state saved in {}; raise max_steps or relax stress_tol / unbalanced_tol / balance_tol",
                  g.where, g.name, target, g.max_steps, 100 * worst, 100 * mismatch, unbalanced, out_dir_));
}

void Simulation::report_shear(const StageSpec& g) const {
  if (!comm_.root()) return;
  const ShearStats& s = shear_;
  const std::string figures = fmt::format(
      "side walls' stress within {:.2f} % of the confining rms (at most {:.2f} % off), unbalanced-force "
      "ratio {:.3g} on average, kinetic energy about the imposed deformation {:.3g} times its own, mass "
      "centre's horizontal speed {:.2f} % of the platen speed rms (at most {:.1f} %), its largest shift "
      "{:.3g} d_mean",
      100 * s.servo_rms(), 100 * s.servo_max, s.unbalanced_mean(), s.ke_ratio_mean(), 100 * s.drift_rms(),
      100 * s.drift_max, s.cm_max);
  const bool off = s.servo_rms() > g.stress_tol || s.unbalanced_mean() > g.unbalanced_tol;
  if (!quiet_ && !off) fmt::print("bdem: stage '{}': {}\n", g.name, figures);
  if (off)
    std::fprintf(stderr,
                 "bdem: warning: %s: stage '%s' was not quasi-static as the stage asks (stress_tol %.3g, "
                 "unbalanced_tol %.3g): %s; a lower inertial number (or strain_rate) brings it closer\n",
                 g.where.c_str(), g.name.c_str(), g.stress_tol, g.unbalanced_tol, figures.c_str());
}

/// The StageContext of a stage of this run: its calls are the Simulation's.
class SimulationStage final : public StageContext {
 public:
  SimulationStage(Simulation& s, std::size_t index, const StageSpec& g, bool resume)
      : StageContext(s.scene_, g, index, resume, s.engine_, s.boundary_.get(), s.cursor_, s.shear_), s_(s) {}

  [[nodiscard]] double wall_speed_cap() const override {
    return stage.max_wall_speed > 0 ? stage.max_wall_speed : 1e-4 * s_.d_min_ / s_.scene_.model.dt;
  }
  [[nodiscard]] double d_mean() const override { return s_.d_mean_; }

  [[nodiscard]] bool root() const override { return s_.comm_.root(); }
  [[nodiscard]] const std::string& out_dir() const override { return s_.out_dir_; }
  [[nodiscard]] std::int64_t step_number() const override { return s_.step_; }
  void set_strain_rate(double rate) override { s_.strain_rate_ = rate; }
  [[nodiscard]] double strain_rate() const override { return s_.strain_rate_; }
  void step() override { s_.advance(); }
  Stats stats() override { return s_.gather_stats(false); }
  [[nodiscard]] double stress_mismatch(const Stats& st) const override { return s_.stress_mismatch(st); }
  void poll() override { s_.poll(); }
  void snapshot() override { s_.snapshot(); }
  bool snapshot_strain_passed(double eps_a) override {
    const auto& strains = s_.scene_.snapshot_strains;
    if (s_.next_snapshot_strain_ >= strains.size() || eps_a < strains[s_.next_snapshot_strain_]) return false;
    ++s_.next_snapshot_strain_;
    return true;
  }
  void count_bonds_formed() override {
    s_.bonds_formed_ = s_.engine_.counts.bonds_formed;
    s_.comm_.sum(&s_.bonds_formed_, 1);
  }
  void record(double target, const ShearStats* shear) override { s_.record_stage(index, stage, target, shear); }
  void reached(std::int64_t next_stage, std::int64_t next_sub) override {
    s_.cursor_ = StageCursor{};
    s_.cursor_.stage = next_stage;
    s_.cursor_.pressure = next_sub;
    s_.cursor_.started = next_stage == static_cast<std::int64_t>(index);
    // Named after the stage that ended (the cursor is already at the next one).
    if (s_.scene_.snapshot_stage_end) s_.snapshot(static_cast<std::int64_t>(index));
    if (s_.scene_.checkpoint.stage_end) s_.checkpoint();
  }
  [[noreturn]] void failed(double target, double stress_error, double unbalanced, double mismatch) override {
    s_.stage_failed(stage, target, stress_error, unbalanced, mismatch);
  }
  void report_shear() override { s_.report_shear(stage); }

 private:
  Simulation& s_;
};

void Simulation::run_stage(std::size_t index, const StageSpec& g, bool resume) {
  const auto* biaxial = g.as<stage::Biaxial>();
  progress_.set_task(fmt::format("stage {}/{} {}", index + 1, scene_.stages.size(), g.name),
                     biaxial ? biaxial->axial_strain : 0.0);
  if (engine_.model.damping.local_alpha != g.local_damping || engine_.model.damping.global_rate != g.global_damping ||
      engine_.model.material.mu != g.friction || engine_.model.material.mu_roll != g.rolling_friction ||
      engine_.model.rotation != g.rotation) {
    engine_.model.damping.local_alpha = g.local_damping;
    engine_.model.damping.global_rate = g.global_damping;
    engine_.model.material.mu = g.friction;
    engine_.model.material.mu_roll = g.rolling_friction;
    engine_.model.rotation = g.rotation;
    engine_.configure(engine_.model);
  }
  affine_damping_ = g.affine_damping;
  // A stage without rotation holds every spin at zero (a resumed one has them zero already).
  if (!g.rotation && !resume)
    for (std::size_t k = 0; k < engine_.particles.n_owned(); ++k) engine_.particles.w[k] = 0.0;
  // A resumed stage continues from the cursor of its checkpoint; a new one starts at its top.
  if (!resume) {
    cursor_ = StageCursor{};
    cursor_.stage = static_cast<std::int64_t>(index);
    cursor_.started = true;
    if (g.zero_strain && boundary_) {
      boundary_->set_strain_reference();
    }
  }
  SimulationStage stage(*this, index, g, resume);
  run_stage_kind(stage);
}

void Simulation::run(const RunOptions& opt) {
  namespace fs = std::filesystem;
  out_dir_ = opt.out_dir;
  quiet_ = opt.quiet;
  progress_.start(comm_.root() && !opt.quiet && (opt.progress == Progress::On || on_terminal()));
  last_checkpoint_time_ = std::chrono::steady_clock::now();
  const bool resume = !opt.restart.empty();
  // [start]: a new run that continues another's at the end of a stage (its outputs copied).
  const bool start = !resume && scene_.start.has_value();
  const bool continuing = resume || start;
  // From here on SIGTERM and SIGINT stop the run at the next step with a checkpoint.
  install_stop_handlers();
  // The output folder is checked before any work, so a refused run leaves it untouched.
  on_root([&] {
    if (resume) {
      if (!fs::is_directory(opt.out_dir))
        throw OutputError(fmt::format("--out {}: the folder of the run to continue does not exist", opt.out_dir));
    } else {
      std::error_code ec;
      if (start && fs::equivalent(scene_.start->from, opt.out_dir, ec))
        throw OutputError(fmt::format("--out {}: is the folder [start] continues from (from = {}): choose another",
                                      opt.out_dir, scene_.start->from));
      created_out_ = !fs::exists(opt.out_dir, ec);
      prepare_output_dir(opt.out_dir, opt.overwrite);
    }
  });

  const auto t0 = std::chrono::steady_clock::now();
  std::map<std::string, std::int64_t> lengths;  // output file sizes at the checkpoint
  if (resume) {
    const auto r0 = std::chrono::steady_clock::now();
    const Checkpoint ck = read_checkpoint(opt.restart, comm_);
    check_restart_scene(ck.info, opt);
    on_root([&] { check_run_folder(ck, opt); });
    release_scene_disks();  // the checkpoint's disks are the run's
    restore(ck);
    restart_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
    for (const auto& name : kOutputFiles) {
      const std::string key = std::string("len_") + name;
      lengths[name] = ck.driver.ints.count(key) ? ck.driver.ints.at(key).at(0) : -1;
    }
    if (comm_.root() && !opt.quiet)
      fmt::print("bdem: continuing from {} (step {}, written on {} rank(s))\n", opt.restart, ck.info.step,
                 ck.info.ranks);
  } else if (start) {
    const auto r0 = std::chrono::steady_clock::now();
    const Checkpoint ck = start_from(*scene_.start, opt);
    restart_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
    for (const auto& name : kOutputFiles) {
      const std::string key = std::string("len_") + name;
      lengths[name] = ck.driver.ints.count(key) ? ck.driver.ints.at(key).at(0) : -1;
    }
    if (comm_.root() && !opt.quiet)
      fmt::print("bdem: starting after stage '{}' of {} (step {})\n", scene_.stages[scene_.start->after].name,
                 scene_.start->from, ck.info.step);
  } else {
    try {
      setup();
    } catch (const SceneError&) {
      // Bad input found while setting up (a specimen that jams short of its target): like every
      // refusal, it leaves no folder behind that it made itself.
      if (comm_.root() && created_out_) {
        std::error_code ec;
        fs::remove_all(opt.out_dir, ec);
      }
      throw;
    }
  }
  on_root([&] {
    const fs::path d(opt.out_dir);
    // The folder's run is unfinished again until this one ends (summary.json marks a finished run).
    if (resume) fs::remove(d / "summary.json");
    std::vector<std::string> cols = {"step",
                                     "time",
                                     "ke",
                                     "contacts",
                                     "bonds_intact",
                                     "bonds_broken",
                                     "broken_tension",
                                     "broken_tension_shear",
                                     "broken_compression_shear",
                                     "unbalanced",
                                     "overlap_max",
                                     "dt_bound"};
    if (boundary_)
      for (const char* c : {"eps_a", "eps_v", "e", "sxx", "syy", "sxy", "wall_sxx", "wall_syy", "p", "q", "C", "Cb",
                            "m", "inertial", "ke_affine", "ke_mean", "ke_fluct", "ke_ratio"})
        cols.emplace_back(c);
    // A new run creates its files with their headers; a continued run cuts each back to its
    // length at the checkpoint (dropping what the interrupted run wrote after it) and appends.
    // A file the checkpoint does not record (an output that --force added) starts anew.
    auto open = [&](CsvFile& f, const std::string& name, const std::vector<std::string>& columns) {
      const std::string path = (d / name).string();
      const auto len = continuing ? lengths.at(name) : -1;
      f = len < 0 ? CsvFile(path, columns) : CsvFile::resume(path, len, columns);
    };
    open(history_, "history.csv", cols);
    if (!scene_.trace_particles.empty()) {
      std::vector<std::string> columns{"step", "time"};
      for (auto& c : csv_columns<kTrace>()) columns.push_back(std::move(c));
      open(particles_, "particles.csv", columns);
    }
    if (!scene_.trace_pairs.empty())
      open(pairs_, "pairs.csv", {"step", "time", "id1", "id2", "un", "us", "fn", "fs", "bonded"});
    if (scene_.bonds_possible)
      open(breakage_, "breakage.csv", {"step", "eps_a", "p", "q", "id1", "id2", "x", "y", "mode", "fn", "fs"});
    if (!scene_.stages.empty())
      open(stages_, "stages.csv",
           {"stage",
            "kind",
            "target",
            "p",
            "q",
            "e",
            "eps_v",
            "C",
            "Cb",
            "m",
            "broken_tension",
            "broken_tension_shear",
            "broken_compression_shear",
            "steps",
            "unbalanced_mean",
            "ke_ratio_mean",
            "servo_rms",
            "servo_max",
            "drift_rms",
            "drift_max",
            "centre_shift",
            "cm_shift"});
    write_file_atomic((d / "scene.resolved.toml").string(), scene_.resolved);
  });
  traces_ = !scene_.trace_particles.empty() || !scene_.trace_pairs.empty();
  if (continuing) {
    snapshots_resume();
    // A started run's own first checkpoint, so that --resume continues it even if it stops
    // before the next one.
    if (start) checkpoint();
  } else {
    // The state before the first step: a time step the contact network as it stands cannot take
    // is reported now, before the run diverges on it.
    const Stats st = gather_stats();
    check_stats(st);
    write_history(0, st);
    if (traces_) write_traces(0);
    if (scene_.snapshot_every > 0) snapshot();
  }

  const auto t_loop = std::chrono::steady_clock::now();
  const std::int64_t first_step = step_;  // a continued run times only its own steps
  last_checkpoint_time_ = t_loop;         // the wall-time interval counts from here
  auto finish_outputs = [&] {
    // The last step is always recorded, whatever the output interval.
    if (step_ % scene_.output_every != 0 && step_ != last_history_step_) {
      flush_events();
      write_history(step_, gather_stats());
    }
    flush_events();
    if (traces_ && step_ % scene_.trace_every != 0) write_traces(step_);
    if (scene_.final_state || !scene_.stages.empty()) write_final_state((fs::path(opt.out_dir) / "final.csv").string());
  };
  try {
    if (scene_.stages.empty()) {
      while (step_ < scene_.steps) {
        advance();
        if (step_ < scene_.steps) poll();
      }
    } else {
      for (auto k = static_cast<std::size_t>(cursor_.stage); k < scene_.stages.size(); ++k)
        run_stage(k, scene_.stages[k],
                  continuing && static_cast<std::int64_t>(k) == resumed_stage_ && resumed_started_);
    }
  } catch (const StageError&) {
    finish_outputs();
    throw;
  } catch (const DivergedError&) {
    // The state is not finite: nothing of it is written; the outputs so far stay as they are.
    if (comm_.root()) {
      history_.flush();
      breakage_.flush();
    }
    throw;
  }
  const auto t_end = std::chrono::steady_clock::now();
  finish_outputs();
  std::int64_t totals[2] = {static_cast<std::int64_t>(engine_.particles.n_owned()), engine_.counts.bonds_formed};
  comm_.sum(totals, 2);
  // The CPU time of every rank's process, user and system, summed: what the run cost in core
  // seconds, which a host shared with other work does not inflate as it does the wall time.
  double cpu = 0.0;
  if (rusage u{}; getrusage(RUSAGE_SELF, &u) == 0)
    cpu = static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
          1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  ExactSum cpu_sum;
  cpu_sum.add(cpu);
  comm_.sum(&cpu_sum, 1);
  cpu = cpu_sum.value();
  const double secs = std::chrono::duration<double>(t_end - t0).count();
  const double loop_secs = std::chrono::duration<double>(t_end - t_loop).count();
  if (comm_.root()) {
    history_.flush();
    const double n = static_cast<double>(totals[0]);
    const double rate = loop_secs > 0 ? n * static_cast<double>(step_ - first_step) / loop_secs : 0.0;
    // Written by a JSON library: any scene path (quotes, backslashes, non-ASCII) gives valid JSON.
    nlohmann::ordered_json j;
    j["version"] = kVersion;
    j["scene"] = scene_.path;
    j["ranks"] = comm_.size();
    j["particles"] = totals[0];
    j["steps"] = step_;
    j["wall_seconds"] = secs;
    j["cpu_seconds"] = cpu;
    j["step_loop_seconds"] = loop_secs;
    j["particle_steps_per_second"] = rate;
    j["dt"] = scene_.model.dt;
    j["critical_dt"] = scene_.critical.dt;
    j["neighbour_rebuilds"] = engine_.rebuilds();
    j["repartitions"] = domain_.repartitions();
    j["bonds_formed"] = totals[1];
    j["ghost_exchange_seconds"] = step_times_.ghosts;
    j["rebuild_seconds"] = step_times_.rebuild;
    j["checkpoints_written"] = checkpoints_written_;
    j["checkpoint_seconds"] = checkpoint_seconds_;
    j["restart_read_seconds"] = restart_seconds_;
    j["snapshot_seconds"] = snapshot_seconds_;
    // null: no disk ever touched another or a wall, so the contact network set no bound.
    j["dt_bound_min"] = std::isfinite(dt_bound_min_) ? nlohmann::ordered_json(dt_bound_min_) : nlohmann::ordered_json();
    write_file_atomic((fs::path(opt.out_dir) / "summary.json").string(), j.dump(2) + "\n");
    progress_.clear();
    if (!opt.quiet)
      fmt::print("bdem: {} steps of {} particles on {} rank(s) in {:.3f} s ({:.3g} particle-steps/s); output in {}\n",
                 step_, totals[0], comm_.size(), secs, rate, opt.out_dir);
  }
}

}  // namespace bdem
