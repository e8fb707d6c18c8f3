// Stiff and extreme loads (docs/physics.md §4, §6, §7): the per-length stiffness set, isotropic
// compression to 10 MPa and beyond, no damping at all, and bonds held just below their strength.
// Each case either runs stably (finite, bounded energy, overlaps at the value its load implies) or
// stops at once with a diagnostic. Expected values are closed forms, never bdem's own output.
#include <fmt/format.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "tests/support.hpp"

using bdem::testing::Csv;
using bdem::testing::kPi;
using bdem::testing::num;
using bdem::testing::run_scene;

namespace {

constexpr double kRho = 2650.0;
double mass(double r) { return kRho * kPi * r * r; }

/// The disk-disk contacts of a state, found from the positions alone (final.csv).
struct Overlaps {
  std::size_t n = 0;                                           // pairs with u_n > 0
  double sum = 0, sum_sq = 0, sum_l = 0, sum_ul = 0, max = 0;  // of u_n, u_n^2, l, u_n l; largest u_n
  double r_mean = 0, lx = 0, ly = 0;                           // mean radius; extent of the disks in x and y
};

Overlaps overlaps_of(const Csv& f) {
  Overlaps o;
  const auto &x = f["x"], &y = f["y"], &r = f["r"];
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (std::size_t i = 0; i < x.size(); ++i) {
    o.r_mean += r[i] / static_cast<double>(x.size());
    x0 = std::min(x0, x[i] - r[i]);
    x1 = std::max(x1, x[i] + r[i]);
    y0 = std::min(y0, y[i] - r[i]);
    y1 = std::max(y1, y[i] + r[i]);
    for (std::size_t j = i + 1; j < x.size(); ++j) {
      const double l = std::hypot(x[j] - x[i], y[j] - y[i]), u = r[i] + r[j] - l;
      if (u <= 0) continue;
      ++o.n;
      o.sum += u;
      o.sum_sq += u * u;
      o.sum_l += l;
      o.sum_ul += u * l;
      o.max = std::max(o.max, u);
    }
  }
  o.lx = x1 - x0;
  o.ly = y1 - y0;
  return o;
}

/// What an isotropic stress p implies for the overlaps of a specimen in equilibrium in a box. The
/// trace of the Love-Weber sum over every contact, walls included, is 2 p A (A the box area):
/// sum_disks F_n l + sum_walls F_w (r - ov) = 2 p A. The wall forces add up to p times the
/// perimeter P, at an arm of about the mean radius, so with F_n = k_n u_n,
/// k_n sum(u_n l) = p (2 A - r_mean P); the mean overlap is that over k_n N_c l_mean. (Intact bonds
/// in tension, if any, would carry negative terms; under isotropic compression they are few.)
double implied_sum_ul(double p, double kn, const Overlaps& o) {
  return p * (2.0 * o.lx * o.ly - o.r_mean * 2.0 * (o.lx + o.ly)) / kn;
}
double implied_mean(double p, double kn, const Overlaps& o) {
  return implied_sum_ul(p, kn, o) / (static_cast<double>(o.n) * o.sum_l / static_cast<double>(o.n));
}

/// A specimen of 200 disks (d 6-9 mm, e = 0.30 generated), consolidated to 12.5 kPa, optionally
/// bonded, then compressed isotropically through `pressures`.
std::string iso_scene(const std::string& material, const std::string& bond, const std::string& pressures) {
  return fmt::format(R"([specimen]
count = 200
void_ratio = 0.30
seed = 3

{}
[run]

[output]
every = 200
final_state = true

[[stages]]
kind = "consolidate"
stress = 12.5e3
unbalanced_tol = 0.02
{}
[[stages]]
kind = "isotropic"
pressures = {}
)",
                     material, bond, pressures);
}

constexpr double kDmin = 0.006;  // [specimen] d_min default

}  // namespace

