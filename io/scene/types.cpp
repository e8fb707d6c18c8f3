// The disk types: [[types]] (each type's density and contact stiffnesses, defaults from
// [material] and [bond]) and [[type_pairs]] (the values where two given types meet). The table
// they fill is ModelParams::types (core/params.hpp).
#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <vector>

#include "io/scene/loader.hpp"

namespace bdem::scene_io {

namespace {

/// One [[types]] entry: a type's own values, which its pair with itself takes.
struct TypeSpec {
  std::string name;
  double density = 0, kn = 0, ks = 0, mu = 0;  ///< kg/m^3, N/m, N/m, -
  double knc = 0, knt = 0, ks_bond = 0;        ///< N/m
};

/// One [[type_pairs]] entry: the values where the two types meet.
struct TypePairSpec {
  std::string a, b;
  double kn = 0, ks = 0, mu = 0, knc = 0, knt = 0, ks_bond = 0;
};

/// What the tables' defaults read: the loader, and for a pair the combination of its two types.
struct TypeContext {
  Loader& l;
  std::size_t index;
  PairParams combined{};  ///< [[type_pairs]]: the combination rule's values (combine())
};

using KT = Keys<TypeSpec, TypeContext>;
using KTP = Keys<TypePairSpec, TypeContext>;

/// Where two types meet without a [[type_pairs]] entry: each stiffness the series combination of
/// the two types' springs, as two half-contacts of the types' stiffnesses in series,
/// k = 2 k_a k_b / (k_a + k_b) (k_a where a = b); the friction coefficient the smaller of the two.
double series(double ka, double kb) { return ka == kb ? ka : 2.0 * ka * kb / (ka + kb); }
PairParams combine(const PairParams& a, const PairParams& b, const BondParams& strengths) {
  PairParams q;
  q.kn = series(a.kn, b.kn);
  q.ks = series(a.ks, b.ks);
  q.mu = std::min(a.mu, b.mu);
  q.bond = strengths;
  q.bond.knc = series(a.bond.knc, b.bond.knc);
  q.bond.knt = series(a.bond.knt, b.bond.knt);
  q.bond.ks = series(a.bond.ks, b.bond.ks);
  return q;
}

const Table<TypeSpec, TypeContext>& type_table() {
  static const Table<TypeSpec, TypeContext> t(
      "types[]",
      {KT::string("name", "the name particles and [packing] choose the type by", &TypeSpec::name)
           .required("every type needs a name")
           .then_check([](const Tab& t, TypeSpec& s, TypeContext& c) {
             if (s.name.empty()) t.fail("name", "expected a non-empty type name");
             if (c.l.type_of.count(s.name)) t.fail("name", fmt::format("duplicate type name {}", show_str(s.name)));
           }),
       KT::number("density", kPositive, "kg/m^3", "disk density", &TypeSpec::density)
           .default_rule("`material.density`",
                         [](const TypeSpec&, const TypeContext& c) { return c.l.s.model.material.density; }),
       KT::number("kn", kPositive, "N/m", "normal stiffness of an unbonded contact of two disks of the type",
                  &TypeSpec::kn)
           .default_rule("`material.kn`",
                         [](const TypeSpec&, const TypeContext& c) { return c.l.s.model.material.kn; }),
       KT::number("ks", kPositive, "N/m", "tangential stiffness of an unbonded contact", &TypeSpec::ks)
           .default_rule("`material.ks`",
                         [](const TypeSpec&, const TypeContext& c) { return c.l.s.model.material.ks; }),
       KT::number("mu", kNonNegative, "", "friction coefficient of unbonded and broken contacts", &TypeSpec::mu)
           .default_rule("`material.mu`",
                         [](const TypeSpec&, const TypeContext& c) { return c.l.s.model.material.mu; }),
       KT::number("knc", kPositive, "N/m", "normal stiffness of an intact bond in compression", &TypeSpec::knc)
           .default_rule("`bond.knc`", [](const TypeSpec&, const TypeContext& c) { return c.l.s.model.bond.knc; }),
       KT::number("knt", kPositive, "N/m", "normal stiffness of an intact bond in tension", &TypeSpec::knt)
           .default_rule("`bond.knt`", [](const TypeSpec&, const TypeContext& c) { return c.l.s.model.bond.knt; }),
       KT::number("ks_bond", kPositive, "N/m", "shear stiffness of an intact bond", &TypeSpec::ks_bond)
           .default_rule("`bond.ks`", [](const TypeSpec&, const TypeContext& c) { return c.l.s.model.bond.ks; })});
  return t;
}

/// The index of the type named by key `key` of `t`, refused if [[types]] has no such name.
TypeId type_named(const Tab& t, const std::string& key, const Loader& l) {
  const std::string name = t.string(key, "");
  const auto it = l.type_of.find(name);
  if (it != l.type_of.end()) return it->second;
  std::string known;
  for (const auto& [n, k] : l.type_of) known += (known.empty() ? "" : ", ") + show_str(n);
  t.fail(*t.get(key), key,
         fmt::format("no type named {}{}", show_str(name),
                     known.empty() ? std::string(" (the scene has no [[types]])") : " (the types are " + known + ")"));
}

const Table<TypePairSpec, TypeContext>& type_pair_table() {
  const auto from = [](double PairParams::*m) {
    return [m](const TypePairSpec&, const TypeContext& c) { return c.combined.*m; };
  };
  const auto from_bond = [](double BondParams::*m) {
    return [m](const TypePairSpec&, const TypeContext& c) { return c.combined.bond.*m; };
  };
  static const Table<TypePairSpec, TypeContext> t(
      "type_pairs[]",
      {KTP::string("a", "one type of the pair, a name of [[types]]", &TypePairSpec::a).required("a pair names a and b"),
       KTP::string("b", "the other type (may be a)", &TypePairSpec::b).required("a pair names a and b"),
       KTP::number("kn", kPositive, "N/m", "normal stiffness of an unbonded contact", &TypePairSpec::kn)
           .default_rule("the types' combination", from(&PairParams::kn)),
       KTP::number("ks", kPositive, "N/m", "tangential stiffness of an unbonded contact", &TypePairSpec::ks)
           .default_rule("the types' combination", from(&PairParams::ks)),
       KTP::number("mu", kNonNegative, "", "friction coefficient", &TypePairSpec::mu)
           .default_rule("the types' combination", from(&PairParams::mu)),
       KTP::number("knc", kPositive, "N/m", "normal stiffness of an intact bond in compression", &TypePairSpec::knc)
           .default_rule("the types' combination", from_bond(&BondParams::knc)),
       KTP::number("knt", kPositive, "N/m", "normal stiffness of an intact bond in tension", &TypePairSpec::knt)
           .default_rule("the types' combination", from_bond(&BondParams::knt)),
       KTP::number("ks_bond", kPositive, "N/m", "shear stiffness of an intact bond", &TypePairSpec::ks_bond)
           .default_rule("the types' combination", from_bond(&BondParams::ks))});
  return t;
}

}  // namespace

const TableInfo& types_info() { return type_table().info(); }
const TableInfo& type_pairs_info() { return type_pair_table().info(); }

TypeId particle_type(const Tab& t, const Loader& l) { return t.has("type") ? type_named(t, "type", l) : 0; }

void read_types(Loader& l) {
  Scene& s = l.s;
  const auto* arr = l.top.array("types");
  if (!arr) {
    if (const auto* pairs = l.top.array("type_pairs"); pairs && !pairs->empty())
      l.top.fail(*l.top.get("type_pairs"), "type_pairs", "pairs of types need [[types]]");
    return;
  }
  std::vector<PairParams> own;  // each type with itself
  std::vector<double> density;
  std::size_t k = 0;
  for (const auto& e : *arr) {
    const Tab t(l.src, e, fmt::format("types[{}]", k));
    if (k > std::numeric_limits<TypeId>::max())
      t.fail(t.value(), "name", fmt::format("at most {} types", std::numeric_limits<TypeId>::max() + 1));
    TypeContext c{l, k};
    TypeSpec ts;
    type_table().read(t, ts, c);
    l.type_of[ts.name] = static_cast<TypeId>(k);
    s.type_names.push_back(ts.name);
    BondParams b = s.model.bond;
    b.knc = ts.knc;
    b.knt = ts.knt;
    b.ks = ts.ks_bond;
    own.push_back({ts.kn, ts.ks, ts.mu, b});
    density.push_back(ts.density);
    ++k;
  }
  // The first type is [material] and [bond]: what the one-type code, the walls' and the stages'
  // defaults read.
  s.model.material.density = density[0];
  s.model.material.kn = own[0].kn;
  s.model.material.ks = own[0].ks;
  s.model.material.mu = own[0].mu;
  s.model.bond = own[0].bond;
  if (own.size() < 2) return;
  TypeTable& tt = s.model.types;
  tt.density = density;
  tt.pairs = LawTable<PairParams>(own.size());
  for (std::size_t a = 0; a < own.size(); ++a)
    for (std::size_t b = a; b < own.size(); ++b) tt.pairs.set(a, b, combine(own[a], own[b], s.model.bond));
  if (const auto* pairs = l.top.array("type_pairs")) {
    std::vector<std::vector<bool>> given(own.size(), std::vector<bool>(own.size(), false));
    std::size_t q = 0;
    for (const auto& e : *pairs) {
      const Tab t(l.src, e, fmt::format("type_pairs[{}]", q++));
      const TypeId a = t.has("a") ? type_named(t, "a", l) : 0, b = t.has("b") ? type_named(t, "b", l) : 0;
      TypeContext c{l, q, tt.pairs(a, b)};
      TypePairSpec ps;
      type_pair_table().read(t, ps, c);
      if (given[a][b]) t.fail("b", fmt::format("the pair {} and {} is given twice", show_str(ps.a), show_str(ps.b)));
      given[a][b] = given[b][a] = true;
      PairParams v = c.combined;
      v.kn = ps.kn;
      v.ks = ps.ks;
      v.mu = ps.mu;
      v.bond.knc = ps.knc;
      v.bond.knt = ps.knt;
      v.bond.ks = ps.ks_bond;
      tt.pairs.set(a, b, v);
    }
  }
}

}  // namespace bdem::scene_io
