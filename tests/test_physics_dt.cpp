// The time-step guard and the stability limit of velocity Verlet (docs/physics.md §7), through
// the real command line.
//
// For an undamped linear mode of frequency omega, velocity Verlet turns u'' = -omega^2 u into
// u_{n+1} - 2 u_n + u_{n-1} = -W^2 u_n with W = omega dt, so u_n = u_0 T_n(c) for a start from
// rest (u_1 = c u_0) and u_n = u_1 U_{n-1}(c) for a start from u_0 = 0, where c = 1 - W^2/2 and
// T, U are the Chebyshev polynomials: cos(n theta) and sin(n theta)/sin(theta) with
// cos(theta) = c while W < 2 (bounded), growing like (|c| + sqrt(c^2 - 1))^n once W > 2. The
// critical step is dt = 2/omega.
#include <fmt/format.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <functional>
#include <string>

#include "tests/support.hpp"

using bdem::testing::Csv;
using bdem::testing::num;

namespace {

constexpr double kDensity = 2650.0, kThickness = 1.0;
constexpr double kR = 0.004;
constexpr double kK = 2.1e8;  // every normal spring (knc = knt = kn, so that the mode is linear)

double mass() { return bdem::testing::disk_mass(kR, kDensity, kThickness); }

/// T_n(c), for any real c.
double cheb_t(long n, double c) {
  if (std::fabs(c) <= 1.0) return std::cos(static_cast<double>(n) * std::acos(c));
  const double g = std::acosh(std::fabs(c));
  return (c < 0 && n % 2 ? -1.0 : 1.0) * std::cosh(static_cast<double>(n) * g);
}
/// U_{n-1}(c) = sin(n theta)/sin(theta), for |c| < 1.
double cheb_u_prev(long n, double c) {
  const double th = std::acos(c);
  return std::sin(static_cast<double>(n) * th) / std::sin(th);
}

/// A scene of bonded disks (knc = knt = kn = kK; `ks` the shear stiffness of both laws), with
/// `dt` on a line of its own, every step of the `trace` pairs traced.
std::string bonded_scene(const std::string& particles, const std::string& pairs, double ks, double dt, long steps,
                         const std::string& trace) {
  return fmt::format(
      "particles = [\n{}]\n{}"
      "[bond]\nknc = {}\nknt = {}\nks = {}\nRt = 1e5\nRs = 1.75e5\npairs = {}\n"
      "[run]\nsteps = {}\ndt = {}\n"
      "[output]\nevery = {}\ntrace_every = 1\ntrace_pairs = {}\n",
      particles, bdem::testing::material_table(kDensity, kThickness, kK, ks, 0.2), num(kK), num(kK), num(ks), pairs,
      steps, num(dt), steps, trace);
}

/// `bdem check` of the scene: the critical step it prints and the mode it names.
std::pair<double, std::string> reported_critical(const std::string& name, const std::string& scene) {
  const auto chk = bdem::testing::check_scene(name, scene);
  REQUIRE(chk.exit_code == 0);
  const double crit = bdem::testing::check_value(chk.out, "critical dt");
  const std::string rest = bdem::testing::line_after(chk.out, "critical dt");
  const auto open = rest.find('('), close = rest.rfind(')');
  REQUIRE(open != std::string::npos);
  REQUIRE(close != std::string::npos);
  return {crit, rest.substr(open + 1, close - open - 1)};
}

/// A dt above the critical step is refused: exit code 2, one line on stderr naming the scene
/// file, the line of `dt` and the key run.dt; no output is written.
void check_refused(const std::string& name, const std::string& scene) {
  const auto run = bdem::testing::run_scene(name, scene);
  CAPTURE(run.err);
  CHECK(run.exit_code == 2);
  const auto lines = run.err_lines();
  REQUIRE(lines.size() == 1);
  const int line = bdem::testing::line_of(scene, "dt =");
  REQUIRE(line > 0);
  CHECK(lines[0].find(fmt::format("scene.toml:{}: run.dt:", line)) != std::string::npos);
  CHECK(lines[0].find("critical") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(run.out_dir / "history.csv"));
}

}  // namespace