TEST_CASE("stiffness_set = rod_per_length: isotropic compression to 10 MPa at the overlap the stiffness implies",
          "[stability]") {
  // physics.md §4: the glued-rod table divided by the 0.05 m bond length, k_n = 4.2e9 N/m.
  const double kn = 4.2e9, p = 10e6;
  const auto run = run_scene("stability/rod_per_length",
                             iso_scene("[material]\nstiffness_set = \"rod_per_length\"\n", "", "[1e6, 10e6]"));
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  const Csv h = Csv::read(run.out_dir / "history.csv");
  for (std::size_t k = 0; k < h.rows(); ++k) {
    CAPTURE(k);
    REQUIRE(std::isfinite(h["ke"][k]));
    REQUIRE(std::isfinite(h["p"][k]));
    REQUIRE(std::isfinite(h["overlap_max"][k]));
  }
  // Equilibrium at the target, by the walls (stages.csv) and by the contacts (Love-Weber).
  const Csv st = bdem::testing::stages_csv(run);
  REQUIRE(st.rows() == 3);
  CHECK(st["target"][2] == p);
  CHECK(std::fabs(st["p"][2] / p - 1.0) < 0.01);
  const std::size_t last = h.rows() - 1;
  REQUIRE(h["step"][last] == st["steps"][2]);
  CHECK(std::fabs(0.5 * (h["sxx"][last] + h["syy"][last]) / p - 1.0) < 0.02);

  // The overlaps are those the stress implies with k_n = 4.2e9 N/m (with 2.1e8 they would be 20
  // times larger), and far inside the study's bound of 5 % of d_min.
  const Overlaps o = overlaps_of(Csv::read(run.out_dir / "final.csv"));
  const double mean = o.sum / static_cast<double>(o.n);
  CAPTURE(o.n, mean, implied_mean(p, kn, o), o.max, mean / kDmin, o.max / kDmin);
  CHECK(static_cast<double>(o.n) == h["contacts"][last]);  // no bonds: every loaded contact overlaps
  CHECK(o.sum_ul == Approx(implied_sum_ul(p, kn, o)).epsilon(0.02));
  CHECK(mean == Approx(implied_mean(p, kn, o)).epsilon(0.03));
  CHECK(o.max == Approx(h["overlap_max"][last]).epsilon(1e-9));
  CHECK(o.max < 0.05 * kDmin);
  // Kinetic energy bounded: never above the elastic energy the contacts hold at 10 MPa.
  double ke_max = 0;
  for (std::size_t k = 0; k < h.rows(); ++k) ke_max = std::max(ke_max, h["ke"][k]);
  const double elastic = 0.5 * kn * o.sum_sq;
  CAPTURE(ke_max, elastic);
  CHECK(ke_max < elastic);
  CHECK(h["ke"][last] < 1e-3 * elastic);
}

