// Physics through the real command line (docs/physics.md §2-§3): scenes are written to a fresh
// folder, run with `bdem run`, and the traced outputs are checked against closed forms of the
// contact law and of rigid-body mechanics. Nothing here is a number copied from bdem's output.
#include <fmt/format.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "core/engine.hpp"
#include "tests/support.hpp"

using bdem::testing::Csv;
using bdem::testing::num;
using bdem::testing::read_text;
using bdem::testing::run_scene;

namespace {

using bdem::testing::kPi;
constexpr double kDensity = 2650.0;  // kg/m^3, written into every scene
constexpr double kThickness = 1.0;   // m

double disk_mass(double r) { return bdem::testing::disk_mass(r, kDensity, kThickness); }
std::string material(double kn, double ks, double mu) {
  return bdem::testing::material_table(kDensity, kThickness, kn, ks, mu);
}

/// Linear spring-dashpot collision of two bodies (reduced mass m_eff, stiffness k, damping
/// ratio zeta < 1/sqrt(2)) approaching at relative speed v: overlap x(t) = (v/wd) e^{-zeta w0 t}
/// sin(wd t). Returns the duration of the force and the coefficient of restitution.
struct Collision {
  double duration;
  double restitution;
};
Collision spring_dashpot(double w0, double zeta, bool clipped) {
  const double s = std::sqrt(1.0 - zeta * zeta);
  const double wd = w0 * s;
  if (!clipped) {
    // The contact lasts until the overlap is back to zero, half a damped period; near the end
    // the dashpot pulls (k x + c x' < 0).
    return {kPi / wd, std::exp(-zeta * kPi / s)};
  }
  // Clipped: the force ends when k x + c x' = 0, tan(wd t) = -2 zeta s / (1 - 2 zeta^2); the
  // bodies then separate freely at the velocity of that instant, still overlapping.
  const double phase = kPi - std::atan(2.0 * zeta * s / (1.0 - 2.0 * zeta * zeta));
  const double tf = phase / wd;
  const double e = std::exp(-zeta * w0 * tf) * std::fabs(std::cos(phase) - zeta / s * std::sin(phase));
  return {tf, e};
}

}  // namespace