TEST_CASE("dt guard, normal mode of a bonded pair: 0.98 of sqrt(2m/k) stays bounded, 1.02 grows or is refused",
          "[physics][dt]") {
  const double m = mass(), delta = 1e-7;  // initial compression
  const double crit = std::sqrt(2.0 * m / kK);
  const std::string parts =
      fmt::format("  {{id = 1, x = {}, y = 0.0, r = {}}},\n  {{id = 2, x = {}, y = 0.0, r = {}}},\n",
                  num(-kR + 0.5 * delta), num(kR), num(kR - 0.5 * delta), num(kR));
  const double ks = 0.2 * kK;  // below k/3: the normal mode sets the step
  const long steps = 5000;
  auto scene = [&](double dt) { return bonded_scene(parts, "[[1, 2]]", ks, dt, steps, "[[1, 2]]"); };

  const auto [reported, mode] = reported_critical("physics/dt_normal_check", scene(0.5 * crit));
  CHECK(reported == Approx(crit).epsilon(1e-5));  // printed with 6 digits
  CHECK(mode == "normal, two free disks");

  // 0.98: u_n = delta cos(n theta), never above delta.
  const double dt = 0.98 * crit;
  const auto run = bdem::testing::run_scene("physics/dt_normal_098", scene(dt));
  REQUIRE(run.exit_code == 0);
  const Csv p = Csv::read(run.out_dir / "pairs.csv");
  REQUIRE(p.rows() == static_cast<std::size_t>(steps + 1));
  const double c = 1.0 - (2.0 * kK / m) * dt * dt / 2.0;
  double amp_late = 0;
  for (std::size_t k = 0; k < p.rows(); ++k) {
    const auto n = static_cast<long>(p["step"][k]);
    CAPTURE(n);
    REQUIRE(p["un"][k] == Approx(delta * cheb_t(n, c)).epsilon(0).margin(1e-5 * delta));
    REQUIRE(std::fabs(p["un"][k]) <= delta * (1 + 1e-6));
    if (n > steps - 1000) amp_late = std::max(amp_late, std::fabs(p["un"][k]));
  }
  CHECK(amp_late > 0.97 * delta);  // neither growing nor damped

  check_refused("physics/dt_normal_102", scene(1.02 * crit));

  // Past the guard (--allow-unstable-dt), 1.02 grows as delta T_n(c) with |c| > 1: by a factor
  // of about 1.5 a step, until the bond breaks.
  const double dt2 = 1.02 * crit;
  const auto fast = bdem::testing::run_scene("physics/dt_normal_102_run", scene(dt2), {"--allow-unstable-dt"});
  INFO(fast.err);
  REQUIRE((fast.exit_code == 0 || fast.exit_code == 3));
  const Csv q = Csv::read(fast.out_dir / "pairs.csv");
  const double c2 = 1.0 - (2.0 * kK / m) * dt2 * dt2 / 2.0;
  REQUIRE(c2 < -1.0);
  REQUIRE(q.rows() > 16);
  for (std::size_t k = 0; k <= 16; ++k) {
    const auto n = static_cast<long>(q["step"][k]);
    CAPTURE(n);
    CHECK(q["un"][k] == Approx(delta * cheb_t(n, c2)).epsilon(1e-6));
  }
  CHECK(std::fabs(q["un"][16]) > 100 * delta);  // 1.43^16 ~ 300 with these numbers
}

