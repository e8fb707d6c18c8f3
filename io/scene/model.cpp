// The model's tables: [material], [damping] and [bond].
#include <fmt/format.h>

#include <cmath>
#include <map>

#include "io/scene/loader.hpp"

namespace bdem::scene_io {

namespace {

using K = Keys<Scene, Loader>;

// The parts of the scene that the keys below fill.
constexpr auto bond = [](auto& s) -> auto& { return s.model.bond; };
constexpr auto damping = [](auto& s) -> auto& { return s.model.damping; };
constexpr auto material = [](auto& s) -> auto& { return s.model.material; };

/// The glued-rod stiffnesses (the defaults of MaterialParams and BondParams) divided by the
/// 0.05 m bond length (docs/physics.md §4).
void use_rod_per_length(ModelParams& m) {
  constexpr double kBondLength = 0.05;
  const MaterialParams rod;
  const BondParams rod_bond;
  m.material.kn = m.bond.knc = rod.kn / kBondLength;
  m.bond.knt = rod_bond.knt / kBondLength;
  m.material.ks = m.bond.ks = rod.ks / kBondLength;
}

/// bond.pairs: each a pair of ids, listed once.
void read_bond_pairs(const Tab& t, Loader& l) {
  std::map<PairKey, const toml::value*> seen;
  const auto* arr = t.array("pairs");
  if (!arr) return;
  std::size_t k = 0;
  for (const auto& e : *arr) {
    const std::string name = fmt::format("pairs[{}]", k++);
    const PairKey key = t.pair(e, name, "pairs = [[1, 2], [2, 3]]");
    if (auto it = seen.find(key); it != seen.end())
      t.fail(e, name, fmt::format("the pair [{}, {}] is listed twice (also at {})", key.lo, key.hi, t.at(*it->second)));
    seen[key] = &e;
    l.s.bond_pairs.push_back(key);
    l.pair_at.push_back(&e);
  }
}

/// Bonds to form need strengths: Rt > 0 and Rs > 0 (unless only a stage gives the strength).
void check_strengths(const Tab& t, Loader& l) {
  Scene& s = l.s;
  const auto& bond = s.model.bond;
  const bool only_stage_strength = !s.bond_all_contacts && s.bond_pairs.empty() && l.stages.rt_max > 0;
  if (!s.bonds_possible || only_stage_strength) return;
  const std::string why = s.bond_all_contacts    ? "all_contacts = true"
                          : l.stages.forms_bonds ? "a stage of kind \"bond\""
                                                 : fmt::format("pairs lists {} pair(s)", s.bond_pairs.size());
  if (!(bond.Rt > 0)) {
    const std::string msg = fmt::format("bonds are requested ({}) but Rt = 0; give a tensile strength Rt > 0 (N)", why);
    if (t.has("Rt")) t.fail("Rt", msg);
    t.missing("Rt", msg);
  }
  if (!(bond.Rs > 0))
    t.fail("Rs", fmt::format("bonds are requested ({}) but Rs = 0; give a shear strength Rs > 0 (N), or leave Rs "
                             "out for Rs = {} Rt",
                             why, kRsPerRt));
}

}  // namespace

const Table<Scene, Loader>& material_table() {
  static const Table<Scene, Loader> t(
      "material",
      {K::action("stiffness_set", "starting values of the five stiffnesses", {"rod", "rod_per_length"}, "rod",
                 [](Scene& s, const std::string& w) {
                   if (w == "rod_per_length") use_rod_per_length(s.model);
                 }),
       K::number("density", kPositive, "kg/m^3", "disk density", member_of(material, &MaterialParams::density)).list(),
       K::number("thickness", kPositive, "m", "length of the cylinder each disk is the cross-section of",
                 member_of(material, &MaterialParams::thickness))
           .list(),
       K::number("kn", kPositive, "N/m", "normal stiffness of an unbonded contact",
                 member_of(material, &MaterialParams::kn))
           .list("{:.4g}"),
       K::number("ks", kPositive, "N/m", "tangential stiffness of an unbonded contact",
                 member_of(material, &MaterialParams::ks))
           .list("{:.4g}"),
       K::number("mu", kNonNegative, "", "friction coefficient of unbonded and broken contacts",
                 member_of(material, &MaterialParams::mu))
           .list(),
       K::number("rolling_friction", kNonNegative, "",
                 "rolling friction coefficient of unbonded contacts: the limit moment over R_r F_n (0: none)",
                 member_of(material, &MaterialParams::mu_roll)),
       K::number("rolling_stiffness", kPositive, "", "rolling stiffness k_r over k_s R_r^2",
                 member_of(material, &MaterialParams::beta_roll))
           .then_check([](const Tab& t, Scene& s, Loader& l) {
             if (t.has("rolling_stiffness") && !s.model.material.rolling() && !l.stages.rolls)
               t.fail("rolling_stiffness",
                      "rolling_stiffness applies with rolling resistance: give rolling_friction > 0 here or in a "
                      "stage, or remove it");
           })});
  return t;
}

const Table<Scene, Loader>& damping_table() {
  static const Table<Scene, Loader> t(
      "damping",
      {K::number("local", closed_open(0, 1), "", "Cundall's local non-viscous damping",
                 member_of(damping, &DampingParams::local_alpha))
           .list(),
       K::number("global", kNonNegative, "1/s", "global (mass-proportional viscous) damping",
                 member_of(damping, &DampingParams::global_rate))
           .list(),
       K::number("normal", closed_open(0, 1), "", "normal dashpot", member_of(damping, &DampingParams::normal_ratio))
           .list(),
       K::number("shear", closed_open(0, 1), "", "shear dashpot", member_of(damping, &DampingParams::shear_ratio))
           .list(),
       K::boolean("clip_normal", "an unbonded contact never pulls", member_of(damping, &DampingParams::clip_normal))
           .list()});
  return t;
}

const Table<Scene, Loader>& bond_table() {
  static const Table<Scene, Loader> t(
      "bond",
      {K::number("knc", kPositive, "N/m", "normal stiffness of an intact bond in compression",
                 member_of(bond, &BondParams::knc))
           .list("{:.4g}"),
       K::number("knt", kPositive, "N/m", "normal stiffness of an intact bond in tension",
                 member_of(bond, &BondParams::knt))
           .list("{:.4g}"),
       K::number("ks", kPositive, "N/m", "shear stiffness of an intact bond", member_of(bond, &BondParams::ks))
           .list("{:.4g}"),
       K::number("Rt", kNonNegative, "N", "tensile strength", member_of(bond, &BondParams::Rt)).list("{:.6g}"),
       K::number("Rs", kNonNegative, "N", "shear strength at zero normal force", member_of(bond, &BondParams::Rs))
           .default_rule(fmt::format("{} `Rt`", kRsPerRt),
                         [](const Scene& s, const Loader&) { return kRsPerRt * s.model.bond.Rt; })
           .list("{:.6g}"),
       K::number("n", open_closed(0, 1), "", "exponent of the peak shear strength", member_of(bond, &BondParams::n))
           .list(),
       K::boolean("all_contacts", "bond every pair of disks that overlap", &Scene::bond_all_contacts),
       K::by_section("pairs", ValueKind::Array, "", "bonds to form").default_is("`[]`")});
  return t;
}

void read_model(Loader& l) {
  Scene& s = l.s;
  if (const auto t = l.top.table("material")) material_table().read(*t, s, l);
  if (const auto t = l.top.table("damping")) damping_table().read(*t, s, l);
  // [bond]: the law here; the listed pairs are checked once the particles are known.
  l.bond = l.top.table("bond");
  if (l.bond) {
    bond_table().read(*l.bond, s, l);
    read_bond_pairs(*l.bond, l);
    s.bonds_possible = s.bond_all_contacts || !s.bond_pairs.empty() || l.stages.forms_bonds;
    check_strengths(*l.bond, l);
  }
  if (l.stages.forms_bonds) s.bonds_possible = true;
}

void check_bond_pairs(Loader& l) {
  const Scene& s = l.s;
  const auto& bond = s.model.bond;
  for (std::size_t q = 0; q < s.bond_pairs.size(); ++q) {
    const auto& k = s.bond_pairs[q];
    const std::string name = fmt::format("pairs[{}]", q);
    for (Gid g : {k.lo, k.hi})
      if (!l.index_of(g)) l.bond->fail(*l.pair_at[q], name, fmt::format("no particle with id {}", g));
    if (s.specimen) continue;  // where the generated disks will be is not known yet
    const auto& a = s.particles[*l.index_of(k.lo)];
    const auto& b = s.particles[*l.index_of(k.hi)];
    const double gap = std::hypot(b.x - a.x, b.y - a.y) - a.r - b.r;
    if (gap >= bond.Rt / bond.knt)
      l.bond->fail(*l.pair_at[q], name,
                   fmt::format("particles {} and {} are {:.6g} m apart, beyond the {:.6g} m a bond can stretch "
                               "before it breaks (Rt/knt)",
                               k.lo, k.hi, gap, bond.Rt / bond.knt));
  }
}

}  // namespace bdem::scene_io