namespace {

struct CollisionCase {
  double beta;  // normal damping ratio
  bool clip;    // clip_normal
};

constexpr double kCollR = 0.004, kCollKn = 2.1e8, kCollV0 = 0.5;  // each disk moves at v0 towards the other

double collision_w0() { return std::sqrt(kCollKn / (0.5 * disk_mass(kCollR))); }
double collision_dt() { return (kPi / collision_w0()) / 4000.0; }  // 4000 steps per undamped half period
long collision_steps(double beta) {
  return static_cast<long>(std::ceil(1.3 * kPi / (collision_w0() * std::sqrt(1.0 - beta * beta)) / collision_dt()));
}

std::string collision_scene(const CollisionCase& c) {
  // The disks touch exactly at t = 0 (x = -r and +r are exact, and so is their distance 2r).
  const double r = kCollR;
  const long steps = collision_steps(c.beta);
  return fmt::format(
      "particles = [\n"
      "  {{id = 1, x = {}, y = 0.0, r = {}, vx = {}}},\n"
      "  {{id = 2, x = {}, y = 0.0, r = {}, vx = {}}},\n"
      "]\n{}"
      "[damping]\nnormal = {}\nclip_normal = {}\n"
      "[run]\nsteps = {}\ndt = {}\n"
      "[output]\nevery = {}\ntrace_every = 1\ntrace_particles = [1, 2]\ntrace_pairs = [[1, 2]]\n",
      num(-r), num(r), num(kCollV0), num(r), num(r), num(-kCollV0), material(kCollKn, 6e7, 0.2), num(c.beta), c.clip,
      steps, num(collision_dt()), steps);
}

void check_collision(const CollisionCase& c, const bdem::testing::Run& run) {
  const double m_eff = 0.5 * disk_mass(kCollR), w0 = collision_w0(), v0 = kCollV0, kn = kCollKn;
  const double c_dash = 2.0 * c.beta * std::sqrt(kn * m_eff);
  const Collision want = spring_dashpot(w0, c.beta, c.clip);
  REQUIRE(run.exit_code == 0);
  const Csv pairs = Csv::read(run.out_dir / "pairs.csv");
  const Csv parts = Csv::read(run.out_dir / "particles.csv");
  const Csv p1 = parts.where("id", 1), p2 = parts.where("id", 2);
  REQUIRE(pairs.rows() == static_cast<std::size_t>(collision_steps(c.beta) + 1));
  REQUIRE(p1.rows() == pairs.rows());
  REQUIRE(p2.rows() == pairs.rows());
  const auto& t = pairs["time"];
  const auto& un = pairs["un"];
  const auto& fn = pairs["fn"];
  const auto &vx1 = p1["vx"], &vx2 = p2["vx"];

  // Newton's third law: the total momentum stays zero.
  for (std::size_t k = 0; k < vx1.size(); ++k) REQUIRE(std::fabs(vx1[k] + vx2[k]) <= 1e-12 * v0);

  REQUIRE(un[0] == 0.0);
  REQUIRE(un[1] > 0.0);
  double t_end = -1.0;
  std::size_t k_end = 0;
  if (!c.clip) {
    // The contact ends when the overlap returns to zero: interpolate the zero crossing.
    for (std::size_t k = 1; k < un.size() && !k_end; ++k)
      if (un[k] <= 0.0) k_end = k;
    REQUIRE(k_end > 0);
    t_end = t[k_end - 1] + (t[k_end] - t[k_end - 1]) * un[k_end - 1] / (un[k_end - 1] - un[k_end]);
    if (c.beta > 0.0) CHECK(*std::min_element(fn.begin(), fn.end()) < 0.0);  // the dashpot pulls near the end
  } else {
    // The force ends when k x + c x' falls to zero. At the first step with no force the
    // velocities are those the dashpot saw, so the unclipped force there is known exactly.
    for (std::size_t k = 2; k < fn.size() && !k_end; ++k)
      if (fn[k] <= 0.0) k_end = k;
    REQUIRE(k_end > 0);
    const double g = kn * un[k_end] - c_dash * (vx2[k_end] - vx1[k_end]);
    if (g <= 0.0) {
      t_end = t[k_end - 1] + (t[k_end] - t[k_end - 1]) * fn[k_end - 1] / (fn[k_end - 1] - g);
    } else {
      FAIL_CHECK("the force stopped although k u_n + c u_n' > 0 with c = 2 beta sqrt(k m_eff)");
      t_end = 0.5 * (t[k_end - 1] + t[k_end]);
    }
    CHECK(*std::min_element(fn.begin(), fn.end()) >= 0.0);                  // never pulls
    if (c.beta > 0.0) CHECK(un[k_end] > 0.0);                               // flies apart while still overlapping
    for (std::size_t k = k_end; k < fn.size(); ++k) REQUIRE(fn[k] == 0.0);  // no second contact
  }
  const double e = (vx2.back() - vx1.back()) / (2.0 * v0);
  CAPTURE(t_end, want.duration, e, want.restitution);
  CHECK(t_end == Approx(want.duration).epsilon(0.005));
  CHECK(e == Approx(want.restitution).epsilon(0.005));
}

}  // namespace

TEST_CASE("head-on collision of two disks: duration and restitution of the linear spring-dashpot",
          "[physics][collision]") {
  const std::vector<CollisionCase> cases = {{0.0, true},   {0.05, true}, {0.2, true}, {0.5, true},
                                            {0.05, false}, {0.2, false}, {0.5, false}};
  std::vector<std::pair<std::string, std::string>> scenes;
  for (const auto& c : cases)
    scenes.emplace_back(fmt::format("physics/collision_b{}_{}", c.beta, c.clip ? "clip" : "noclip"),
                        collision_scene(c));
  const auto runs = bdem::testing::run_scenes(scenes);
  for (std::size_t k = 0; k < cases.size(); ++k) {
    CAPTURE(cases[k].beta, cases[k].clip, runs[k].err);
    check_collision(cases[k], runs[k]);
  }
}