TEST_CASE("isotropic compression of a bonded specimen to 50 MPa converges, and a target no overlap can carry stops",
          "[stability]") {
  const std::string bond = "\n[[stages]]\nkind = \"bond\"\nRt = 10e3\n";
  // A: rod_per_length, to 10, 20 and 50 MPa. B: the softer rod set (k_n = 2.1e8 N/m) towards 500 MPa.
  // With F_n = k_n u_n the mean overlap that carries p is about pi d (1 + e) p / (C k_n); even with
  // C = 8 contacts a disk and 1 + e = 0.5 that is more than half of d_min at 500 MPa, so B cannot
  // reach its target and must stop at the overlap check instead of running on or hanging.
  const double kn_rod = 2.1e8, p_b = 5e8, d_mean = 0.0075;
  REQUIRE(kPi * d_mean * 0.5 * p_b / (8.0 * kn_rod) > 0.5 * kDmin);
  const auto runs = bdem::testing::run_scenes(
      {{"stability/iso_bonded_50MPa",
        iso_scene("[material]\nstiffness_set = \"rod_per_length\"\n", bond, "[1e6, 10e6, 20e6, 50e6]")},
       {"stability/iso_bonded_500MPa", iso_scene("", bond, "[10e6, 5e8]")}});

  {  // A: every stage in equilibrium, overlaps as the stress implies
    const auto& run = runs[0];
    INFO(run.err);
    REQUIRE(run.exit_code == 0);
    const double kn = 4.2e9;
    const Csv h = Csv::read(run.out_dir / "history.csv");
    for (std::size_t k = 0; k < h.rows(); ++k) {
      CAPTURE(k);
      REQUIRE(std::isfinite(h["ke"][k]));
      REQUIRE(std::isfinite(h["p"][k]));
    }
    const Csv st = bdem::testing::stages_csv(run);
    REQUIRE(st.rows() == 6);  // consolidate, bond, 4 pressures
    double e_prev = 1e9, m_prev = 0;
    for (std::size_t k = 2; k < st.rows(); ++k) {
      const double target = st["target"][k];
      const Csv at = h.where("step", st["steps"][k]);
      REQUIRE(at.rows() == 1);
      CAPTURE(target, st["p"][k], at["sxx"][0], at["syy"][0], at["overlap_max"][0], st["e"][k], st["m"][k]);
      CHECK(std::fabs(st["p"][k] / target - 1.0) < 0.01);
      CHECK(std::fabs(0.5 * (at["sxx"][0] + at["syy"][0]) / target - 1.0) < 0.02);
      CHECK(st["e"][k] < e_prev);  // denser at every step of pressure, yet a real packing (e > 0)
      CHECK(st["e"][k] > 0.0);
      CHECK(st["m"][k] >= m_prev);  // bonds only break
      CHECK(st["Cb"][k] <= st["C"][k]);
      // Linear springs: the largest overlap grows with the stress, from under 5 % of d_min at 10 MPa.
      CHECK(at["overlap_max"][0] < 0.05 * kDmin * std::max(1.0, target / 10e6));
      e_prev = st["e"][k];
      m_prev = st["m"][k];
    }
    // The warning beyond 5 % of d_min: printed once, at the first output step past it, if any.
    std::int64_t first_over = -1;
    for (std::size_t k = 0; k < h.rows() && first_over < 0; ++k)
      if (h["overlap_max"][k] > 0.05 * kDmin) first_over = static_cast<std::int64_t>(h["step"][k]);
    const auto warned = run.err.find("beyond the 5 % the contact model assumes");
    CAPTURE(first_over);
    CHECK((warned != std::string::npos) == (first_over >= 0));
    if (first_over >= 0)
      CHECK(run.err.find(fmt::format("warning: step {}: the largest overlap", first_over)) != std::string::npos);
    const Overlaps o = overlaps_of(Csv::read(run.out_dir / "final.csv"));
    const double mean = o.sum / static_cast<double>(o.n);
    CAPTURE(o.n, mean, implied_mean(50e6, kn, o), o.max / kDmin);
    CHECK(static_cast<double>(o.n) <= h["contacts"][h.rows() - 1]);
    CHECK(mean == Approx(implied_mean(50e6, kn, o)).epsilon(0.03));
  }

  {  // B: stops with the overlap diagnostic, the state before it finite
    const auto& run = runs[1];
    INFO(run.err);
    CHECK(run.exit_code == 3);
    CHECK(run.err.find("the largest overlap") != std::string::npos);
    CHECK(run.err.find("exceeds half the smallest diameter") != std::string::npos);
    CHECK(run.err.find("beyond the 5 % the contact model assumes") != std::string::npos);  // warned before
    const Csv st = bdem::testing::stages_csv(run);
    REQUIRE(st.rows() == 3);  // consolidate, bond, 10 MPa; never 500 MPa
    CHECK(st["target"][2] == 10e6);
    CHECK(std::fabs(st["p"][2] / 10e6 - 1.0) < 0.01);
    const Csv h = Csv::read(run.out_dir / "history.csv");
    const std::size_t last = h.rows() - 1;
    CHECK(std::isfinite(h["ke"][last]));
    CHECK(h["overlap_max"][last] <= 0.5 * kDmin);
    CHECK(h["p"][last] < p_b);
    CHECK(run.err.find(fmt::format("history.csv holds the state up to step {}", h["step"][last])) != std::string::npos);
  }
}