TEST_CASE("dt guard, shear-rotation mode (ks > kn/3): 0.98 of 2/sqrt(6 ks/m) stays bounded, 1.02 is refused",
          "[physics][dt]") {
  // Two touching free disks in the mode shape of the shear-rotation mode: v_y = +a and -a,
  // omega = 2a/r for both (zero momentum and angular momentum), so v_s = -6a and
  // u_s'' = -(6 ks/m) u_s.
  const double m = mass(), ks = kK, a = 1e-3;
  const double crit = 2.0 / std::sqrt(6.0 * ks / m);
  const std::string parts = fmt::format(
      "  {{id = 1, x = {}, y = 0.0, r = {}, vy = {}, omega = {}}},\n"
      "  {{id = 2, x = {}, y = 0.0, r = {}, vy = {}, omega = {}}},\n",
      num(-kR), num(kR), num(a), num(2 * a / kR), num(kR), num(kR), num(-a), num(2 * a / kR));
  const long steps = 5000;
  auto scene = [&](double dt) { return bonded_scene(parts, "[[1, 2]]", ks, dt, steps, "[[1, 2]]"); };

  const auto [reported, mode] = reported_critical("physics/dt_shear_check", scene(0.5 * crit));
  CHECK(reported == Approx(crit).epsilon(1e-5));
  CHECK(mode == "shear-rotation, two free disks");

  // 0.98: u_s,n = -6a dt sin(n theta)/sin(theta).
  const double dt = 0.98 * crit;
  const auto run = bdem::testing::run_scene("physics/dt_shear_098", scene(dt));
  REQUIRE(run.exit_code == 0);
  const Csv p = Csv::read(run.out_dir / "pairs.csv");
  REQUIRE(p.rows() == static_cast<std::size_t>(steps + 1));
  const double c = 1.0 - (6.0 * ks / m) * dt * dt / 2.0;
  const double amp = 6.0 * a * dt / std::sin(std::acos(c));
  double amp_late = 0;
  for (std::size_t k = 0; k < p.rows(); ++k) {
    const auto n = static_cast<long>(p["step"][k]);
    CAPTURE(n);
    REQUIRE(p["us"][k] == Approx(-6.0 * a * dt * cheb_u_prev(n, c)).epsilon(0).margin(1e-4 * amp));
    REQUIRE(std::fabs(p["us"][k]) <= amp * (1 + 1e-4));
    if (n > steps - 1000) amp_late = std::max(amp_late, std::fabs(p["us"][k]));
  }
  CHECK(amp_late > 0.97 * amp);

  check_refused("physics/dt_shear_102", scene(1.02 * crit));
}

TEST_CASE("velocity Verlet is stable up to 2/omega_max: a bonded chain of three disks at 0.98 and 1.02",
          "[physics][dt]") {
  // Three bonded disks in a row have omega_max^2 = 3k/m (mode 1, -2, 1), above the 2k/m of the
  // pair the guard assumes, so both steps here pass the guard (0.80 and 0.83 of its limit)
  // while the second is unstable.
  const double m = mass(), eps = 1e-9;
  const double crit_chain = 2.0 / std::sqrt(3.0 * kK / m);
  const std::string parts = fmt::format(
      "  {{id = 1, x = {}, y = 0.0, r = {}}},\n  {{id = 2, x = {}, y = 0.0, r = {}}},\n"
      "  {{id = 3, x = {}, y = 0.0, r = {}}},\n",
      num(-2 * kR + eps), num(kR), num(-2 * eps), num(kR), num(2 * kR + eps), num(kR));
  const std::string pairs = "[[1, 2], [2, 3]]";
  for (const double f : {0.98, 1.02}) {
    CAPTURE(f);
    const double dt = f * crit_chain;
    const long steps = f < 1 ? 3000 : 30;
    const std::string scene = bonded_scene(parts, pairs, 0.2 * kK, dt, steps, pairs);
    const auto run = bdem::testing::run_scene(fmt::format("physics/dt_chain_{}", f), scene);
    REQUIRE(run.exit_code == 0);
    const Csv p = Csv::read(run.out_dir / "pairs.csv");
    const Csv a = p.where("id1", 1), b = p.where("id1", 2);
    REQUIRE(a.rows() == static_cast<std::size_t>(steps + 1));
    const double c = 1.0 - (3.0 * kK / m) * dt * dt / 2.0;
    double amp = 0;
    for (std::size_t k = 0; k < a.rows(); ++k) {
      const auto n = static_cast<long>(a["step"][k]);
      const double want = 3 * eps * cheb_t(n, c);
      CAPTURE(n, want);
      REQUIRE(a["un"][k] == Approx(want).epsilon(1e-5).margin(1e-5 * 3 * eps));
      REQUIRE(b["un"][k] == Approx(-a["un"][k]).epsilon(1e-5).margin(1e-5 * 3 * eps));
      amp = std::max(amp, std::fabs(a["un"][k]));
    }
    if (f < 1)
      CHECK(amp <= 3 * eps * (1 + 1e-5));
    else
      CHECK(amp > 1e4 * 3 * eps);  // (|c| + sqrt(c^2 - 1))^30 ~ 1.6e5
  }
}

