// Rolling resistance (core/laws/rolling.hpp) against its closed forms: the elastic-plastic
// rolling spring between two disks turned against each other (the moment k_r theta_r up to the
// limit mu_r R_r F_n, elastic unloading from it, nothing once the contact opens), and a disk
// rolling on a rough floor, which the limit moment brakes at (2/3) mu_r g R_r / r to a stop after
// 3 v0^2 r / (4 mu_r g R_r): the work of the moment is the disk's kinetic energy.
#include <catch2/catch.hpp>
#include <cmath>

#include "core/engine.hpp"
#include "core/timestep.hpp"
#include "support.hpp"

using bdem::testing::kPi;

namespace {

constexpr double kR = 0.005;            // m
constexpr double kDensity = 2650.0;     // kg/m^3
constexpr double kKn = 1e7, kKs = 5e6;  // N/m

double mass(double r = kR) { return kDensity * kPi * r * r; }

bdem::ModelParams params(double mu_r, double beta_r) {
  bdem::ModelParams mp;
  mp.material.kn = kKn;
  mp.material.ks = kKs;
  mp.material.mu = 0.5;
  mp.material.mu_roll = mu_r;
  mp.material.beta_roll = beta_r;
  mp.skin = 0.2 * kR;
  return mp;
}

}  // namespace

TEST_CASE("the rolling spring: k_r theta_r up to mu_r R_r F_n, elastic unloading, nothing once open",
          "[physics][law][rolling]") {
  const double mu_r = 0.1, beta_r = 0.8, w0 = 1.0, overlap = 1e-5;
  bdem::Engine e;
  bdem::ModelParams mp = params(mu_r, beta_r);
  mp.dt = 1e-6;
  e.configure(mp);
  // Two disks held in place (prescribed), the first spinning at w0, the second not: theta_r
  // accrues (omega_2 - omega_1) dt = -w0 dt, and the moment on disk 2 is k_r w0 t.
  e.particles.add_owned(1, 0.0, 0.0, kR, mass(), bdem::Motion::Prescribed, 0.0, 0.0, w0);
  e.particles.add_owned(2, 2.0 * kR - overlap, 0.0, kR, mass(), bdem::Motion::Prescribed);
  e.rebuild();
  e.compute_forces(0.0, 0);
  const auto& c = e.contacts;
  REQUIRE(c.size() == 1);
  const double fn = kKn * overlap, rr = 0.5 * kR;
  const double kr = beta_r * kKs * rr * rr, limit = mu_r * rr * fn;
  const double t_limit = limit / (kr * w0);
  const int n_limit = static_cast<int>(t_limit / mp.dt);
  REQUIRE(n_limit > 100);
  int n = 0;
  auto run = [&](int steps) {
    for (int s = 0; s < steps; ++s) e.step_serial(++n);
  };
  // Below the limit: elastic.
  run(n_limit / 2);
  CHECK(c.fn[0] == Approx(fn).epsilon(1e-12));
  CHECK(c.mr[0] == Approx(kr * w0 * n * mp.dt).epsilon(1e-9));
  CHECK(c.history[bdem::ContactStore::kRoll][0] == Approx(-w0 * n * mp.dt).epsilon(1e-9));
  // The couple: -M on disk 1, +M on disk 2, on top of the shear force's torques F_s r.
  CHECK(e.particles.tq[1] == Approx(c.fs[0] * kR + c.mr[0]).epsilon(1e-12));
  CHECK(e.particles.tq[0] == Approx(c.fs[0] * kR - c.mr[0]).epsilon(1e-12));
  // Beyond it: the moment holds the limit exactly, theta_r is -M/k_r.
  run(n_limit);
  CHECK(c.mr[0] == Approx(limit).epsilon(1e-12));
  CHECK(c.history[bdem::ContactStore::kRoll][0] == Approx(-limit / kr).epsilon(1e-12));
  // Turned back: it unloads along the spring, limit - k_r w0 t, and reaches the opposite limit.
  e.particles.w[0] = -w0;
  const int back = n_limit / 4;
  run(back);
  CHECK(c.mr[0] == Approx(limit - kr * w0 * back * mp.dt).epsilon(1e-9));
  run(3 * n_limit);
  CHECK(c.mr[0] == Approx(-limit).epsilon(1e-12));
  // Opened: no moment, and the spring forgets its rotation.
  e.particles.x[1] = 2.0 * kR + 1e-6;
  e.compute_forces(mp.dt, ++n);
  CHECK(c.mr[0] == 0.0);
  CHECK(c.history[bdem::ContactStore::kRoll][0] == 0.0);
}