namespace {

/// Deterministic numbers in [-1, 1] (no library distribution).
double wobble(int k, double a, double b) { return std::sin(a * k + b * k * k + 0.3); }

/// Largest Gershgorin row sum of M^-1/2 K M^-1/2 for a network of linear normal (kn) and shear (ks)
/// springs between disks (degrees of freedom x, y, theta; masses m, m, I = m r^2/2): an upper
/// bound on omega_max^2 of the network.
double gershgorin_omega2(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& r,
                         const std::vector<std::pair<int, int>>& springs, double kn, double ks) {
  const std::size_t n = 3 * x.size();
  std::vector<double> k(n * n, 0.0), w(n);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double m = mass(r[i]);
    w[3 * i] = w[3 * i + 1] = 1.0 / std::sqrt(m);
    w[3 * i + 2] = 1.0 / std::sqrt(0.5 * m * r[i] * r[i]);
  }
  for (const auto& [a, b] : springs) {
    const double d = std::hypot(x[b] - x[a], y[b] - y[a]);
    const double nx = (x[b] - x[a]) / d, ny = (y[b] - y[a]) / d, sx = -ny, sy = nx;
    const std::size_t dof[6] = {3u * a, 3u * a + 1, 3u * a + 2, 3u * b, 3u * b + 1, 3u * b + 2};
    const double bn[6] = {-nx, -ny, 0.0, nx, ny, 0.0};      // d(u_n)/d(dof), up to sign
    const double bs[6] = {-sx, -sy, -r[a], sx, sy, -r[b]};  // d(u_s)/d(dof)
    for (int p = 0; p < 6; ++p)
      for (int q = 0; q < 6; ++q) k[dof[p] * n + dof[q]] += kn * bn[p] * bn[q] + ks * bs[p] * bs[q];
  }
  double best = 0;
  for (std::size_t i = 0; i < n; ++i) {
    double row = 0;
    for (std::size_t j = 0; j < n; ++j) row += std::fabs(k[i * n + j]) * w[i] * w[j];
    best = std::max(best, row);
  }
  return best;
}

}  // namespace

