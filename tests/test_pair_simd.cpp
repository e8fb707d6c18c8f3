// The eight-lane loops (Engine::simd: contact laws eight pair-table rows at a time, kick and
// drift eight disks at a time) against the one-at-a-time loops: engines on the same disks, one
// with each loop, step for step through compression and shear of a bonded packing whose bonds
// fail in tension and in shear, under each damping case, must hold the same bits in every column
// of the pair table, in every disk's state, force and torque, and in the break events. The
// eight-lane loops run with the portable lane type in every build, and with AVX-512 where the
// build has it. The lane types' operations are compared with the scalar ones on special values.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "core/engine.hpp"
#include "core/lanes.hpp"
#if BDEM_PAIR_SIMD
#include "core/lanes_avx512.hpp"
#endif
#include "support.hpp"

using bdem::testing::kPi;

namespace {

/// Bitwise equality of two arrays of doubles (so that -0 and +0, or two NaNs, are told apart
/// or matched by their bits, not by ==).
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

/// Four walls around [0, L]^2: top and bottom closing at `v`, the sides opening at v/4.
void add_box(bdem::Engine& e, double L, double v, double kn) {
  const auto wall = [&](double px, double py, double nx, double ny, double vx, double vy) {
    e.walls.push_back(bdem::plane_wall("", px, py, nx, ny, vx, vy, kn));
  };
  wall(0.0, 0.0, 1.0, 0.0, -0.25 * v, 0.0);
  wall(L, 0.0, -1.0, 0.0, 0.25 * v, 0.0);
  wall(0.0, 0.0, 0.0, 1.0, 0.0, v);
  wall(0.0, L, 0.0, -1.0, 0.0, -v);
}

struct Setup {
  bool clip_normal = true;
  double gravity = 0.0;
  std::uint64_t seed = 3;
  double normal_ratio = 0.0, shear_ratio = 0.0;  ///< contact dashpots
  double local = 0.2;                            ///< Cundall's damping
  double global = 0.0;                           ///< global damping, 1/s
  bool frame = false;                            ///< damping relative to an affine field
  bool rotation = true;
  bool prescribed = false;  ///< every 37th disk moves at a prescribed velocity
  double rolling = 0.0;     ///< rolling friction coefficient (0: no rolling resistance)
};

/// The loops an engine runs.
enum class Loops { One, Portable, Native };

/// Disks on a jittered lattice with random velocities and spins in a 0.3 m box, bonded where they
/// touch after a first settling, with strengths low enough that bonds fail in tension and in
/// shear as the disks move.
bdem::Engine make_engine(const Setup& s, Loops loops) {
  const double L = 0.3, rmin = 0.0038, density = 2650.0, kn = 2e7;
  bdem::Engine e;
  e.simd = loops != Loops::One;
  e.lane_backend = loops == Loops::Portable ? bdem::LaneBackend::Portable : bdem::LaneBackend::Native;
  bdem::ModelParams mp;
  mp.material.kn = kn;
  mp.material.ks = 0.4 * kn;
  mp.material.mu = 0.3;
  mp.material.mu_roll = s.rolling;
  mp.material.beta_roll = 0.5;
  mp.bond.knc = kn;
  mp.bond.knt = 0.5 * kn;
  mp.bond.ks = 0.3 * kn;
  mp.bond.Rt = 150.0;
  mp.bond.Rs = 250.0;
  mp.bond.n = 0.3;
  mp.damping.local_alpha = s.local;
  mp.damping.global_rate = s.global;
  mp.rotation = s.rotation;
  mp.damping.clip_normal = s.clip_normal;
  mp.damping.normal_ratio = s.normal_ratio;
  mp.damping.shear_ratio = s.shear_ratio;
  mp.gy = s.gravity;
  mp.skin = 0.3 * rmin;
  mp.dt = 0.1 * std::sqrt(density * kPi * rmin * rmin / kn);
  e.configure(mp);
  std::mt19937_64 rng(s.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  // A triangular lattice of 36 x 36 disks, spacing 8 mm, radii 4 mm +- 4 % and centres jittered
  // by 0.1 mm: most neighbours touch, some stay apart by a little.
  const double a = 0.008, r0 = 0.004;
  bdem::Gid id = 1;
  for (int row = 0; row < 36; ++row)
    for (int col = 0; col < 36; ++col) {
      const double r = r0 * (1.0 + 0.04 * (2 * u(rng) - 1));
      const double x = 0.006 + a * (col + 0.5 * (row % 2)) + 1e-4 * (2 * u(rng) - 1);
      const double y = 0.006 + a * 0.8660254037844386 * row + 1e-4 * (2 * u(rng) - 1);
      const auto motion = s.prescribed && id % 37 == 0 ? bdem::Motion::Prescribed : bdem::Motion::Free;
      e.particles.add_owned(id++, x, y, r, density * kPi * r * r, motion, 0.003 * (2 * u(rng) - 1),
                            0.003 * (2 * u(rng) - 1), s.rotation ? 1.0 * (2 * u(rng) - 1) : 0.0);
    }
  add_box(e, L, 0.5, kn);
  if (s.frame) e.frame = bdem::DampingFrame{true, 0.5 * L, 0.5 * L, 0.0, 0.0, 0.4, -1.6};
  e.rebuild();
  e.compute_forces(0.0, 0);
  return e;
}

/// What the two loops are compared on after a force evaluation.
bool same_state(const bdem::Engine& a, const bdem::Engine& b) {
  const auto &ca = a.contacts, &cb = b.contacts;
  const auto &pa = a.particles, &pb = b.particles;
  bool same = ca.size() == cb.size() && ca.flags == cb.flags &&
              std::equal(ca.history.begin(), ca.history.end(), cb.history.begin(), same_bits) &&
              same_bits(ca.fn, cb.fn) && same_bits(ca.fs, cb.fs) && same_bits(ca.fxj, cb.fxj) &&
              same_bits(ca.mr, cb.mr) && same_bits(ca.fyj, cb.fyj) && same_bits(pa.fx, pb.fx) &&
              same_bits(pa.fy, pb.fy) && same_bits(pa.tq, pb.tq) && same_bits(pa.x, pb.x) && same_bits(pa.y, pb.y) &&
              same_bits(pa.vx, pb.vx) && same_bits(pa.vy, pb.vy) && same_bits(pa.w, pb.w) &&
              same_bits(pa.theta, pb.theta) && a.events.size() == b.events.size();
  for (std::size_t k = 0; same && k < a.events.size(); ++k) {
    const auto &x = a.events[k], &y = b.events[k];
    same = x.key == y.key && x.mode == y.mode && x.step == y.step && std::memcmp(&x.fn, &y.fn, sizeof(double)) == 0 &&
           std::memcmp(&x.fs, &y.fs, sizeof(double)) == 0 && std::memcmp(&x.x, &y.x, sizeof(double)) == 0 &&
           std::memcmp(&x.y, &y.y, sizeof(double)) == 0;
  }
  return same;
}

/// What the rows of a table exercised: counts over all steps.
struct Coverage {
  std::int64_t apart = 0, friction_stick = 0, friction_slide = 0, bonded_tension = 0, bonded_compression = 0;
  std::int64_t broken[4] = {0, 0, 0, 0};
  std::int64_t rolling_elastic = 0, rolling_at_limit = 0;  ///< rows with a rolling moment
};

void count(const bdem::Engine& e, Coverage& cov) {
  const auto& c = e.contacts;
  const double mu = e.model.material.mu;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const bool bonded = (c.flags[k] & bdem::ContactStore::kBonded) != 0;
    if (bonded) {
      (c.fn[k] < 0.0 ? cov.bonded_tension : cov.bonded_compression) += 1;
    } else if (c.fn[k] == 0.0 && c.fs[k] == 0.0) {
      ++cov.apart;
    } else {
      (std::fabs(c.fs[k]) == mu * c.fn[k] ? cov.friction_slide : cov.friction_stick) += 1;
    }
    if (!c.mr.empty() && c.mr[k] != 0.0) {
      const auto& p = e.particles;
      const double rr = p.r[c.i[k]] * p.r[c.j[k]] / (p.r[c.i[k]] + p.r[c.j[k]]);
      (std::fabs(c.mr[k]) == e.model.material.mu_roll * (rr * c.fn[k]) ? cov.rolling_at_limit : cov.rolling_elastic) +=
          1;
    }
  }
  for (const auto& ev : e.events) ++cov.broken[static_cast<int>(ev.mode)];
}

/// Runs the one-at-a-time loops and the eight-lane loops `eight` for `steps` steps, bonding the
/// touching pairs after `bond_at`; returns the first step at which they differ (0: never) and
/// what the rows exercised.
std::int64_t compare(const Setup& s, Loops eight, int bond_at, int steps, Coverage& cov) {
  bdem::Engine a = make_engine(s, eight), b = make_engine(s, Loops::One);
  if (!same_state(a, b)) return -1;
  for (std::int64_t n = 1; n <= steps; ++n) {
    if (n == bond_at) {
      a.form_touching_bonds();
      b.form_touching_bonds();
    }
    a.step_serial(n);
    b.step_serial(n);
    if (!same_state(a, b)) return n;
    count(a, cov);
  }
  return 0;
}

}  // namespace