TEST_CASE("bonded pair pulled apart: knc in compression, knt in tension, pure-tension failure at Fn = -Rt",
          "[physics][bond]") {
  const double r = 0.004, knc = 2.1e8, knt = 8e7, Rt = 1e4, v = 0.1, dt = 1e-6;
  const double delta = 2.0345e-5;  // initial overlap, so that the bond first compresses
  // Closed form: u_n(t) = delta - v t; the bond fails at the first step where knt u_n <= -Rt.
  const double t_fail = (delta + Rt / knt) / v;
  const auto step_fail = static_cast<long>(std::ceil(t_fail / dt));
  const long steps = step_fail + 150;
  const std::string scene = fmt::format(
      "particles = [\n"
      "  {{id = 1, x = 0.0, y = 0.0, r = {}, motion = \"fixed\"}},\n"
      "  {{id = 2, x = {}, y = 0.0, r = {}, vx = {}, motion = \"prescribed\"}},\n"
      "]\n{}"
      "[bond]\nknc = {}\nknt = {}\nks = 6e7\nRt = {}\nRs = {}\nn = 0.2\npairs = [[1, 2]]\n"
      "[run]\nsteps = {}\ndt = {}\n"
      "[output]\nevery = 50\ntrace_every = 1\ntrace_particles = [2]\ntrace_pairs = [[1, 2]]\n",
      num(r), num(2 * r - delta), num(r), num(v), material(2.1e8, 6e7, 0.2), num(knc), num(knt), num(Rt),
      num(1.75 * Rt), steps, num(dt));
  const auto run = run_scene("physics/bond_tension", scene);
  REQUIRE(run.exit_code == 0);
  const Csv pairs = Csv::read(run.out_dir / "pairs.csv");
  REQUIRE(pairs.rows() == static_cast<std::size_t>(steps + 1));
  const auto &step = pairs["step"], &t = pairs["time"], &un = pairs["un"], &fn = pairs["fn"], &fs = pairs["fs"],
             &bonded = pairs["bonded"];
  bool saw_compression = false, saw_tension = false;
  for (std::size_t k = 0; k < pairs.rows(); ++k) {
    CAPTURE(step[k], un[k], fn[k]);
    REQUIRE(un[k] == Approx(delta - v * t[k]).epsilon(0).margin(1e-12));
    REQUIRE(fs[k] == 0.0);
    if (step[k] < step_fail) {
      REQUIRE(bonded[k] == 1.0);
      const double k_branch = un[k] >= 0 ? knc : knt;
      REQUIRE(fn[k] == Approx(k_branch * un[k]).epsilon(0).margin(1e-9 * Rt));
      REQUIRE(fn[k] > -Rt);
      saw_compression |= fn[k] > 0;
      saw_tension |= fn[k] < 0;
    } else {
      REQUIRE(bonded[k] == 0.0);  // broken at the predicted step, and for good
      REQUIRE(fn[k] == 0.0);      // a stretched unbonded pair carries nothing
    }
  }
  CHECK(saw_compression);
  CHECK(saw_tension);

  const Csv brk = Csv::read(run.out_dir / "breakage.csv");
  REQUIRE(brk.rows() == 1);
  CHECK(brk["step"][0] == step_fail);
  CHECK(brk["id1"][0] == 1);
  CHECK(brk["id2"][0] == 2);
  CHECK(brk["mode"][0] == 1);  // pure tension
  // Fn reached -Rt within one step's increment knt v dt.
  CHECK(brk["fn"][0] <= -Rt);
  CHECK(brk["fn"][0] >= -Rt - knt * v * dt * (1 + 1e-9));
  CHECK(brk["fs"][0] == 0.0);
  // The contact point is midway through the gap: x = r - u_n/2 from disk 1.
  CHECK(brk["x"][0] == Approx(r + 0.5 * (v * step_fail * dt - delta)).epsilon(0).margin(1e-12));
  const Csv hist = Csv::read(run.out_dir / "history.csv");
  CHECK(hist["broken_tension"].back() == 1);
  CHECK(hist["bonds_broken"].back() == 1);
  CHECK(hist["bonds_intact"].back() == 0);
  CHECK(hist["bonds_intact"].front() == 1);
}