TEST_CASE("no damping: a bonded packing at the default step keeps the shadow energy of velocity Verlet exactly",
          "[stability][energy]") {
  // 100 bonded disks on a triangular lattice with the stiff rod_per_length springs, knt = knc so
  // that the network is linear, random velocities and spins, no damping of any kind, the default
  // time step (0.2 of the critical one). For a linear system velocity Verlet conserves exactly
  //   E_h = KE + PE - (dt^2 / 8) sum_i (|F_i|^2 / m_i + T_i^2 / I_i),
  // while the energy KE + PE itself oscillates in each mode between E_h and E_h / (1 - (w dt)^2/4):
  // it stays within (w_max dt)^2 / 4 / (1 - (w_max dt)^2 / 4) of its start, and does not drift.
  const double r = 0.004, m = mass(r), kn = 4.2e9, ks = 1.2e9;
  const double a = 2 * r * (1 - 1e-5);
  std::vector<double> x, y, vx, vy, w, rr;
  for (int j = 0; j < 10; ++j)
    for (int i = 0; i < 10; ++i) {
      const int k = static_cast<int>(x.size()) + 1;
      x.push_back((i + 0.5 * (j % 2)) * a);
      y.push_back(j * a * std::sqrt(3.0) / 2);
      vx.push_back(0.05 * wobble(k, 1.3, 0.7));
      vy.push_back(0.05 * wobble(k, 2.1, 0.11));
      w.push_back(10.0 * wobble(k, 0.37, 0.5));
      rr.push_back(r);
    }
  double mvx = 0, mvy = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    mvx += vx[k] / static_cast<double>(x.size());
    mvy += vy[k] / static_cast<double>(x.size());
  }
  std::string parts = "particles = [\n", ids = "[", pairs = "[";
  std::vector<std::pair<int, int>> bonds;
  for (std::size_t k = 0; k < x.size(); ++k) {
    parts += fmt::format("  {{id = {}, x = {}, y = {}, r = {}, vx = {}, vy = {}, omega = {}}},\n", k + 1, num(x[k]),
                         num(y[k]), num(r), num(vx[k] - mvx), num(vy[k] - mvy), num(w[k]));
    ids += fmt::format("{}{}", k ? ", " : "", k + 1);
    for (std::size_t q = k + 1; q < x.size(); ++q)
      if (std::hypot(x[q] - x[k], y[q] - y[k]) < 2 * r) {
        pairs += fmt::format("{}[{}, {}]", bonds.empty() ? "" : ", ", k + 1, q + 1);
        bonds.emplace_back(static_cast<int>(k), static_cast<int>(q));
      }
  }
  REQUIRE(bonds.size() == 261);  // 10 x 9 in rows, 9 x 19 between rows
  const long steps = 20000;
  const int every = 50;
  const std::string scene = parts + "]\n" +
                            fmt::format(R"(
[material]
stiffness_set = "rod_per_length"

[bond]
all_contacts = true
knt = 4.2e9
Rt = 1e9

[damping]
local = 0.0
normal = 0.0
shear = 0.0

[run]
steps = {}
skin = {}  # 1.1 Rt/knt: the bonds may open 0.24 m, so every pair is in the neighbour list

[output]
every = {}
trace_particles = {}]
trace_pairs = {}]
)",
                                        steps, num(1.1 * (1e9 / 4.2e9)), every, ids, pairs);
  const auto run = run_scene("stability/undamped_bonded", scene);
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  // The default step, computed here: 0.2 of min(sqrt(2m/kn), 2/sqrt(6 ks/m)).
  const double dt = 0.2 * std::min(std::sqrt(2 * m / kn), 2.0 / std::sqrt(6 * ks / m));
  const Csv h = Csv::read(run.out_dir / "history.csv");
  const Csv pc = Csv::read(run.out_dir / "pairs.csv");
  const Csv pp = Csv::read(run.out_dir / "particles.csv");
  REQUIRE(h.rows() == static_cast<std::size_t>(steps / every + 1));
  REQUIRE(h["time"][h.rows() - 1] == Approx(steps * dt).epsilon(1e-12));
  const std::size_t nb = bonds.size(), np = x.size();
  REQUIRE(pc.rows() == h.rows() * nb);
  REQUIRE(pp.rows() == h.rows() * np);
  const double inertia = 0.5 * m * r * r;
  std::vector<double> e, eh;
  for (std::size_t s = 0; s < h.rows(); ++s) {
    double pe = 0, f2 = 0;
    std::int64_t loaded = 0;
    for (std::size_t k = s * nb; k < (s + 1) * nb; ++k) {
      REQUIRE(pc["bonded"][k] == 1);
      pe += 0.5 * pc["fn"][k] * pc["fn"][k] / kn + 0.5 * pc["fs"][k] * pc["fs"][k] / ks;
      loaded += (pc["fn"][k] != 0 || pc["fs"][k] != 0) ? 1 : 0;
    }
    REQUIRE(h["contacts"][s] == loaded);  // no untraced contact holds energy
    for (std::size_t k = s * np; k < (s + 1) * np; ++k)
      f2 += (pp["fx"][k] * pp["fx"][k] + pp["fy"][k] * pp["fy"][k]) / m + pp["torque"][k] * pp["torque"][k] / inertia;
    e.push_back(h["ke"][s] + pe);
    eh.push_back(h["ke"][s] + pe - dt * dt / 8.0 * f2);
  }
  double dev = 0, dev_h = 0;
  for (std::size_t s = 0; s < e.size(); ++s) {
    dev = std::max(dev, std::fabs(e[s] - e[0]) / e[0]);
    dev_h = std::max(dev_h, std::fabs(eh[s] - eh[0]) / eh[0]);
  }
  const std::size_t n5 = e.size() / 5;
  double first = 0, lastfifth = 0;
  for (std::size_t s = 0; s < n5; ++s) {
    first += e[s] / static_cast<double>(n5);
    lastfifth += e[e.size() - 1 - s] / static_cast<double>(n5);
  }
  const double drift = std::fabs(lastfifth - first) / e[0];
  const double w2 = gershgorin_omega2(x, y, rr, bonds, kn, ks), q = w2 * dt * dt / 4.0;
  CAPTURE(e[0], dev, dev_h, drift, std::sqrt(w2) * dt, q / (1 - q));
  REQUIRE(q < 1.0);
  CHECK(dev < q / (1 - q));   // bounded by the closed form
  CHECK(dev > 1e-4);          // the O(dt^2) oscillation of KE + PE is there to see
  CHECK(dev_h < 1e-3 * dev);  // and E_h is its invariant: the integrator adds or loses nothing
  CHECK(drift < 0.2 * dev);
  CHECK(h["bonds_broken"][h.rows() - 1] == 0);
}

