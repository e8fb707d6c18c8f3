// The contact law in isolation (docs/physics.md §3): every branch against its closed form.
#include <catch2/catch.hpp>
#include <cmath>

#include "core/bond_store.hpp"
#include "core/laws/cement_bond.hpp"
#include "core/laws/frictional.hpp"

using namespace bdem;
using Catch::Matchers::WithinRel;

namespace {
BondParams study_bond() {
  BondParams b;  // rod stiffnesses, R_t = 20 kN/m, R_s = 1.75 R_t, n = 0.2
  b.Rt = 20e3;
  b.Rs = 35e3;
  return b;
}
BondLaw study_law() {
  MaterialParams m;
  return BondLaw{study_bond(), FrictionalLaw{m.kn, m.ks, m.mu}};
}
// Evaluates an intact bond at prescribed elastic forces (fn, fs).
BondLaw::Result at_forces(const BondLaw& law, double fn, double fs, double& us) {
  const double un = fn >= 0 ? fn / law.bond.knc : fn / law.bond.knt;
  us = fs / law.bond.ks;
  return law(PairKinematics{un, 0.0, 0.0}, us, Dashpot{0.0, 0.0}, true);
}
}  // namespace

TEST_CASE("unbonded contact: linear normal spring, no force when open", "[law]") {
  const FrictionalLaw f{2.1e8, 6e7, 0.2};
  double us = 0.0;
  auto r = f(1e-5, us, PairForce{0.0, 0.0}, true);
  CHECK_THAT(r.fn, WithinRel(2.1e8 * 1e-5, 1e-15));
  CHECK(r.fs == 0.0);
  us = 3e-6;
  r = f(-1e-6, us, PairForce{0.0, 0.0}, true);
  CHECK(r.fn == 0.0);
  CHECK(r.fs == 0.0);
  CHECK(us == 0.0);  // an opened contact forgets its shear history
}

TEST_CASE("unbonded contact: Coulomb slider clips and resets u_s", "[law]") {
  const FrictionalLaw f{2.1e8, 6e7, 0.2};
  const double un = 1e-5, fn = 2.1e8 * un;
  double us = 0.5 * 0.2 * fn / 6e7;  // half the friction limit: sticks
  auto r = f(un, us, PairForce{0.0, 0.0}, true);
  CHECK_THAT(r.fs, WithinRel(0.1 * fn, 1e-12));
  us = -3.0 * 0.2 * fn / 6e7;  // three times the limit, negative: slides
  r = f(un, us, PairForce{0.0, 0.0}, true);
  CHECK_THAT(r.fs, WithinRel(-0.2 * fn, 1e-12));
  CHECK_THAT(us, WithinRel(r.fs / 6e7, 1e-12));
}

TEST_CASE("unbonded contact: normal dashpot, clipped so the contact never pulls", "[law]") {
  const FrictionalLaw f{2.1e8, 6e7, 0.2};
  double us = 0.0;
  auto r = f(1e-6, us, PairForce{-1000.0, 0.0}, true);
  CHECK(r.fn == 0.0);
  r = f(1e-6, us, PairForce{-1000.0, 0.0}, false);
  CHECK_THAT(r.fn, WithinRel(2.1e8 * 1e-6 - 1000.0, 1e-12));
}

TEST_CASE("bond: compression and tension stiffness differ", "[law][bond]") {
  const auto law = study_law();
  double us = 0.0;
  auto r = law(PairKinematics{1e-5, 0.0, 0.0}, us, Dashpot{0.0, 0.0}, true);
  CHECK(r.broke == BreakMode::None);
  CHECK_THAT(r.force.fn, WithinRel(2.1e8 * 1e-5, 1e-15));
  r = law(PairKinematics{-1e-4, 0.0, 0.0}, us, Dashpot{0.0, 0.0}, true);
  CHECK(r.broke == BreakMode::None);
  CHECK_THAT(r.force.fn, WithinRel(-8e7 * 1e-4, 1e-15));  // tension: no clipping while bonded
  us = 1e-4;
  r = law(PairKinematics{0.0, 0.0, 0.0}, us, Dashpot{0.0, 0.0}, true);
  CHECK_THAT(r.force.fs, WithinRel(6e7 * 1e-4, 1e-15));  // no slider while bonded
}

TEST_CASE("bond: failure envelope R_sb = R_s (1 + Fn/Rt)^n at Fn/Rt = -0.5, 0, 1, 2", "[law][bond]") {
  const auto law = study_law();
  const double Rt = law.bond.Rt, Rs = law.bond.Rs, n = law.bond.n;
  for (const double x : {-0.5, 0.0, 1.0, 2.0}) {
    const double fn = x * Rt;
    const double peak = Rs * std::pow(1.0 + x, n);  // closed form of the envelope
    CAPTURE(x, peak);
    CHECK_THAT(bond_shear_strength(law.bond, fn), WithinRel(peak, 1e-14));
    double us = 0;
    for (const double sgn : {1.0, -1.0}) {
      auto below = at_forces(law, fn, sgn * 0.999 * peak, us);
      CHECK(below.broke == BreakMode::None);
      auto above = at_forces(law, fn, sgn * 1.001 * peak, us);
      CHECK(above.broke == (x < 0 ? BreakMode::TensionShear : BreakMode::CompressionShear));
      CHECK_THAT(above.at_failure.fs, WithinRel(sgn * 1.001 * peak, 1e-12));
    }
  }
}

TEST_CASE("bond: pure tension fails at Fn = -Rt, pure compression never fails", "[law][bond]") {
  const auto law = study_law();
  double us = 0;
  CHECK(at_forces(law, -0.999 * law.bond.Rt, 0.0, us).broke == BreakMode::None);
  const auto t = at_forces(law, -1.0001 * law.bond.Rt, 0.0, us);
  CHECK(t.broke == BreakMode::Tension);
  CHECK(t.force.fn == 0.0);  // a stretched pair has no force once the bond is gone
  CHECK(t.force.fs == 0.0);
  CHECK(us == 0.0);
  CHECK(at_forces(law, 1e3 * law.bond.Rt, 0.0, us).broke == BreakMode::None);
}

TEST_CASE("bond: after a compression-shear failure the contact carries mu Fn", "[law][bond]") {
  const auto law = study_law();
  const double fn_b = 1.0 * law.bond.Rt;
  const double peak = bond_shear_strength(law.bond, fn_b);
  double us = 0;
  const auto r = at_forces(law, fn_b, 1.01 * peak, us);
  REQUIRE(r.broke == BreakMode::CompressionShear);
  const double un = fn_b / law.bond.knc;
  const double fn_residual = law.residual.kn * un;
  CHECK_THAT(r.force.fn, WithinRel(fn_residual, 1e-14));
  CHECK_THAT(r.force.fs, WithinRel(0.2 * fn_residual, 1e-12));  // R_sbr = mu Fn
  CHECK_THAT(us, WithinRel(r.force.fs / law.residual.ks, 1e-12));
}

TEST_CASE("bond registry: a broken bond is never formed again", "[bond]") {
  BondStore b;
  const auto added = b.add({PairKey::of(3, 1), PairKey::of(1, 2), PairKey::of(1, 3)});
  CHECK(added.size() == 2);  // {1,3} listed twice
  b.mark_broken(PairKey::of(1, 3), BreakMode::TensionShear);
  CHECK(b.broken(BreakMode::TensionShear) == 1);
  CHECK(b.intact() == 1);
  CHECK(b.add({PairKey::of(1, 3)}).empty());
  CHECK(b.intact() == 1);
  CHECK_THROWS(b.mark_broken(PairKey::of(1, 3), BreakMode::Tension));
}