TEST_CASE("bonded pair sheared at constant normal force: peak Rs (1 + Fn/Rt)^n, then mu Fn with kn",
          "[physics][bond]") {
  // Disk 1 fixed, disk 2 above it spun at a prescribed omega: the centres never move, so the
  // overlap (and Fn) is exactly constant while u_s = -(omega r) t grows (physics.md §2:
  // v_s = (v_j - v_i).s - (omega_i r_i + omega_j r_j)). Three such pairs far apart, one run.
  const double r = 0.004, knc = 2.1e8, knt = 8e7, ksb = 6e7, Rt = 1e4, Rs = 1.75e4, nexp = 0.2;
  const double kn = 1e8, ks = 4e7, mu = 0.3;            // unbonded law, deliberately unlike the bond's
  const double w = 25.0, dt = 1e-6;                     // omega r = 0.1 m/s
  const double inc = ksb * w * r * dt;                  // shear force increment per step
  const std::vector<double> ratios = {1.0, 0.0, -0.5};  // Fn / Rt
  std::string parts;
  double peak_max = 0;
  for (std::size_t p = 0; p < ratios.size(); ++p) {
    const double x = ratios[p];
    const double delta = x >= 0 ? x * Rt / knc : x * Rt / knt;  // overlap giving Fn = x Rt
    const double X = 0.1 * static_cast<double>(p);
    parts += fmt::format(
        "  {{id = {}, x = {}, y = 0.0, r = {}, motion = \"fixed\"}},\n"
        "  {{id = {}, x = {}, y = {}, r = {}, omega = {}, motion = \"prescribed\"}},\n",
        2 * p + 1, num(X), num(r), 2 * p + 2, num(X), num(2 * r - delta), num(r), num(w));
    peak_max = std::max(peak_max, Rs * std::pow(1.0 + x, nexp));
  }
  const auto steps = static_cast<long>(std::ceil(1.15 * peak_max / inc));
  const std::string scene = fmt::format(
      "particles = [\n{}]\n{}"
      "[bond]\nknc = {}\nknt = {}\nks = {}\nRt = {}\nRs = {}\nn = {}\npairs = [[1, 2], [3, 4], [5, 6]]\n"
      "[run]\nsteps = {}\ndt = {}\n"
      "[output]\nevery = 100\ntrace_every = 1\ntrace_particles = [2, 4, 6]\n"
      "trace_pairs = [[1, 2], [3, 4], [5, 6]]\n",
      parts, material(kn, ks, mu), num(knc), num(knt), num(ksb), num(Rt), num(Rs), num(nexp), steps, num(dt));
  const auto run = run_scene("physics/bond_shear", scene);
  REQUIRE(run.exit_code == 0);
  const Csv pairs = Csv::read(run.out_dir / "pairs.csv");
  const Csv traced = Csv::read(run.out_dir / "particles.csv");
  const Csv brk = Csv::read(run.out_dir / "breakage.csv");
  CHECK(brk.rows() == ratios.size());

  for (std::size_t p = 0; p < ratios.size(); ++p) {
    const double x = ratios[p];
    CAPTURE(x);
    const double delta = x >= 0 ? x * Rt / knc : x * Rt / knt;
    const double peak = Rs * std::pow(1.0 + x, nexp);  // closed form of the envelope
    const auto step_fail = static_cast<long>(std::ceil(peak / inc));
    const auto id1 = static_cast<double>(2 * p + 1), id2 = static_cast<double>(2 * p + 2);
    const Csv pr = pairs.where("id1", id1, "id2", id2);
    const Csv pt = traced.where("id", id2);
    REQUIRE(pr.rows() == static_cast<std::size_t>(steps + 1));
    REQUIRE(pt.rows() == pr.rows());
    for (std::size_t k = 0; k < pr.rows(); ++k) {
      const double step = pr["step"][k], t = pr["time"][k];
      const double fn = pr["fn"][k], fs = pr["fs"][k], us = pr["us"][k];
      CAPTURE(step, fn, fs, us);
      REQUIRE(pr["un"][k] == Approx(delta).epsilon(0).margin(1e-15));
      // The contact's force on disk 2 is Fn n - Fs s with n = (0, 1), s = (-1, 0); its torque +Fs r.
      REQUIRE(pt["fx"][k] == Approx(fs).epsilon(0).margin(1e-9));
      REQUIRE(pt["fy"][k] == Approx(fn).epsilon(0).margin(1e-9));
      REQUIRE(pt["torque"][k] == Approx(fs * r).epsilon(0).margin(1e-11));
      if (step < step_fail) {
        REQUIRE(pr["bonded"][k] == 1);
        REQUIRE(fn == Approx(x * Rt).epsilon(0).margin(1e-6 * Rt));
        REQUIRE(us == Approx(-w * r * t).epsilon(0).margin(1e-15));
        REQUIRE(fs == Approx(ksb * us).epsilon(0).margin(1e-9 * Rs));
        REQUIRE(std::fabs(fs) < peak);
      } else {
        REQUIRE(pr["bonded"][k] == 0);
        if (x > 0) {
          // Residual: unbonded stiffness kn on the same overlap, sliding at mu Fn against the spin.
          REQUIRE(fn == Approx(kn * delta).epsilon(1e-9));
          REQUIRE(fs == Approx(-mu * fn).epsilon(1e-9));
        } else {
          REQUIRE(fn == 0.0);  // u_n <= 0: an unbonded pair carries nothing
          REQUIRE(fs == 0.0);
        }
      }
    }
    const Csv b = brk.where("id1", id1);
    REQUIRE(b.rows() == 1);
    CHECK(b["step"][0] == step_fail);
    CHECK(b["mode"][0] == (x < 0 ? 2 : 3));  // tension-shear below Fn = 0, compression-shear from it
    CHECK(b["fn"][0] == Approx(x * Rt).epsilon(0).margin(1e-6 * Rt));
    CHECK(std::fabs(b["fs"][0]) >= peak);
    CHECK(std::fabs(b["fs"][0]) <= peak + inc * (1 + 1e-9));  // within one step's increment
  }
  const Csv hist = Csv::read(run.out_dir / "history.csv");
  CHECK(hist["broken_compression_shear"].back() == 2);
  CHECK(hist["broken_tension_shear"].back() == 1);
  CHECK(hist["broken_tension"].back() == 0);
}