namespace {

/// T_n(c) = cos(n acos c) and U_{n-1}(c) = sin(n theta)/sin(theta), |c| < 1: the undamped linear
/// mode under velocity Verlet from rest (u_0 T_n) and from u_0 = 0 (u_1 U_{n-1}); test_physics_dt.cpp.
double cheb_t(long n, double c) { return std::cos(static_cast<double>(n) * std::acos(c)); }
double cheb_u_prev(long n, double c) {
  const double th = std::acos(c);
  return std::sin(static_cast<double>(n) * th) / std::sin(th);
}

constexpr double kBondR = 0.004, kBondKn = 2.1e8, kBondKnt = 8e7, kRt = 1e4, kRs = 1.75e4;

/// Disk 2 (radius r, at x2 on the x axis, `motion2` appended to its entry) bonded to the fixed
/// disk 1 at the origin, pulled along x by the body force of the gravity gx, traced every step.
/// `bond_extra` is appended to [bond] (whose shear stiffness is ks).
std::string bonded_pair_scene(double r, double x2, const std::string& motion2, double ks, const std::string& bond_extra,
                              long steps, double dt, double gx) {
  return fmt::format(R"(particles = [
  {{id = 1, x = 0.0, y = 0.0, r = {}, motion = "fixed"}},
  {{id = 2, x = {}, y = 0.0, r = {}{}}},
]
{}
[bond]
knc = {}
knt = {}
ks = {}
Rt = {}
Rs = {}
{}pairs = [[1, 2]]

[run]
steps = {}
dt = {}
gravity = [{}, 0.0]

[output]
every = 1000
trace_every = 1
trace_pairs = [[1, 2]]
)",
                     num(r), num(x2), num(r), motion2, bdem::testing::material_table(kRho, 1.0, kBondKn, 6e7, 0.2),
                     num(kBondKn), num(kBondKnt), num(ks), num(kRt), num(kRs), bond_extra, steps, num(dt), num(gx));
}

/// Disk 2 hangs on a bond to the fixed disk 1, pulled away by a body force. It starts at rest at
/// the stretch s0 = Rt / (2 knt); the force puts the equilibrium at s_eq, so that the stretch
/// oscillates between s0 and 2 s_eq - s0 = f Rt / knt: s_n = s_eq + (s0 - s_eq) T_n(c),
/// c = 1 - (knt / m) dt^2 / 2.
struct Hanging {
  double f, s0, seq, dt, c;
  long steps;
  std::string scene;
  Hanging(double f_, long steps_) : f(f_), steps(steps_) {
    const double m = mass(kBondR), su = kRt / kBondKnt;
    s0 = 0.5 * su;
    seq = 0.5 * (f + 0.5) * su;
    dt = 0.2 * std::sqrt(2 * m / kBondKn);
    c = 1 - (kBondKnt / m) * dt * dt / 2;
    scene = bonded_pair_scene(kBondR, 2 * kBondR + s0, "", 6e7, "", steps, dt, kBondKnt * seq / m);
  }
  [[nodiscard]] double stretch(long n) const { return seq + (s0 - seq) * cheb_t(n, c); }
};

}  // namespace