TEST_CASE("the eight-lane loops give the one-at-a-time loops' bits in every column, state, force and break event",
          "[law][simd]") {
  const int steps = 1500;
  // Local damping without dashpots (the study's scenes); gravity, tensile normal forces allowed,
  // local and global damping relative to an affine field and disks of prescribed motion; normal
  // and shear dashpots with global damping alone and no rotation; no damping at all.
  const Setup setups[] = {
      {},
      {false, -9.81, 5, 0.0, 0.0, 0.2, 50.0, true, true, true},
      {true, 0.0, 7, 0.3, 0.2, 0.0, 100.0, false, false, false},
      {true, 0.0, 9, 0.0, 0.0, 0.0, 0.0, false, true, false},
      // Rolling resistance, with dashpots and gravity.
      {true, -9.81, 11, 0.1, 0.1, 0.2, 0.0, false, true, false, 0.05},
  };
  std::vector<Loops> eight{Loops::Portable};
  if (bdem::Engine::simd_available()) {
    eight.push_back(Loops::Native);
  } else {
    WARN("this build has no AVX-512: the eight-lane loops are compared with the portable lane type only");
  }
  for (const Loops loops : eight)
    for (const Setup& s : setups) {
      Coverage cov;
      const std::int64_t differ = compare(s, loops, 100, steps, cov);
      CAPTURE(loops == Loops::Native, s.clip_normal, s.seed, s.normal_ratio, s.local, s.global, s.frame, s.rotation,
              cov.apart, cov.friction_stick, cov.friction_slide, cov.bonded_tension, cov.bonded_compression,
              cov.broken[1], cov.broken[2], cov.broken[3]);
      CHECK(differ == 0);
      // Every branch of both laws was taken, by many rows.
      CHECK(cov.apart > 1000);
      CHECK(cov.friction_stick > 1000);
      CHECK(cov.friction_slide > 100);
      CHECK(cov.bonded_tension > 1000);
      CHECK(cov.bonded_compression > 1000);
      CHECK(cov.broken[1] + cov.broken[2] > 0);  // in tension and on the tensile part of the envelope
      CHECK(cov.broken[3] > 0);                  // in compression and shear
      if (s.rolling > 0) {
        CHECK(cov.rolling_elastic > 1000);
        CHECK(cov.rolling_at_limit > 100);
      }
    }
}