TEST_CASE("a disk sliding on a frictional floor ends up rolling at 2/3 of its initial speed", "[physics][friction]") {
  // The floor is a fixed disk of radius 50 m (the disk-disk law; a frictional wall is the next
  // test's). A solid disk launched
  // at v0 without spin slides with deceleration mu g and angular acceleration 2 mu g / r until
  // v = -omega r (rolling to +x on a floor below means omega < 0), at t_s = v0 / (3 mu g),
  // leaving v = 2 v0 / 3 whatever mu.
  const double R = 50.0, r = 0.01, kn = 1e6, ks = 1e6, mu = 0.5, g = 9.81, v0 = 0.5;
  const double m = disk_mass(r);
  const double delta = m * g / kn;  // equilibrium overlap
  const double t_s = v0 / (3.0 * mu * g);
  const std::string scene = fmt::format(
      "particles = [\n"
      "  {{id = 1, x = 0.0, y = {}, r = {}, motion = \"fixed\"}},\n"
      "  {{id = 2, x = 0.0, y = {}, r = {}, vx = {}}},\n"
      "]\n{}"
      "[damping]\nnormal = 0.3\nshear = 0.3\n"
      "[run]\nduration = {}\ndt_factor = 0.05\ngravity = [0.0, {}]\n"
      "[output]\nevery = 100\ntrace_every = 5\ntrace_particles = [2]\n",
      num(-R), num(R), num(r - delta), num(r), num(v0), material(kn, ks, mu), num(2.5 * t_s), num(-g));
  const auto run = run_scene("physics/rolling", scene);
  REQUIRE(run.exit_code == 0);
  const Csv p = Csv::read(run.out_dir / "particles.csv");
  const auto &t = p["time"], &vx = p["vx"], &om = p["omega"];
  REQUIRE(t.back() > 2.4 * t_s);

  // Sliding phase, at t_s / 2: v = v0 - mu g t, omega r = -2 mu g t.
  const auto half = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), 0.5 * t_s) - t.begin());
  REQUIRE(half < t.size());
  CHECK(vx[half] == Approx(v0 - mu * g * t[half]).epsilon(0).margin(0.01 * v0));
  CHECK(om[half] * r == Approx(-2.0 * mu * g * t[half]).epsilon(0).margin(0.01 * v0));

  // Rolling: v = 2 v0 / 3 and omega r = -v.
  CAPTURE(vx.back(), om.back() * r);
  CHECK(vx.back() == Approx(2.0 * v0 / 3.0).epsilon(0.01));
  CHECK(om.back() * r == Approx(-vx.back()).epsilon(0.01));
}