namespace {

/// Stability limit of velocity Verlet with a dashpot that sees the half-step velocity, as a
/// fraction of the undamped 2/omega: u_{n+1} = (2 - 2 zeta W - W^2) u_n - (1 - 2 zeta W) u_{n-1}
/// has a root at -1 when W = 2 (sqrt(1 + zeta^2) - zeta).
double damped_factor(double zeta) { return std::sqrt(1.0 + zeta * zeta) - zeta; }

/// The damped-guard contract for one scene: `bdem check` reports the closed-form limit `crit`,
/// 0.98 of it decays (trace column `col` of the pair), 1.02 of it is refused.
void check_damped_limit(const std::string& name, double crit, const std::function<std::string(double)>& scene,
                        const std::string& col) {
  const auto [reported, mode] = reported_critical("physics/" + name + "_check", scene(0.5 * crit));
  CAPTURE(reported, crit, mode);
  CHECK(reported == Approx(crit).epsilon(1e-5));

  const auto run = bdem::testing::run_scene("physics/" + name + "_098", scene(0.98 * crit));
  REQUIRE(run.exit_code == 0);
  const Csv p = Csv::read(run.out_dir / "pairs.csv");
  // Near the limit one root of the recurrence is close to -1, so the decay is slow at first:
  // compare the first ten steps with the last quarter of the run.
  double early = 0, late = 0;
  for (std::size_t k = 0; k < p.rows(); ++k) {
    REQUIRE(p["bonded"][k] == 1);
    if (k <= 10) early = std::max(early, std::fabs(p[col][k]));
    if (4 * k >= 3 * p.rows()) late = std::max(late, std::fabs(p[col][k]));
  }
  CAPTURE(early, late);
  CHECK(late < 1e-3 * early);  // damped, not growing

  check_refused("physics/" + name + "_102", scene(1.02 * crit));
}

}  // namespace

TEST_CASE("dt guard with a shear dashpot: the shear-rotation limit is 2/sqrt(6 ks/m) (sqrt(1 + 3 b^2) - sqrt(3) b)",
          "[physics][dt]") {
  // The shear dashpot c = 2 beta sqrt(ks m_eff) acts on the shear-rotation mode, whose mass is
  // m_eff/3 (u_s'' = -3 ks u_s / m_eff): its damping ratio is sqrt(3) beta.
  const double m = mass(), ks = kK, a = 1e-3, beta = 0.3;
  const double crit = 2.0 / std::sqrt(6.0 * ks / m) * damped_factor(std::sqrt(3.0) * beta);
  const std::string parts = fmt::format(
      "  {{id = 1, x = {}, y = 0.0, r = {}, vy = {}, omega = {}}},\n"
      "  {{id = 2, x = {}, y = 0.0, r = {}, vy = {}, omega = {}}},\n",
      num(-kR), num(kR), num(a), num(2 * a / kR), num(kR), num(kR), num(-a), num(2 * a / kR));
  auto scene = [&](double dt) {
    return bonded_scene(parts, "[[1, 2]]", ks, dt, 400, "[[1, 2]]") + fmt::format("[damping]\nshear = {}\n", beta);
  };
  check_damped_limit("dt_shear_damped", crit, scene, "us");
}