TEST_CASE("a bond stretched to 0.99 Rt over and over stays intact, to 1.01 Rt it breaks at its first peak",
          "[stability][bond]") {
  const double su = kRt / kBondKnt;
  const Hanging below(0.99, 50000), above(1.01, 40);  // once broken, the disk flies off
  const auto runs =
      bdem::testing::run_scenes({{"stability/bond_099_rt", below.scene}, {"stability/bond_101_rt", above.scene}});
  {
    const auto& run = runs[0];
    INFO(run.err);
    REQUIRE(run.exit_code == 0);
    const Csv p = Csv::read(run.out_dir / "pairs.csv");
    REQUIRE(p.rows() == static_cast<std::size_t>(below.steps + 1));
    double peak = 0;
    for (std::size_t k = 0; k < p.rows(); ++k) {
      const auto n = static_cast<long>(p["step"][k]);
      CAPTURE(n);
      REQUIRE(p["bonded"][k] == 1);
      REQUIRE(-p["un"][k] == Approx(below.stretch(n)).epsilon(0).margin(1e-9 * su));
      REQUIRE(p["fn"][k] == Approx(kBondKnt * p["un"][k]).epsilon(1e-12));
      peak = std::max(peak, -p["un"][k]);
    }
    CAPTURE(peak / su);
    CHECK(peak <= 0.99 * su * (1 + 1e-9));  // Verlet never overshoots the amplitude (|T_n| <= 1)
    CHECK(peak > 0.989 * su);               // and the peaks come within 0.1 % of it
    const Csv h = Csv::read(run.out_dir / "history.csv");
    CHECK(h["bonds_broken"][h.rows() - 1] == 0);
  }
  {
    const auto& run = runs[1];
    INFO(run.err);
    REQUIRE(run.exit_code == 0);
    long nb = 1;
    while (above.stretch(nb) < su) ++nb;
    // Not a marginal crossing: the closed form decides the step.
    REQUIRE(above.stretch(nb) > su * (1 + 1e-6));
    REQUIRE(above.stretch(nb - 1) < su * (1 - 1e-6));
    CHECK(static_cast<double>(nb) * std::acos(above.c) < kPi);  // before the first peak: at once
    const Csv p = Csv::read(run.out_dir / "pairs.csv");
    for (std::size_t k = 0; k < p.rows(); ++k) {
      CAPTURE(p["step"][k]);
      CHECK(p["bonded"][k] == (p["step"][k] < static_cast<double>(nb) ? 1 : 0));
    }
    const Csv b = Csv::read(run.out_dir / "breakage.csv");
    REQUIRE(b.rows() == 1);
    CHECK(b["step"][0] == nb);
    CHECK(b["mode"][0] == 1);  // pure tension
    CHECK(b["fn"][0] == Approx(-kBondKnt * above.stretch(nb)).epsilon(1e-6));
    CHECK(b["fn"][0] <= -kRt);
  }
}

namespace {

/// Disk 2 hangs on a bond to the fixed disk 1 at the stretch where a body force pulling it away
/// is in equilibrium with F_n = -0.5 Rt, and is set turning in the shear mode of a disk on a fixed
/// one: with v_y = a, omega = -2a/r (so that m v_y + I omega / r = 0 and the disk does not wander),
/// v_s = 3a and u_s'' = -(3 ks / m) u_s, so u_s,n = 3 a dt U_{n-1}(c), c = 1 - (3 ks / m) dt^2 / 2,
/// amplitude 3 a dt / sin(theta). `a` is chosen so that the peak shear force is f R_sb,
/// R_sb = Rs (1 + Fn / Rt)^n the peak strength at that normal force. (A compressed pair between
/// two walls would not do: it buckles sideways.) The shear spring is stiff (ks = 6e8 N/m) so that
/// the disk moves little sideways and the bond stays nearly aligned with the body force.
struct Sheared {
  static constexpr double kKs = 6e8, kN = 0.2, kFn = -0.5 * kRt;
  double f, rsb, dt, c, a;
  long steps;
  std::string scene;
  Sheared(double f_, long steps_) : f(f_), steps(steps_) {
    const double r = kBondR, m = mass(r), s = -kFn / kBondKnt;
    rsb = kRs * std::pow(1 + kFn / kRt, kN);
    dt = 0.2 * std::min(std::sqrt(2 * m / kBondKn), 2 / std::sqrt(6 * kKs / m));
    c = 1 - (3 * kKs / m) * dt * dt / 2;
    a = f * rsb * std::sin(std::acos(c)) / (3 * kKs * dt);
    scene = bonded_pair_scene(r, 2 * r + s, fmt::format(", vy = {}, omega = {}", num(a), num(-2 * a / r)), kKs,
                              fmt::format("n = {}\n", num(kN)), steps, dt, -kFn / m);
  }
  [[nodiscard]] double fs(long n) const { return kKs * 3 * a * dt * cheb_u_prev(n, c); }
};

}  // namespace