namespace {

/// Values where the lane operations could part from the scalar ones: zeros of both signs,
/// infinities, NaNs of both signs, the smallest subnormal, ordinary numbers.
const double kSpecial[] = {0.0,
                           -0.0,
                           1.0,
                           -1.0,
                           2.5,
                           -3.75e-300,
                           std::numeric_limits<double>::denorm_min(),
                           std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity(),
                           std::numeric_limits<double>::quiet_NaN(),
                           -std::numeric_limits<double>::quiet_NaN(),
                           1e308};

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

/// Every binary operation of the eight-lane type V on every pair of special values (eight pairs
/// to a vector), lane by lane against the scalar operation; returns the number of differences.
template <class V>
int compare_lane_ops() {
  using L = bdem::lane::Lanes<V>;
  namespace ln = bdem::lane;
  std::vector<double> as, bs;
  for (const double a : kSpecial)
    for (const double b : kSpecial) {
      as.push_back(a);
      bs.push_back(b);
    }
  while (as.size() % 8 != 0) {
    as.push_back(1.0);
    bs.push_back(2.0);
  }
  int bad = 0;
  // Of two NaN operands, the one whose payload and sign a commutative operation (+, *) passes on
  // is the compiler's choice, which may swap its operands in the scalar code as in the lanes:
  // there (`either_nan`) any NaN is the scalar result.
  const auto compare = [&](const char* what, const V& got, std::size_t k, bool either_nan, auto scalar) {
    alignas(64) double out[8];
    L::store(out, bdem::lane::Mask8(true), got);
    for (std::size_t l = 0; l < 8; ++l) {
      const double x = as[k + l], y = bs[k + l];
      if (either_nan && std::isnan(x) && std::isnan(y) && std::isnan(out[l])) continue;
      if (!same_bits(out[l], scalar(x, y))) {
        ++bad;
        UNSCOPED_INFO(what << "(" << x << ", " << y << ")");
      }
    }
  };
  const auto check = [&](const char* what, const V& got, std::size_t k, auto scalar) {
    compare(what, got, k, false, scalar);
  };
  const auto check_mask = [&](const char* what, bdem::lane::Mask8 got, std::size_t k, auto scalar) {
    for (std::size_t l = 0; l < 8; ++l)
      if (((got.bits >> l) & 1u) != (scalar(as[k + l], bs[k + l]) ? 1u : 0u)) {
        ++bad;
        UNSCOPED_INFO(what << "(" << as[k + l] << ", " << bs[k + l] << ")");
      }
  };
  for (std::size_t k = 0; k < as.size(); k += 8) {
    const bdem::lane::Mask8 all(true);
    const V a = L::load(as.data() + k, all), b = L::load(bs.data() + k, all);
    compare("+", a + b, k, true, [](double x, double y) { return x + y; });
    check("-", a - b, k, [](double x, double y) { return x - y; });
    compare("*", a * b, k, true, [](double x, double y) { return x * y; });
    check("/", a / b, k, [](double x, double y) { return x / y; });
    check("neg", -a, k, [](double x, double) { return -x; });
    check("abs", ln::abs(a), k, [](double x, double) { return std::fabs(x); });
    check("sqrt", ln::sqrt(a), k, [](double x, double) { return std::sqrt(x); });
    check("copysign", ln::copysign(a, b), k, [](double x, double y) { return std::copysign(x, y); });
    check("max", ln::max(a, b), k, [](double x, double y) { return std::max(x, y); });
    check("min", ln::min(a, b), k, [](double x, double y) { return std::min(x, y); });
    check("sign", ln::sign(a), k, [](double x, double) { return bdem::lane::sign(x); });
    check("select(a < b)", ln::select(a < b, a, b), k, [](double x, double y) { return x < y ? x : y; });
    check_mask("<", a < b, k, [](double x, double y) { return x < y; });
    check_mask("<=", a <= b, k, [](double x, double y) { return x <= y; });
    check_mask(">", a > b, k, [](double x, double y) { return x > y; });
    check_mask(">=", a >= b, k, [](double x, double y) { return x >= y; });
    check_mask("==", a == b, k, [](double x, double y) { return x == y; });
    check_mask("!=", a != b, k, [](double x, double y) { return x != y; });
  }
  return bad;
}

}  // namespace

TEST_CASE("each operation of the eight-lane types gives the scalar operation's bits, lane by lane", "[law][simd]") {
  CHECK(compare_lane_ops<bdem::lane::Portable8>() == 0);
#if BDEM_PAIR_SIMD
  CHECK(compare_lane_ops<bdem::lane::Avx8>() == 0);
#else
  WARN("this build has no AVX-512: the portable lane type only");
#endif
}