TEST_CASE("dt guard with a normal dashpot takes the minimum over the damped modes, not only the undamped limit",
          "[physics][dt]") {
  // ks > kn/3: undamped, the shear-rotation mode sets the step; the normal dashpot lowers the
  // normal limit sqrt(2m/k) by sqrt(1 + b^2) - b below it.
  const double m = mass(), ks = 1e8, delta = 1e-7, beta = 0.3;
  const double crit =
      std::min(std::sqrt(2.0 * m / kK) * damped_factor(beta), 2.0 / std::sqrt(6.0 * ks / m) * damped_factor(0.0));
  REQUIRE(crit < 2.0 / std::sqrt(6.0 * ks / m));  // the damped normal mode is the limit
  const std::string parts =
      fmt::format("  {{id = 1, x = {}, y = 0.0, r = {}}},\n  {{id = 2, x = {}, y = 0.0, r = {}}},\n",
                  num(-kR + 0.5 * delta), num(kR), num(kR - 0.5 * delta), num(kR));
  auto scene = [&](double dt) {
    return bonded_scene(parts, "[[1, 2]]", ks, dt, 400, "[[1, 2]]") + fmt::format("[damping]\nnormal = {}\n", beta);
  };
  check_damped_limit("dt_normal_damped", crit, scene, "un");
}

TEST_CASE("a diverging run stops at the first step a disk moves more than half the skin, naming the disk",
          "[physics][dt][stability]") {
  // A disk squeezed between two parallel walls (1e-4 m overlap on each side), pushed sideways,
  // at 3 times the critical step of the disk-on-wall mode: the oscillation grows by an order of
  // magnitude a step. history.csv is written only every 1e6 steps, so only the every-step checks
  // can catch it; the trace every step shows the last state before it.
  const double r = 0.003, m = 2650.0 * bdem::testing::kPi * r * r, k = 2.1e8;
  const double dt = 3.0 * 2.0 * std::sqrt(m / (2.0 * k));  // both walls press: stiffness 2k
  const std::string scene = fmt::format(R"([[particles]]
id = 7
x = 0.0
y = 0.0
r = {}
vx = 0.01

[[walls]]
point = [{}, 0.0]
normal = [1.0, 0.0]

[[walls]]
point = [{}, 0.0]
normal = [-1.0, 0.0]

[run]
dt = {}
steps = 100000

[output]
every = 1000000
trace_particles = [7]
trace_every = 1
)",
                                        num(r), num(-r + 1e-4), num(r - 1e-4), num(dt));
  const auto run = bdem::testing::run_scene("physics/diverge", scene, {"--allow-unstable-dt"});
  CAPTURE(run.err);
  CHECK(run.exit_code == 3);
  CHECK(run.err.find("the motion diverged: a disk moved more than half the neighbour skin") != std::string::npos);
  CHECK(run.err.find("more than half the skin a step: 1: 7") != std::string::npos);
  // The step named is the one after the last traced (finite) state, and it came early.
  const Csv p = Csv::read(run.out_dir / "particles.csv");
  REQUIRE(p.rows() > 2);
  const auto last = static_cast<long>(p["step"][p.rows() - 1]);
  CHECK(std::isfinite(p["x"][p.rows() - 1]));
  CHECK(std::isfinite(p["vx"][p.rows() - 1]));
  CHECK(run.err.find(fmt::format("step {}: the motion diverged", last + 1)) != std::string::npos);
  CHECK(last < 100);
  // The outputs up to then are kept: history.csv has its header and the row of step 0.
  const Csv h = Csv::read(run.out_dir / "history.csv");
  CHECK(h.rows() == 1);
}
