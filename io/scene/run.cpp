// The run's settings: [run] (time step, length, neighbour-list skin), [output], [checkpoint] and
// [parallel].
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "io/scene/loader.hpp"

namespace bdem::scene_io {

namespace {

/// The default skin of the neighbour list, in smallest radii.
constexpr double kSkinPerRmin = 0.2;

/// What [run] finds on the way: the smallest disk and the stiffest spring, which set the
/// critical time step.
struct RunContext {
  Loader& l;
  double rmin = 0;   ///< smallest radius, m
  double mmin = 0;   ///< lightest free disk (or lightest disk), kg
  double k_max = 0;  ///< stiffest spring, N/m
};

using KR = Keys<Scene, RunContext>;
using KS = Keys<Scene, Loader>;

// The parts of the scene that the keys below fill.
constexpr auto checkpointing = [](auto& s) -> auto& { return s.checkpoint; };
constexpr auto parallel = [](auto& s) -> auto& { return s.parallel; };

/// The critical time step from the lightest disk and the stiffest springs of any pair of types
/// (the bonds' where bonds may form); refused at [run] when it is not a positive finite number.
void find_critical_step(const Tab& t, Scene& s, RunContext& c) {
  // The stiffest springs over every pair of types, the lightest disk of any type.
  const PairParams stiff = s.model.stiffest();
  const auto& bond = stiff.bond;
  double rmin = s.specimen ? c.l.specimen_rmin : s.particles[0].r, mmin = 0;
  for (const auto& p : s.particles) rmin = std::min(rmin, p.r);
  for (const auto& p : s.particles) {
    if (p.motion != Motion::Free) continue;
    const double m = s.model.disk_mass(p.type, p.r);
    if (mmin == 0 || m < mmin) mmin = m;
  }
  if (mmin == 0) mmin = s.model.min_density() * M_PI * rmin * rmin * s.model.material.thickness;
  double kn_max = stiff.kn, ks_max = stiff.ks, kw_max = 0;
  if (s.bonds_possible) {
    kn_max = std::max({kn_max, bond.knc, bond.knt});
    ks_max = std::max(ks_max, bond.ks);
  }
  double ksw_max = 0;
  for (const auto& w : s.walls) {
    kw_max = std::max(kw_max, w.kn);
    if (w.mu > 0) ksw_max = std::max(ksw_max, w.ks);
  }
  const auto& damp = s.model.damping;
  // Rolling resistance in any stage counts (a stage may turn it on).
  const bool rolling = s.model.material.rolling() || c.l.stages.rolls;
  s.critical = critical_step(mmin, kn_max, ks_max, kw_max, damp.normal_ratio, damp.shear_ratio, ksw_max,
                             rolling ? s.model.material.beta_roll : 0.0);
  c.rmin = rmin;
  c.mmin = mmin;
  c.k_max = std::max({kn_max, ks_max, kw_max, ksw_max});
  if (!(s.critical.dt > 0) || !std::isfinite(s.critical.dt))
    t.fail(t.value(), "dt",
           fmt::format("the critical time step {} s is not a positive finite number (lightest disk {} kg, "
                       "stiffest spring {} N/m)",
                       s.critical.dt, mmin, c.k_max));
}

/// run.dt: the critical step first, then dt itself (at most the critical step).
void read_dt(const Tab& t, Scene& s, RunContext& c) {
  find_critical_step(t, s, c);
  if (t.has("dt") && t.has("dt_factor"))
    t.fail("dt", fmt::format("give either dt or dt_factor, not both (dt_factor at {})", t.at(*t.get("dt_factor"))));
  if (!t.has("dt")) return;
  s.dt_given = true;
  s.model.dt = t.positive("dt", 0);
  if (s.model.dt > s.critical.dt && !c.l.allow_unstable_dt)
    t.fail("dt", fmt::format("dt = {:.6g} s is above the critical time step {:.6g} s ({}, lightest free disk "
                             "{:.4g} kg, stiffest spring {:.4g} N/m); use dt <= {:.6g} s or dt_factor (or "
                             "--allow-unstable-dt for a stability study)",
                             s.model.dt, s.critical.dt, s.critical.mode, c.mmin, c.k_max, s.critical.dt));
}

void read_steps(const Tab& t, Scene& s, RunContext&) {
  if (t.has("steps") && t.has("duration"))
    t.fail("duration", fmt::format("give either steps or duration, not both (steps at {})", t.at(*t.get("steps"))));
  if (t.has("steps")) s.steps = t.integer("steps", 0, 0, kMaxSteps);
}

/// run.duration, then whether the scene has a length at all (steps, duration or stages).
void read_duration(const Tab& t, Scene& s, RunContext& c) {
  const bool stages = c.l.top.has("stages");
  if (t.has("duration")) {
    const double dur = t.positive("duration", 0);
    const double n = std::ceil(dur / s.model.dt - 1e-9);
    if (!(n <= static_cast<double>(kMaxSteps)))
      t.fail("duration", fmt::format("duration {} s at dt = {:.6g} s is {:.4g} steps, more than the {} a run can take",
                                     dur, s.model.dt, n, kMaxSteps));
    s.steps = static_cast<std::int64_t>(n);
  } else if (!t.has("steps") && !stages) {
    t.missing("steps", "give steps (a number of steps) or duration (s), or load [[stages]]");
  }
  if (stages && (t.has("steps") || t.has("duration"))) {
    const char* k = t.has("steps") ? "steps" : "duration";
    t.fail(k, "a scene with [[stages]] runs its stages; each stage sets its own length");
  }
}

/// run.skin. The default does not follow the bonds' strength: a bond that can open wider than
/// the default skin (with a tenth to spare) is refused, unless the scene gives the skin itself.
void read_skin(const Tab& t, Scene& s, RunContext& c) {
  const auto& bond = s.model.bond;
  const auto& stages = c.l.stages;
  double knt = bond.knt;  // the softest tension spring of any pair of types
  for (std::size_t a = 0; a < s.model.n_types(); ++a)
    for (std::size_t b = a; b < s.model.n_types(); ++b)
      knt = std::min(knt, s.model.pair(static_cast<TypeId>(a), static_cast<TypeId>(b)).bond.knt);
  const double gap_max = s.bonds_possible ? std::max(bond.Rt, stages.rt_max) / knt : 0.0;
  s.model.skin = t.positive("skin", kSkinPerRmin * c.rmin);
  if (!t.has("skin") && 1.1 * gap_max > s.model.skin) {
    const bool in_stage = stages.rt_max > bond.Rt && stages.rt_at;
    const std::string key = in_stage ? fmt::format("stages[{}].Rt", stages.rt_stage) : "bond.Rt";
    const std::string where = in_stage                          ? c.l.src.at(*stages.rt_at)
                              : c.l.bond && c.l.bond->has("Rt") ? c.l.src.at(*c.l.bond->get("Rt"))
                                                                : s.path;
    throw SceneError(fmt::format(
        "{}: {}: a bond of Rt = {:.6g} N opens Rt/knt = {:.6g} m before it breaks, and the neighbour list's "
        "default skin, {} r_min = {:.6g} m, is shorter than 1.1 Rt/knt = {:.6g} m, so an intact bond could "
        "leave the list; lower Rt, raise bond.knt, or give run.skin >= {:.6g} m (every pair closer than the "
        "skin is tracked: a longer skin costs time and memory)",
        where, key, gap_max * knt, gap_max, kSkinPerRmin, s.model.skin, 1.1 * gap_max, 1.1 * gap_max));
  }
  if (s.model.skin < gap_max)
    t.fail("skin", fmt::format("the skin {:.6g} m is shorter than the longest a bond can stretch, Rt/knt = {:.6g} m",
                               s.model.skin, gap_max));
}

const Table<Scene, RunContext>& run_table() {
  static const Table<Scene, RunContext> t(
      "run",
      {KR::vec2("gravity", "m/s^2", "body force per unit mass",
                [](auto& s) { return std::tie(s.model.gx, s.model.gy); }),
       KR::custom("dt", ValueKind::Number, "s", "time step", read_dt).no_default().either("dt_factor"),
       KR::number("dt_factor", open_closed(0, 1), "", "when `dt` is not given, `dt = dt_factor * critical step`",
                  &Scene::dt_factor)
           .then_check([](const Tab&, Scene& s, RunContext&) {
             if (!s.dt_given) s.model.dt = s.dt_factor * s.critical.dt;
           }),
       KR::custom("steps", ValueKind::Integer, "", "number of steps", read_steps).no_default().either("duration"),
       KR::custom("duration", ValueKind::Number, "s", "simulated time", read_duration).no_default(),
       KR::custom("skin", ValueKind::Number, "m", "neighbour-list margin", read_skin)
           .default_is(fmt::format("{} r_min", kSkinPerRmin)),
       KR::word("rebuild_frame", "what a disk's drift since the last neighbour-list rebuild is measured from",
                {{"box", true}, {"absolute", false}}, &Scene::rebuild_box)});
  return t;
}

const Table<Scene, Loader>& output_table() {
  static const Table<Scene, Loader> t(
      "output",
      {KS::integer("every", 1, kMaxSteps, "steps", "interval of the rows of `history.csv`", &Scene::output_every),
       KS::integer("trace_every", 1, kMaxSteps, "steps", "interval of the rows of `particles.csv` and `pairs.csv`",
                   &Scene::trace_every)
           .default_is("`every`"),
       KS::by_section("trace_particles", ValueKind::Array, "", "disks written to `particles.csv`").default_is("`[]`"),
       KS::by_section("trace_pairs", ValueKind::Array, "", "pairs written to `pairs.csv`").default_is("`[]`"),
       KS::boolean("final_state", "write `final.csv`", &Scene::final_state),
       KS::integer("snapshot_every", 0, kMaxSteps, "steps", "write an HDF5 snapshot", &Scene::snapshot_every),
       KS::boolean("snapshot_stage_end", "write a snapshot at the end of every stage", &Scene::snapshot_stage_end),
       KS::by_section("snapshot_strains", ValueKind::Array, "", "write a snapshot where a biaxial stage first reaches")
           .default_is("`[]`")});
  return t;
}

const Table<Scene, Loader>& checkpoint_table() {
  static const Table<Scene, Loader> t(
      "checkpoint",
      {KS::integer("every", 0, kMaxSteps, "steps", "a checkpoint every this many steps",
                   member_of(checkpointing, &Scene::Checkpointing::every)),
       KS::number("seconds", kNonNegative, "s", "a checkpoint when this much wall time has passed since the last one",
                  member_of(checkpointing, &Scene::Checkpointing::seconds)),
       KS::boolean("stage_end", "a checkpoint at the end of every stage",
                   member_of(checkpointing, &Scene::Checkpointing::stage_end)),
       KS::integer("keep", 1, 1000000, "", "the newest checkpoints kept",
                   member_of(checkpointing, &Scene::Checkpointing::keep))});
  return t;
}

/// output.snapshot_strains: increasing axial strains in (0, 1).
void read_snapshot_strains(const Tab& t, Scene& s) {
  const auto* arr = t.array("snapshot_strains");
  if (!arr) return;
  std::size_t k = 0;
  for (const auto& e : *arr) {
    const std::string name = fmt::format("snapshot_strains[{}]", k++);
    if (!(e.is_floating() || e.is_integer())) t.fail(e, name, "expected a number (axial strain)");
    const double v = t.number(e, name);
    if (!(v > 0 && v < 1)) t.fail(e, name, fmt::format("expected 0 < strain < 1, got {}", v));
    if (!s.snapshot_strains.empty() && v <= s.snapshot_strains.back()) t.fail(e, name, "strains must increase");
    s.snapshot_strains.push_back(v);
  }
}

/// output.trace_particles and output.trace_pairs: existing particles, each listed once.
void read_traces(const Tab& t, Loader& l) {
  Scene& s = l.s;
  if (const auto* arr = t.array("trace_particles")) {
    std::map<Gid, const toml::value*> seen;
    std::size_t k = 0;
    for (const auto& e : *arr) {
      const std::string name = fmt::format("trace_particles[{}]", k++);
      const Gid g = t.gid(e, name);
      if (!l.index_of(g)) t.fail(e, name, fmt::format("no particle with id {}", g));
      if (auto it = seen.find(g); it != seen.end())
        t.fail(e, name, fmt::format("particle {} is listed twice (also at {})", g, t.at(*it->second)));
      seen[g] = &e;
      s.trace_particles.push_back(g);
    }
  }
  if (const auto* arr = t.array("trace_pairs")) {
    std::map<PairKey, const toml::value*> seen;
    std::size_t k = 0;
    for (const auto& e : *arr) {
      const std::string name = fmt::format("trace_pairs[{}]", k++);
      const PairKey key = t.pair(e, name, "trace_pairs = [[1, 2]]");
      for (Gid g : {key.lo, key.hi})
        if (!l.index_of(g)) t.fail(e, name, fmt::format("no particle with id {}", g));
      if (auto it = seen.find(key); it != seen.end())
        t.fail(e, name,
               fmt::format("the pair [{}, {}] is listed twice (also at {})", key.lo, key.hi, t.at(*it->second)));
      seen[key] = &e;
      s.trace_pairs.push_back(key);
    }
  }
}

}  // namespace

const TableInfo& run_info() { return run_table().info(); }
const TableInfo& output_info() { return output_table().info(); }
const TableInfo& checkpoint_info() { return checkpoint_table().info(); }

const Table<Scene, Loader>& parallel_table() {
  static const Table<Scene, Loader> t(
      "parallel",
      {KS::boolean("repartition", "re-partition when the load is imbalanced or the specimen outgrows the grid",
                   member_of(parallel, &ParallelSettings::repartition))
           .list(),
       KS::number("imbalance", closed(1.0, 1e9), "", "re-partition when max/mean owned particles per rank exceeds this",
                  member_of(parallel, &ParallelSettings::imbalance))
           .list(),
       KS::integer("blocks_per_rank", 1, std::int64_t{1} << 20, "", "target number of partition blocks per rank",
                   member_of(parallel, &ParallelSettings::blocks_per_rank))
           .list(),
       KS::boolean("simd", "where the build has AVX-512", member_of(parallel, &ParallelSettings::simd))});
  return t;
}

void read_run(Loader& l) {
  Scene& s = l.s;
  const auto run = l.top.table("run");
  if (!run)
    throw SceneError(fmt::format(
        "{}: run: missing table [run]; it needs steps or duration (and optionally dt or dt_factor)", s.path));
  RunContext c{l};
  run_table().read(*run, s, c);
  if (const auto d = l.top.table("damping"); d && s.model.damping.global_rate * s.model.dt >= 1.0)
    d->fail("global", l.too_much_global(s.model.damping.global_rate));
}

void read_outputs(Loader& l) {
  Scene& s = l.s;
  if (const auto t = l.top.table("output")) {
    output_table().read(*t, s, l);
    read_snapshot_strains(*t, s);
    read_traces(*t, l);
  }
  if (s.trace_every == 0) s.trace_every = s.output_every;
  if (const auto t = l.top.table("checkpoint")) checkpoint_table().read(*t, s, l);
}

std::string Loader::too_much_global(double c) const {
  // Global damping removes c dt of a disk's velocity a step: at c dt >= 1 it would reverse it.
  return fmt::format(
      "c dt = {:.3g} with dt = {:.6g} s: global damping needs c dt < 1 (c < {:.6g} 1/s), or it "
      "would reverse velocities instead of damping them",
      c * s.model.dt, s.model.dt, 1.0 / s.model.dt);
}

}  // namespace bdem::scene_io