TEST_CASE("a disk rolling on a rough floor is braked by the limit moment to a stop at 3 v0^2 r / (4 mu_r g R_r)",
          "[physics][rolling]") {
  const double mu_r = 0.1, g = 9.81, v0 = 0.2, R = 500.0;
  bdem::Engine e;
  bdem::ModelParams mp = params(mu_r, 1.0);
  mp.gy = -g;
  // Dashpots: no bounce on the normal spring, no ringing of the shear spring (the rolling
  // moment's onset would set it ringing at 2e-4 m/s).
  mp.damping.normal_ratio = 0.3;
  mp.damping.shear_ratio = 0.3;
  mp.dt = 0.05 * 2.0 * std::sqrt(mass() / kKn);
  e.configure(mp);
  // The floor: a fixed disk of radius 500 m (R_r = r R / (r + R), within 1e-5 of r; the slope
  // of its curvature adds (2/3) g x / R, 0.04 % of the braking at the stop); the disk on
  // it at its static overlap, rolling to +x (omega r = -v).
  const double delta = mass() * g / kKn;
  e.particles.add_owned(1, 0.0, -R, R, mass(R), bdem::Motion::Prescribed);
  e.particles.add_owned(2, 0.0, kR - delta, kR, mass(), bdem::Motion::Free, v0, 0.0, -v0 / kR);
  e.rebuild();
  e.compute_forces(0.0, 0);
  const double rr = kR * R / (kR + R);
  const double a = 2.0 / 3.0 * mu_r * g * rr / kR;  // the deceleration while it rolls
  const double t_stop = v0 / a, x_stop = 0.5 * v0 * v0 / a;
  const int steps = static_cast<int>(t_stop / mp.dt);
  auto& p = e.particles;
  int n = 0;
  // The deceleration from the speeds at a quarter and three quarters of the way (the first
  // fraction of a millisecond, while the contact's shear spring takes up the braking force, is
  // left out), and the disk keeps rolling (omega r = -v).
  for (; n < steps / 4; ++n) e.step_serial(n + 1);
  const double v1 = p.vx[1], t1 = n * mp.dt;
  for (; n < 3 * steps / 4; ++n) e.step_serial(n + 1);
  const double v2 = p.vx[1], t2 = n * mp.dt;
  CHECK((v1 - v2) / (t2 - t1) == Approx(a).epsilon(2e-3));
  CHECK(-p.w[1] * kR == Approx(p.vx[1]).epsilon(2e-3));
  CHECK(e.contacts.mr[0] == Approx(mu_r * rr * e.contacts.fn[0]).epsilon(1e-12));
  // Past the stop: at rest where the closed form puts it; the moment's work mu_r R_r m g x / r is
  // the kinetic energy (3/4) m v0^2 the disk had.
  double x_max = p.x[1];
  for (; n < steps + steps / 2; ++n) {
    e.step_serial(n + 1);
    x_max = std::max(x_max, p.x[1]);
  }
  CHECK(std::fabs(p.vx[1]) < 1e-3 * v0);
  CHECK(x_max == Approx(x_stop).epsilon(5e-3));
  CHECK(mu_r * rr * mass() * g * x_max / kR == Approx(0.75 * mass() * v0 * v0).epsilon(5e-3));
}

TEST_CASE("without rolling resistance the pair table keeps no rolling history and no moments", "[physics][rolling]") {
  bdem::Engine e;
  bdem::ModelParams mp = params(0.0, 1.0);
  mp.dt = 1e-6;
  e.configure(mp);
  e.particles.add_owned(1, 0.0, 0.0, kR, mass(), bdem::Motion::Prescribed, 0.0, 0.0, 1.0);
  e.particles.add_owned(2, 2.0 * kR - 1e-5, 0.0, kR, mass(), bdem::Motion::Prescribed);
  e.rebuild();
  for (int n = 1; n <= 10; ++n) e.step_serial(n);
  CHECK(e.contacts.history_width() == 1);
  CHECK(e.contacts.history[bdem::ContactStore::kRoll].empty());
  CHECK(e.contacts.mr.empty());
  // Turned on mid-run (a stage that sets rolling_friction): the column starts at 0 and grows.
  mp.material.mu_roll = 0.1;
  e.configure(mp);
  REQUIRE(e.contacts.history[bdem::ContactStore::kRoll].size() == 1);
  CHECK(e.contacts.history[bdem::ContactStore::kRoll][0] == 0.0);
  REQUIRE(e.contacts.mr.size() == 1);
  e.step_serial(11);
  CHECK(e.contacts.history[bdem::ContactStore::kRoll][0] == Approx(-1e-6).epsilon(1e-9));
  CHECK(e.contacts.mr[0] > 0.0);
}

TEST_CASE("the network bound and the critical step count the rolling spring", "[physics][rolling]") {
  // Two equal free disks in contact turning against each other (omega_1 = -omega_2): the shear
  // spring does not stretch, so the mode is the rolling spring's alone, omega^2 = k_r (2/I) =
  // beta_r k_s / m. With beta_r = 40 it is the network's highest.
  const double beta_r = 40.0;
  bdem::Engine e;
  bdem::ModelParams mp = params(0.1, beta_r);
  mp.dt = 1e-7;
  e.configure(mp);
  e.particles.add_owned(1, 0.0, 0.0, kR, mass(), bdem::Motion::Free);
  e.particles.add_owned(2, 2.0 * kR - 1e-6, 0.0, kR, mass(), bdem::Motion::Free);
  e.rebuild();
  e.compute_forces(0.0, 0);
  const double w2 = beta_r * kKs / mass();
  CHECK(e.network_bound().omega2 >= w2);
  CHECK(e.network_bound().omega2 < 4.0 * w2);
  // The critical step of the rolling mode, for this pair and for a disk on a fixed one (twice the
  // frequency squared), stays below the mode's 2 / omega.
  const bdem::CriticalStep c = bdem::critical_step(mass(), kKn, kKs, 0.0, 0.0, 0.0, 0.0, beta_r);
  CHECK(c.dt <= 2.0 / std::sqrt(w2));
  CHECK(c.dt <= 2.0 / std::sqrt(2.0 * w2) * (1 + 1e-12));
}
