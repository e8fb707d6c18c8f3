// The test programme: [[stages]], each of one kind, and [start].
#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <type_traits>
#include <utility>
#include <variant>

#include "io/scene/loader.hpp"

namespace bdem::scene_io {

namespace {

using Params = StageSpec::Params;

/// The index of kind K among StageSpec::Params' alternatives.
template <class K, std::size_t I = 0>
constexpr std::size_t index_of() {
  if constexpr (std::is_same_v<std::variant_alternative_t<I, Params>, K>)
    return I;
  else
    return index_of<K, I + 1>();
}
/// The keys' mask of one kind, of several, and of the stage's own kind.
template <class... K>
constexpr KindMask bits = ((1u << index_of<K>()) | ...);
KindMask bit_of(const StageSpec& g) { return 1u << g.params.index(); }
/// The kinds whose walls are servo-controlled.
constexpr KindMask kServo = []<std::size_t... I>(std::index_sequence<I...>) {
  return ((std::variant_alternative_t<I, Params>::servo ? 1u << I : 0u) | ...);
}
(std::make_index_sequence<std::variant_size_v<Params>>{});

/// The parameters of kind K of a stage (a key's field: `member_of(part<Biaxial>, &Biaxial::confining)`).
/// Writing, the stage is of kind K (its keys are read only then); reading a stage of another kind
/// gives K's defaults (the key table reads each key's default from a fresh stage, of the first kind).
template <class K>
constexpr auto part = [](auto& g) -> auto& {
  if constexpr (std::is_const_v<std::remove_reference_t<decltype(g)>>) {
    static const K defaults{};
    const K* k = std::get_if<K>(&g.params);
    return k ? *k : defaults;
  } else {
    return std::get<K>(g.params);
  }
};

using stage::Biaxial;
using stage::Bond;
using stage::Consolidate;
using stage::Isotropic;
using stage::Run;

/// Default ramp of a biaxial stage's axial speed, in axial strain (at most half the stage).
constexpr double kRampStrain = 0.01;
/// A shear's servo must follow the specimen as it dilates and as bonds fail: the full gain, and
/// a looser stress tolerance for what counts as quasi-static (docs/scene-format.md, "Stress
/// control").
constexpr double kBiaxialServoGain = 1.0;
constexpr double kBiaxialStressTol = 0.02;

/// What the stages' defaults and checks need beyond the stage.
struct StageContext {
  const Loader& l;
  bool damping_local_given = false;  ///< the scene gives [damping] local
  bool box = false;                  ///< the walls hold a box of four (normals +x, -x, +y and -y)
  double rt_so_far = 0;              ///< N, the bonds' strength in force (a bond stage without Rt keeps it)
};

/// What the reading of a stage does for its kind beyond the kind's keys: the checks of its own
/// keys (before they are read and after), what a stage of it does in words, and a key of other
/// kinds that it refuses with a reason of its own.
struct StageKind {
  const char* name;
  Params make;  ///< a stage of the kind, its keys at their defaults
  void (*before)(const Tab&, StageSpec&, StageContext&);
  void (*after)(const Tab&, StageSpec&, StageContext&);
  std::string (*summary)(const StageSpec&);
  const char* refused = nullptr;
  const char* because = nullptr;
};

void nothing(const Tab&, StageSpec&, StageContext&) {}

/// The rules of kind K (one specialization per kind below).
template <class K>
StageKind rules();

template <class K>
StageKind row(std::string (*summary)(const StageSpec&), void (*before)(const Tab&, StageSpec&, StageContext&) = nothing,
              void (*after)(const Tab&, StageSpec&, StageContext&) = nothing) {
  return {K::name, K{}, before, after, summary};
}

template <>
StageKind rules<Consolidate>() {
  return row<Consolidate>(
      [](const StageSpec& g) {
        const auto& k = std::get<Consolidate>(g.params);
        return fmt::format("walls to {} Pa (x) and {} Pa (y)", k.stress_x, k.stress_y);
      },
      [](const Tab& t, StageSpec&, StageContext&) {
        if (t.has("stress") && (t.has("stress_x") || t.has("stress_y")))
          t.fail("stress", "give stress (all walls) or stress_x and stress_y, not both");
        if (!t.has("stress") && !(t.has("stress_x") && t.has("stress_y")))
          t.missing("stress", "give the target stress (Pa) of all walls, or stress_x and stress_y");
      });
}

template <>
StageKind rules<Bond>() {
  return row<Bond>(
      [](const StageSpec& g) {
        const auto& k = std::get<Bond>(g.params);
        return k.Rt > 0 ? fmt::format("every contact, Rt {} N, Rs {} N", k.Rt, k.Rs) : std::string("every contact");
      },
      nothing,
      [](const Tab& t, StageSpec& g, StageContext& c) {
        const double rt = std::get<Bond>(g.params).Rt;
        if (rt < 0 && !(c.rt_so_far > 0))
          t.missing("Rt", "a bond stage needs a tensile strength: give Rt here, in an earlier bond stage or in [bond]");
        if (rt > 0) c.rt_so_far = rt;
      });
}

template <>
StageKind rules<Isotropic>() {
  return row<Isotropic>([](const StageSpec& g) {
    return fmt::format("pressures {} Pa", fmt::join(std::get<Isotropic>(g.params).pressures, ", "));
  });
}

template <>
StageKind rules<Biaxial>() {
  StageKind k = row<Biaxial>(
      [](const StageSpec& g) {
        const auto& b = std::get<Biaxial>(g.params);
        std::string what = fmt::format("sigma_2 {} Pa, {} to axial strain {}", b.confining,
                                       b.strain_rate > 0 ? fmt::format("strain rate {} 1/s", b.strain_rate)
                                                         : fmt::format("inertial number {}", b.inertial),
                                       b.axial_strain);
        if (b.ramp_strain > 0) what += fmt::format(", speed ramped up over axial strain {}", b.ramp_strain);
        return what;
      },
      [](const Tab& t, StageSpec&, StageContext&) {
        if (t.has("strain_rate") == t.has("inertial"))
          t.fail(t.value(), "strain_rate", "give exactly one of strain_rate (1/s) or inertial (the inertial number)");
      });
  // A biaxial stage ends at its strain, not at an equilibrium: balance_tol would do nothing.
  // Its stress_tol, unbalanced_tol and check_every say what quasi-static means for the stage.
  k.refused = "balance_tol";
  k.because =
      "it ends at its axial_strain, without an equilibrium check (balance_tol belongs to consolidate and isotropic "
      "stages)";
  return k;
}

template <>
StageKind rules<Run>() {
  return row<Run>([](const StageSpec& g) { return fmt::format("{} steps", std::get<Run>(g.params).steps); });
}

/// The rules of every kind, in the order of StageSpec::Params' alternatives.
const std::vector<StageKind>& stage_kinds() {
  static const std::vector<StageKind> kinds = []<std::size_t... I>(std::index_sequence<I...>) {
    return std::vector<StageKind>{rules<std::variant_alternative_t<I, Params>>()...};
  }
  (std::make_index_sequence<std::variant_size_v<Params>>{});
  return kinds;
}

const StageKind& stage_kind(const StageSpec& g) { return stage_kinds()[g.params.index()]; }

std::vector<std::string> kind_words() {
  std::vector<std::string> w;
  for (const auto& k : stage_kinds()) w.emplace_back(k.name);
  return w;
}

/// isotropic: the pressures, in order, each > 0.
void read_pressures(const Tab& t, StageSpec& g, StageContext&) {
  auto& pressures = std::get<Isotropic>(g.params).pressures;
  const auto* ps = t.array("pressures");
  if (!ps || ps->empty()) t.missing("pressures", "give the target pressures in order, e.g. [25e3, 37.5e3]");
  for (const auto& v : *ps) {
    const double x = t.number(v, "pressures");
    if (!(x > 0)) t.fail(v, "pressures", fmt::format("expected positive pressures (Pa), got {}", x));
    pressures.push_back(x);
  }
}

using KG = Keys<StageSpec, StageContext>;

bool biaxial(const StageSpec& g) { return g.as<Biaxial>() != nullptr; }

const Table<StageSpec, StageContext>& stage_table() {
  constexpr KindMask consolidate = bits<Consolidate>, biax = bits<Biaxial>, bond = bits<Bond>;
  static const Table<StageSpec, StageContext> t(
      "stages[]",
      {KG::action("kind", "what the stage does", kind_words(), "",
                  [](StageSpec& g, const std::string& word) {
                    for (const auto& k : stage_kinds())
                      if (word == k.name) g.params = k.make;
                  })
           .required("give kind = " + quoted_alternatives(kind_words())),
       KG::string("name", "name used in messages", &StageSpec::name)
           .default_rule("the kind",
                         [](const StageSpec& g, const StageContext&) { return std::string(g.kind_name()); }),
       // consolidate: `stress` is the target of both pairs of walls, which stress_x and stress_y replace.
       KG::number("stress", kPositive, "Pa", "consolidate: target stress of all four walls",
                  member_of(part<Consolidate>, &Consolidate::stress_x))
           .for_kinds(consolidate)
           .no_default()
           .then_check([](const Tab& t, StageSpec& g, StageContext&) {
             auto& k = std::get<Consolidate>(g.params);
             if (t.has("stress")) k.stress_y = k.stress_x;
           }),
       KG::number("stress_x", kPositive, "Pa", "consolidate: target of the side walls",
                  member_of(part<Consolidate>, &Consolidate::stress_x))
           .for_kinds(consolidate)
           .default_is("`stress`"),
       KG::number("stress_y", kPositive, "Pa", "consolidate: target of the bottom and top walls",
                  member_of(part<Consolidate>, &Consolidate::stress_y))
           .for_kinds(consolidate)
           .default_is("`stress`"),
       KG::custom("pressures", ValueKind::Array, "Pa", "isotropic: targets in order", read_pressures)
           .for_kinds(bits<Isotropic>)
           .required("give the target pressures in order, e.g. [25e3, 37.5e3]"),
       KG::number("confining", kPositive, "Pa", "biaxial: sigma_2 held by the servo-controlled side walls",
                  member_of(part<Biaxial>, &Biaxial::confining))
           .for_kinds(biax)
           .required("give the confining stress sigma_2 (Pa)"),
       KG::number("strain_rate", kPositive, "1/s", "biaxial: axial strain rate",
                  member_of(part<Biaxial>, &Biaxial::strain_rate))
           .for_kinds(biax)
           .no_default(),
       KG::number("inertial", open_closed(0, 1), "", "biaxial: instead of `strain_rate`, the inertial number",
                  member_of(part<Biaxial>, &Biaxial::inertial))
           .for_kinds(biax)
           .no_default(),
       KG::number("axial_strain", open_closed(0, 0.9), "", "biaxial: the stage ends at this axial strain",
                  member_of(part<Biaxial>, &Biaxial::axial_strain))
           .for_kinds(biax)
           .required("give the axial strain at which to stop, e.g. 0.16"),
       KG::integer("steps", 1, kMaxSteps, "steps", "run: steps with the walls at rest",
                   member_of(part<Run>, &Run::steps))
           .for_kinds(bits<Run>)
           .required("give the number of steps to run"),
       KG::number("Rt", kPositive, "N", "bond: tensile strength of the bonds formed", member_of(part<Bond>, &Bond::Rt))
           .for_kinds(bond)
           .default_is("`bond.Rt`"),
       KG::number("Rs", kPositive, "N", "bond: shear strength", member_of(part<Bond>, &Bond::Rs))
           .for_kinds(bond)
           .default_rule(fmt::format("{} `Rt`", kRsPerRt),
                         [](const StageSpec& g, const StageContext&) {
                           const double rt = std::get<Bond>(g.params).Rt;
                           return rt > 0 ? kRsPerRt * rt : -1.0;
                         }),
       KG::number("stress_tol", open_closed(0, 1), "", "equilibrium (consolidate, isotropic)", &StageSpec::stress_tol)
           .for_kinds(kServo)
           .default_rule(
               fmt::format("{}; biaxial {}", StageSpec{}.stress_tol, kBiaxialStressTol),
               [](const StageSpec& g, const StageContext&) { return biaxial(g) ? kBiaxialStressTol : g.stress_tol; }),
       KG::number("unbalanced_tol", open_closed(0, 1), "", "equilibrium (consolidate, isotropic)",
                  &StageSpec::unbalanced_tol)
           .for_kinds(kServo),
       KG::number("servo_gain", open_closed(0, 1), "", "servo gain", &StageSpec::servo_gain)
           .for_kinds(kServo)
           .default_rule(
               fmt::format("{}; biaxial {:.1f}", StageSpec{}.servo_gain, kBiaxialServoGain),
               [](const StageSpec& g, const StageContext&) { return biaxial(g) ? kBiaxialServoGain : g.servo_gain; }),
       KG::number("max_wall_speed", kNonNegative, "m/s", "cap of a servo wall's speed", &StageSpec::max_wall_speed)
           .for_kinds(kServo)
           .default_is("1e-4 d_min per step"),
       KG::integer("check_every", 1, kMaxSteps, "steps", "interval of the equilibrium checks", &StageSpec::check_every)
           .for_kinds(kServo),
       KG::integer("max_steps", 1, kMaxSteps, "steps", "step budget of the stage", &StageSpec::max_steps),
       KG::boolean("zero_strain", "measure strains from the start of this stage", &StageSpec::zero_strain)
           .default_rule("`true` for biaxial, else `false`",
                         [](const StageSpec& g, const StageContext&) { return biaxial(g); }),
       // Quasi-static stages damp with Cundall's local damping: the scene's [damping] local if it
       // gives one, else the stage's own default; a bond or run stage keeps the scene's damping.
       KG::number("local_damping", closed_open(0, 1), "", "Cundall's local damping during the stage",
                  &StageSpec::local_damping)
           .default_rule(
               fmt::format("`damping.local` if given, else {} (run: `damping.local`)", StageSpec{}.local_damping),
               [](const StageSpec& g, const StageContext& c) {
                 const double scene = c.l.s.model.damping.local_alpha;
                 return g.servo() && !c.damping_local_given ? g.local_damping : scene;
               }),
       KG::number("friction", kNonNegative, "",
                  "friction coefficient of unbonded (and broken) contacts during the stage", &StageSpec::friction)
           .default_rule("`material.mu`",
                         [](const StageSpec&, const StageContext& c) { return c.l.s.model.material.mu; })
           .then_check([](const Tab& t, StageSpec&, StageContext& c) {
             if (c.l.s.model.types.several() && t.has("friction"))
               t.fail("friction",
                      "with several [[types]] each pair of types keeps its own mu ([[types]], [[type_pairs]]); a "
                      "stage cannot set one friction for all");
           }),
       KG::number("rolling_friction", kNonNegative, "",
                  "rolling friction coefficient of unbonded contacts during the stage (0: none)",
                  &StageSpec::rolling_friction)
           .default_rule("`material.rolling_friction`",
                         [](const StageSpec&, const StageContext& c) { return c.l.s.model.material.mu_roll; }),
       KG::boolean("rotation", "false: no disk turns during the stage", &StageSpec::rotation),
       KG::word("damping_frame", "the velocity local damping opposes", {{"affine", true}, {"absolute", false}},
                &StageSpec::affine_damping)
           .default_rule(
               "`\"affine\"` for biaxial, else `\"absolute\"`",
               [](const StageSpec& g, const StageContext&) { return std::string(biaxial(g) ? "affine" : "absolute"); })
           .then_check([](const Tab& t, StageSpec& g, StageContext& c) {
             if (g.affine_damping && !c.box)
               t.fail("damping_frame",
                      "\"affine\" measures velocities from the deformation of a box of four walls ([box] or "
                      "[[walls]]), which this scene lacks");
           }),
       KG::number("ramp_strain", closed(0, 1), "", "biaxial: the axial walls' speed grows linearly from 0 to full",
                  member_of(part<Biaxial>, &Biaxial::ramp_strain))
           .for_kinds(biax)
           .default_rule(fmt::format("{} (at most half of `axial_strain`)", kRampStrain),
                         [](const StageSpec& g, const StageContext&) {
                           return std::min(kRampStrain, 0.5 * std::get<Biaxial>(g.params).axial_strain);
                         })
           .then_check([](const Tab& t, StageSpec& g, StageContext&) {
             const auto& b = std::get<Biaxial>(g.params);
             if (b.ramp_strain >= b.axial_strain)
               t.fail("ramp_strain", fmt::format("the ramp ({}) must end before the stage does (axial_strain = {})",
                                                 b.ramp_strain, b.axial_strain));
           }),
       KG::number("balance_tol", open_closed(0, 1), "", "equilibrium (consolidate, isotropic)", &StageSpec::balance_tol)
           .for_kinds(bits<Consolidate, Isotropic>),
       KG::number("global_damping", kNonNegative, "1/s", "global damping during the stage", &StageSpec::global_damping)
           .default_rule("`damping.global`",
                         [](const StageSpec&, const StageContext& c) { return c.l.s.model.damping.global_rate; })
           .then_check([](const Tab& t, StageSpec& g, StageContext& c) {
             if (t.has("global_damping") && g.global_damping * c.l.s.model.dt >= 1.0)
               t.fail("global_damping", c.l.too_much_global(g.global_damping));
           }),
       KG::word("servo_walls", "how the servo moves the walls", {{"pair", true}, {"each", false}},
                &StageSpec::paired_walls)
           .for_kinds(kServo)
           .default_rule("`\"pair\"` for biaxial, else `\"each\"`", [](const StageSpec& g, const StageContext&) {
             return std::string(biaxial(g) ? "pair" : "each");
           })});
  return t;
}

/// Keys of other kinds are refused, so that a misplaced key is not silently ignored.
void refuse_other_kinds(const Tab& t, const StageSpec& g) {
  const StageKind& kind = stage_kind(g);
  for (const auto& k : stage_table().keys()) {
    const std::string& name = k.info.name;
    if ((k.info.kinds & bit_of(g)) || !t.has(name)) continue;
    const bool own_reason = kind.refused && name == kind.refused;
    t.fail(name, fmt::format("not a key of a stage of kind {}{}", show_str(kind.name),
                             own_reason ? std::string(": ") + kind.because : std::string()));
  }
}

/// Keys that several kinds take are read first, then the stage's own kind's.
bool shared_key(const Key<StageSpec, StageContext>& k) { return std::popcount(k.info.kinds) > 1; }

StageSpec read_stage(const Tab& t, StageContext& c) {
  const auto& table = stage_table();
  StageSpec g;
  g.where = t.at();
  table.read(t, g, c, [](const auto& k) { return k.info.name == "kind" || k.info.name == "name"; });
  refuse_other_kinds(t, g);
  const StageKind& kind = stage_kind(g);
  if (g.servo() && !c.box)
    t.fail(t.value(), "kind",
           fmt::format("a {} stage needs a box of four walls with normals +x, -x, +y and -y ([box] or [[walls]])",
                       kind.name));
  table.read(t, g, c, [](const auto& k) { return shared_key(k) && k.info.name != "kind" && k.info.name != "name"; });
  const auto own = [&](const Key<StageSpec, StageContext>& k) { return k.info.kinds == bit_of(g); };
  table.require(t, own);
  kind.before(t, g, c);
  table.read(t, g, c, own);
  kind.after(t, g, c);
  return g;
}

/// [start] as given: the run folder and the stage's name.
struct StartKeys {
  std::string from, after;
};

const Table<StartKeys, Loader>& start_table() {
  using K = Keys<StartKeys, Loader>;
  static const Table<StartKeys, Loader> t(
      "start", {K::string("from", "the output folder of the other run", &StartKeys::from)
                    .required("give from = \"RUN_FOLDER\": the output folder of a run of the same preparation"),
                K::string("after", "the stage of this scene whose end the run starts from", &StartKeys::after)
                    .required("give after = \"STAGE_NAME\": the stage whose end the run starts from")});
  return t;
}

}  // namespace

const TableInfo& stages_info() { return stage_table().info(); }
const TableInfo& start_info() { return start_table().info(); }

std::string stage_summary(const StageSpec& g) { return stage_kind(g).summary(g); }

StagePreview preview_stages(const Tab& top) {
  StagePreview p;
  const auto* stages = top.get("stages");
  if (!stages || !stages->is_array()) return p;
  const auto has_kind = [](const toml::value& e, const char* kind) {
    return e.is_table() && e.as_table().count("kind") && e.as_table().at("kind").is_string() &&
           e.as_table().at("kind").as_string().str == kind;
  };
  for (const auto& e : stages->as_array()) {
    p.forms_bonds = p.forms_bonds || has_kind(e, Bond::name);
    const toml::value* mr =
        e.is_table() && e.as_table().count("rolling_friction") ? &e.as_table().at("rolling_friction") : nullptr;
    p.rolls =
        p.rolls || (mr && ((mr->is_floating() && mr->as_floating() > 0) || (mr->is_integer() && mr->as_integer() > 0)));
  }
  if (!p.forms_bonds) return p;
  std::size_t index = 0;
  for (const auto& e : stages->as_array()) {
    const toml::value* rt = e.is_table() && e.as_table().count("Rt") ? &e.as_table().at("Rt") : nullptr;
    double v = 0;
    if (rt && rt->is_floating())
      v = rt->as_floating();
    else if (rt && rt->is_integer() && !integer_out_of_range(*rt))
      v = static_cast<double>(rt->as_integer());
    if (v > p.rt_max) {
      p.rt_max = v;
      p.rt_at = rt;
      p.rt_stage = index;
    }
    ++index;
  }
  return p;
}

void read_stages(Loader& l) {
  const auto* arr = l.top.array("stages");
  if (!arr) return;
  StageContext c{l};
  c.damping_local_given = l.top.has("damping") && l.top.table("damping")->has("local");
  // Servo and strain-controlled stages need the box of four walls (normals +x, -x, +y, -y), as
  // the run finds it among the walls.
  std::vector<Wall> walls;
  for (const auto& w : l.s.walls) walls.push_back(to_wall(w));
  c.box = find_wall_box(walls).complete();
  c.rt_so_far = l.s.model.bond.Rt;
  std::size_t k = 0;
  for (const auto& e : *arr) {
    const Tab t(l.src, e, fmt::format("stages[{}]", k++));
    l.s.stages.push_back(read_stage(t, c));
  }
}

void read_start(Loader& l) {
  const auto t = l.top.table("start");
  if (!t) return;
  const Scene& s = l.s;
  if (s.stages.empty())
    throw SceneError(fmt::format("{}: [start]: continues a programme of [[stages]], which this scene lacks", t->at()));
  StartKeys k;
  start_table().read(*t, k, l);
  if (k.from.empty()) t->fail("from", "expected the path of a run folder, got an empty string");
  std::vector<std::size_t> named;
  for (std::size_t i = 0; i < s.stages.size(); ++i)
    if (s.stages[i].name == k.after) named.push_back(i);
  if (named.empty()) t->fail("after", fmt::format("no stage of this scene is named {}", show_str(k.after)));
  if (named.size() > 1)
    t->fail("after", fmt::format("{} stages are named {}: give the stage to start after a name of its own",
                                 named.size(), show_str(k.after)));
  if (named.front() + 1 == s.stages.size())
    t->fail("after", fmt::format("{} is the last stage: nothing would be left to run", show_str(k.after)));
  const std::filesystem::path p(k.from);
  l.s.start = StartSpec{(p.is_absolute() ? p : l.dir / p).lexically_normal().string(), named.front()};
}

}  // namespace bdem::scene_io