TEST_CASE("a bond sheared to 0.99 of its peak strength under tension stays intact, at 1.01 it breaks at once",
          "[stability][bond]") {
  // On the envelope (|Fs|/Rs)^(1/n) - Fn/Rt = 1 at Fn = -0.5 Rt: |Fs| = Rs 0.5^0.2 = 0.871 Rs, above
  // the cheap sufficient test (|Fs| < Rs (1 + Fn/Rt) = 0.5 Rs), so the exact criterion decides.
  // 0.99 of it gives 0.99^5 0.5 + 0.5 = 0.976 < 1, 1.01 gives 1.026.
  const Sheared below(0.99, 50000), above(1.01, 100);
  const auto runs =
      bdem::testing::run_scenes({{"stability/bond_099_rsb", below.scene}, {"stability/bond_101_rsb", above.scene}});
  const double amp = Sheared::kKs * 3 * below.a * below.dt / std::sin(std::acos(below.c));
  REQUIRE(amp == Approx(0.99 * below.rsb).epsilon(1e-12));
  {
    const auto& run = runs[0];
    INFO(run.err);
    REQUIRE(run.exit_code == 0);
    const Csv p = Csv::read(run.out_dir / "pairs.csv");
    REQUIRE(p.rows() == static_cast<std::size_t>(below.steps + 1));
    // The closed form holds over the first period; later the phase drifts slowly, because the
    // tension along the turning bond stiffens the sideways motion a little (by about 1e-4), which
    // leaves the amplitude, hence the peak force, as it is.
    double peak = 0, early = 0, fn_dev = 0;
    for (std::size_t k = 0; k < p.rows(); ++k) {
      const auto n = static_cast<long>(p["step"][k]);
      CAPTURE(n);
      REQUIRE(p["bonded"][k] == 1);
      if (n <= 20) early = std::max(early, std::fabs(p["fs"][k] - below.fs(n)) / amp);
      fn_dev = std::max(fn_dev, std::fabs(p["fn"][k] / Sheared::kFn - 1));
      peak = std::max(peak, std::fabs(p["fs"][k]));
    }
    CAPTURE(early, fn_dev, peak / below.rsb);
    CHECK(early < 5e-4);
    CHECK(fn_dev < 1e-2);  // the body force holds the normal force
    CHECK(peak > 0.985 * below.rsb);
    CHECK(peak < 0.995 * below.rsb);
    const Csv h = Csv::read(run.out_dir / "history.csv");
    CHECK(h["bonds_broken"][h.rows() - 1] == 0);
  }
  {
    const auto& run = runs[1];
    INFO(run.err);
    REQUIRE(run.exit_code == 0);
    long nb = 1;
    while (std::fabs(above.fs(nb)) < above.rsb) ++nb;
    // Not a marginal crossing: the closed form, which the trace follows to 5e-4 here, decides it.
    REQUIRE(std::fabs(above.fs(nb)) > above.rsb * (1 + 5e-4));
    REQUIRE(std::fabs(above.fs(nb - 1)) < above.rsb * (1 - 5e-4));
    CHECK(static_cast<double>(nb) * std::acos(above.c) < kPi);  // at the first peak of the shear force
    const Csv b = Csv::read(run.out_dir / "breakage.csv");
    REQUIRE(b.rows() == 1);
    CHECK(b["step"][0] == nb);
    CHECK(b["mode"][0] == 2);  // tension-shear
    CHECK(b["fn"][0] == Approx(Sheared::kFn).epsilon(1e-2));
    CHECK(std::fabs(b["fs"][0]) == Approx(std::fabs(above.fs(nb))).epsilon(2e-3));
    const Csv p = Csv::read(run.out_dir / "pairs.csv");
    for (std::size_t k = 0; k < p.rows(); ++k) {
      const auto n = static_cast<long>(p["step"][k]);
      CAPTURE(n);
      CHECK(p["bonded"][k] == (n < nb ? 1 : 0));
      if (n < nb) CHECK(std::fabs(p["fs"][k] - above.fs(n)) < 5e-4 * above.rsb);
    }
  }
}
