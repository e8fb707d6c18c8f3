// Disk types (core/params.hpp TypeTable, LawTable): the pair table's symmetry, each pair's law
// taken by the disks' types, a head-on collision of two types against its closed form, and two
// identical types against the one-type code path, bit for bit.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>

#include "core/engine.hpp"

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kR = 0.002;                              // m
constexpr double kKA = 1.0e8, kKB = 4.0e8, kKAB = 2.0e8;  // N/m: A-A, B-B and the pair A-B

/// A model of two types, A (type 0, [material]) and B (denser and stiffer), the pair A-B given.
bdem::ModelParams two_types() {
  bdem::ModelParams m;
  m.material.kn = kKA;
  m.material.ks = 0.5 * kKA;
  m.material.mu = 0.3;
  m.types.density = {2650.0, 7800.0};
  m.types.pairs = bdem::LawTable<bdem::PairParams>(2);
  m.types.pairs.set(0, 0, m.pair(0, 0));
  m.types.pairs.set(1, 1, {kKB, 0.5 * kKB, 0.4, m.bond});
  m.types.pairs.set(0, 1, {kKAB, 0.5 * kKAB, 0.2, m.bond});
  m.skin = 0.2 * kR;
  return m;
}

double mass(const bdem::ModelParams& m, bdem::TypeId t) { return m.disk_mass(t, kR); }

}  // namespace

TEST_CASE("a type-pair table is symmetric: set(a, b) writes (a, b) and (b, a)", "[law][core]") {
  bdem::LawTable<double> t(3, -1.0);
  t.set(0, 2, 5.0);
  CHECK(t(0, 2) == 5.0);
  CHECK(t(2, 0) == 5.0);
  CHECK(t(1, 1) == -1.0);
  CHECK(t.entries().size() == 9);
  CHECK_THROWS_AS(t(3, 0), std::out_of_range);
}

TEST_CASE("each pair of types pushes with its own stiffness: F_n = k_AB overlap", "[law][core]") {
  const bdem::ModelParams m = two_types();
  const double delta = 1e-6;  // m
  // Disks 1 (A) and 2 (B) touch; disks 3 and 4 (both B) touch, far away.
  bdem::Engine e;
  e.configure(m);
  e.particles.add_owned(1, 0.0, 0.0, kR, mass(m, 0), bdem::Motion::Free, 0, 0, 0, 0, 0);
  e.particles.add_owned(2, 2 * kR - delta, 0.0, kR, mass(m, 1), bdem::Motion::Free, 0, 0, 0, 0, 1);
  e.particles.add_owned(3, 1.0, 0.0, kR, mass(m, 1), bdem::Motion::Free, 0, 0, 0, 0, 1);
  e.particles.add_owned(4, 1.0 + 2 * kR - delta, 0.0, kR, mass(m, 1), bdem::Motion::Free, 0, 0, 0, 0, 1);
  e.rebuild();
  e.compute_forces(0.0, 0);
  REQUIRE(e.contacts.size() == 2);
  for (std::size_t k = 0; k < 2; ++k) {
    const bool ab = e.particles.id[e.contacts.i[k]] == 1;
    CHECK(e.contacts.fn[k] == Approx((ab ? kKAB : kKB) * delta).epsilon(1e-9));
  }
  CHECK(e.particles.fx[1] == Approx(kKAB * delta).epsilon(1e-9));
  // The time-step estimates take the stiffest pair and the lightest type.
  CHECK(m.stiffest().kn == kKB);
  CHECK(m.min_density() == 2650.0);
}

TEST_CASE("a head-on collision of types A and B lasts pi sqrt(m_eff / k_AB) and rebounds elastically",
          "[physics][core]") {
  const bdem::ModelParams base = two_types();
  const double ma = mass(base, 0), mb = mass(base, 1), meff = ma * mb / (ma + mb);
  const double t_contact = kPi * std::sqrt(meff / kKAB);
  bdem::ModelParams m = base;
  m.dt = t_contact / 400.0;
  bdem::Engine e;
  e.configure(m);
  const double v = 0.1;  // m/s, each towards the other
  e.particles.add_owned(1, 0.0, 0.0, kR, ma, bdem::Motion::Free, v, 0, 0, 0, 0);
  e.particles.add_owned(2, 2 * kR + 1e-7, 0.0, kR, mb, bdem::Motion::Free, -v, 0, 0, 0, 1);
  e.rebuild();
  e.compute_forces(0.0, 0);
  std::int64_t first = -1, last = -1;
  for (std::int64_t s = 1; s <= 2000; ++s) {
    e.step_serial(s);
    const bool touching = e.contacts.size() > 0 && e.contacts.fn[0] > 0.0;
    if (touching && first < 0) first = s;
    if (touching) last = s;
  }
  REQUIRE(first > 0);
  const double duration = static_cast<double>(last - first + 1) * m.dt;
  CHECK(duration == Approx(t_contact).epsilon(0.01));
  // Momentum is kept and the relative velocity reverses (no dashpot, frictionless head-on).
  const double pa = ma * e.particles.vx[0], pb = mb * e.particles.vx[1];
  CHECK(pa + pb == Approx(ma * v - mb * v).epsilon(1e-9));
  CHECK(e.particles.vx[1] - e.particles.vx[0] == Approx(2 * v).epsilon(1e-3));
}

TEST_CASE("two identical types give the bits of one type", "[law][core]") {
  bdem::ModelParams one;
  one.dt = 1e-7;
  one.skin = 0.2 * kR;
  one.damping.normal_ratio = 0.1;
  bdem::ModelParams two = one;
  two.types.density = {one.material.density, one.material.density};
  two.types.pairs = bdem::LawTable<bdem::PairParams>(2, one.pair(0, 0));
  const auto run = [](const bdem::ModelParams& m, bool typed) {
    bdem::Engine e;
    e.configure(m);
    e.simd = false;
    bdem::Gid id = 1;
    for (int a = 0; a < 6; ++a)
      for (int b = 0; b < 6; ++b)
        e.particles.add_owned(id++, a * 1.9 * kR + 0.1 * kR * (b % 2), b * 1.9 * kR, kR, m.disk_mass(0, kR),
                              bdem::Motion::Free, 0.01 * (a - 2.5), -0.01 * (b - 2.5), 0, 0,
                              static_cast<bdem::TypeId>(typed ? (a + b) % 2 : 0));
    e.rebuild();
    e.compute_forces(0.0, 0);
    for (std::int64_t s = 1; s <= 200; ++s) e.step_serial(s);
    return e;
  };
  const bdem::Engine a = run(one, false), b = run(two, true);
  REQUIRE(a.particles.size() == b.particles.size());
  CHECK(std::memcmp(a.particles.x.data(), b.particles.x.data(), a.particles.size() * sizeof(double)) == 0);
  CHECK(std::memcmp(a.particles.vx.data(), b.particles.vx.data(), a.particles.size() * sizeof(double)) == 0);
  CHECK(std::memcmp(a.particles.w.data(), b.particles.w.data(), a.particles.size() * sizeof(double)) == 0);
}