TEST_CASE("disks launched with spin along a frictional wall end rolling at (2 v0 - r omega0) / 3",
          "[physics][friction]") {
  // tests/scenes/rolling_disks.toml, also run on 2-4 ranks by the rank tests: six disks on a wall
  // of friction 0.3, some with backspin (omega0 > 0), some with topspin. Sliding, each keeps its
  // angular momentum about the contact point, I omega - m r v, until it rolls (omega r = -v):
  // v_f = (2 v0 - r omega0) / 3, at t = |v0 + r omega0| / (3 mu g) (at most 0.14 s of the 0.3 s).
  const std::string scene =
      read_text(std::filesystem::path(BDEM_SOURCE_DIR) / "tests" / "scenes" / "rolling_disks.toml");
  const auto run = run_scene("physics/rolling_disks", scene);
  REQUIRE(run.exit_code == 0);
  const Csv p = Csv::read(run.out_dir / "particles.csv");
  const double r = 0.005;
  const double v0[] = {0.2, 0.4, 0.6, 0.8, 1.0, 1.2}, w0[] = {0.0, 40.0, -40.0, 80.0, 0.0, -100.0};
  for (int k = 0; k < 6; ++k) {
    INFO("disk " << k + 1);
    const Csv d = p.where("id", k + 1);
    REQUIRE(d.rows() > 2);
    REQUIRE(d["vx"][0] == v0[k]);
    REQUIRE(d["omega"][0] == w0[k]);
    const double vf = (2.0 * v0[k] - r * w0[k]) / 3.0;
    CHECK(d["vx"].back() == Approx(vf).epsilon(1e-3));
    CHECK(-d["omega"].back() * r == Approx(vf).epsilon(1e-3));
  }
}

TEST_CASE("a stage's rolling resistance brakes rolling disks to a stop at 3 v0^2 r / (4 mu_r g R_r)",
          "[physics][rolling]") {
  // tests/scenes/rolling_resistance.toml, also run on 2-4 ranks by the rank tests: no rolling
  // resistance in [material], rolling_friction = 0.1 in the stage. Disks rolling on a fixed disk
  // of radius 500 m (a floor, R_r = r R / (r + R)) are braked by the limit moment mu_r R_r m g at
  // (2/3) mu_r g R_r / r (the kinetic energy (3/4) m v^2 goes into the moment's work) and stop
  // after 3 v0^2 r / (4 mu_r g R_r). The floor's curvature adds or takes (2/3) g x / R: at most
  // 0.25 % of the braking where the disks roll (within 0.12 m of its top).
  const std::string scene =
      read_text(std::filesystem::path(BDEM_SOURCE_DIR) / "tests" / "scenes" / "rolling_resistance.toml");
  const auto run = run_scene("physics/rolling_resistance", scene);
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  const Csv p = Csv::read(run.out_dir / "particles.csv");
  const double R = 500.0, r = 0.01, mu_r = 0.1, g = 9.81;
  const double rr = r * R / (r + R), a = 2.0 / 3.0 * mu_r * g * rr / r;
  const double v0[] = {0.1, 0.2, 0.3};
  for (int k = 0; k < 3; ++k) {
    INFO("disk " << k + 2);
    const Csv d = p.where("id", k + 2);
    REQUIRE(d.rows() > 10);
    REQUIRE(d["vx"][0] == v0[k]);
    const auto& x = d["x"];
    CHECK(std::fabs(d["vx"].back()) < 1e-3 * v0[k]);
    CHECK(*std::max_element(x.begin(), x.end()) - x[0] == Approx(0.5 * v0[k] * v0[k] / a).epsilon(5e-3));
  }
}

TEST_CASE("a disk that may not turn slides to rest at v0^2 / (2 mu g) on a frictional floor", "[physics][friction]") {
  // The stage option rotation = false (loose-specimen preparation): the spin stays 0, so the
  // disk decelerates at mu g until it stops, at t = v0 / (mu g), after v0^2 / (2 mu g).
  const double R = 50.0, r = 0.01, kn = 1e6, ks = 1e6, mu = 0.5, g = 9.81, v0 = 0.5;
  const double m = disk_mass(r);
  const double delta = m * g / kn;
  const double t_stop = v0 / (mu * g), dt = 2e-5;
  const auto steps = static_cast<std::int64_t>(1.5 * t_stop / dt);
  const std::string scene = fmt::format(
      "particles = [\n"
      "  {{id = 1, x = 0.0, y = {}, r = {}, motion = \"fixed\"}},\n"
      "  {{id = 2, x = 0.0, y = {}, r = {}, vx = {}}},\n"
      "]\n{}"
      "[damping]\nnormal = 0.3\nshear = 0.3\n"
      "[run]\ndt = {}\ngravity = [0.0, {}]\n"
      "[output]\nevery = 100\ntrace_every = 5\ntrace_particles = [2]\n"
      "[[stages]]\nkind = \"run\"\nsteps = {}\nrotation = false\n",
      num(-R), num(R), num(r - delta), num(r), num(v0), material(kn, ks, mu), num(dt), num(-g), steps);
  const auto run = run_scene("physics/no_rotation", scene);
  REQUIRE(run.exit_code == 0);
  const Csv p = Csv::read(run.out_dir / "particles.csv");
  const auto &t = p["time"], &x = p["x"], &vx = p["vx"], &om = p["omega"];
  REQUIRE(t.back() > 1.4 * t_stop);
  const auto half = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), 0.5 * t_stop) - t.begin());
  REQUIRE(half < t.size());
  CHECK(vx[half] == Approx(v0 - mu * g * t[half]).epsilon(0).margin(0.01 * v0));
  for (double w : om) REQUIRE(w == 0.0);
  CAPTURE(vx.back(), x.back());
  CHECK(std::fabs(vx.back()) < 0.01 * v0);
  CHECK(x.back() == Approx(v0 * v0 / (2.0 * mu * g)).epsilon(0.02));
}

TEST_CASE("local damping measured from the affine field opposes motion relative to it, not absolute motion",
          "[physics][damping]") {
  // Two free disks far apart under a body force F = m g along +x, local damping alpha, and the
  // field v_a(x) = exx x. Disk 1 at x = -0.2 moves at -0.3 m/s: backwards absolutely, forwards
  // relative to the field (-0.4 m/s there). Disk 2 at x = 0.2 moves at +0.3 m/s: forwards
  // absolutely, backwards relative to the field (+0.4 m/s). Both half kicks of a step see the same
  // signs, so one step adds dt F'/m with F' = (1 -+ alpha) F: measured from the field, (1 - alpha) F
  // on disk 1 and (1 + alpha) F on disk 2; measured from rest, the other way round.
  const double g = 3.0, alpha = 0.6, exx = 2.0, dt = 1e-5, r = 0.004;
  const double m = 2650.0 * kPi * r * r;
  auto step = [&](bool affine) {
    bdem::Engine e;
    bdem::ModelParams mp;
    mp.dt = dt;
    mp.skin = 1e-4;
    mp.gx = g;
    mp.damping.local_alpha = alpha;
    e.configure(mp);
    e.particles.add_owned(1, -0.2, 0.0, r, m, bdem::Motion::Free, -0.3, 0.0);
    e.particles.add_owned(2, 0.2, 0.5, r, m, bdem::Motion::Free, 0.3, 0.0);
    e.frame.on = affine;
    e.frame.exx = exx;
    e.rebuild();
    e.compute_forces(0.0, 0);
    e.step_serial(1);
    return std::vector<double>{e.particles.vx[0] + 0.3, e.particles.vx[1] - 0.3};
  };
  const auto aff = step(true), abs = step(false);
  CHECK(aff[0] == Approx(dt * (1.0 - alpha) * g).epsilon(1e-6));
  CHECK(aff[1] == Approx(dt * (1.0 + alpha) * g).epsilon(1e-6));
  CHECK(abs[0] == Approx(dt * (1.0 + alpha) * g).epsilon(1e-6));
  CHECK(abs[1] == Approx(dt * (1.0 - alpha) * g).epsilon(1e-6));
}

TEST_CASE("global damping slows a free disk by (1 - c dt/2)^2 a step, about exp(-c t), and spares the affine field",
          "[physics][damping]") {
  // A free disk, no force: each half kick multiplies v and omega by (1 - x), x = c dt / 2, so after
  // n steps v = v0 (1 - x)^(2n); the drift after the first half kick of step k moves it by
  // dt v0 (1 - x)^(2k - 1), which sums to dt v0 (1 - x) (1 - (1 - x)^(2n)) / (1 - (1 - x)^2).
  const double c = 200.0, dt = 1e-5, r = 0.004, x = 0.5 * c * dt;
  const double m = 2650.0 * kPi * r * r;
  const int n = 1000;
  bdem::Engine e;
  bdem::ModelParams mp;
  mp.dt = dt;
  mp.skin = 1e-3;
  mp.damping.global_rate = c;
  e.configure(mp);
  e.particles.add_owned(1, 0.0, 0.0, r, m, bdem::Motion::Free, 0.5, -0.2, 3.0);
  e.rebuild();
  e.compute_forces(0.0, 0);
  for (int k = 1; k <= n; ++k) e.step_serial(k);
  const double decay = std::pow(1.0 - x, 2 * n);
  const auto& p = e.particles;
  CHECK(p.vx[0] == Approx(0.5 * decay).epsilon(1e-12));
  CHECK(p.vy[0] == Approx(-0.2 * decay).epsilon(1e-12));
  CHECK(p.w[0] == Approx(3.0 * decay).epsilon(1e-12));
  const double path = dt * (1.0 - x) * (1.0 - decay) / (1.0 - (1.0 - x) * (1.0 - x));
  CHECK(p.x[0] == Approx(0.5 * path).epsilon(1e-10));
  CHECK(p.y[0] == Approx(-0.2 * path).epsilon(1e-10));
  // The continuous limit: exp(-c t) and the distance v0 (1 - exp(-c t)) / c, to O(c dt) (here 1e-3).
  const double t = n * dt;
  CHECK(p.vx[0] == Approx(0.5 * std::exp(-c * t)).epsilon(2e-3));
  CHECK(p.x[0] == Approx(0.5 * (1.0 - std::exp(-c * t)) / c).epsilon(2e-3));

  // Measured from the affine field v_a = exx x, a disk moving with the field keeps its velocity
  // through a half kick, one moving against it loses (1 - x) of its velocity relative to it.
  auto half = [&](double vx0) {
    bdem::Engine f;
    f.configure(mp);
    f.particles.add_owned(1, 0.2, 0.0, r, m, bdem::Motion::Free, vx0, 0.0);
    f.frame.on = true;
    f.frame.exx = 2.0;
    f.rebuild();
    f.compute_forces(0.0, 0);
    f.kick_drift();
    return f.particles.vx[0];
  };
  CHECK(half(0.4) == 0.4);
  CHECK(half(-0.4) == Approx(0.4 + (1.0 - x) * (-0.8)).epsilon(1e-14));
}
