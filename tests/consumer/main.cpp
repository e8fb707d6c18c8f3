// Uses bdem's core from an installed package (tests/test_install.sh), and checks two closed forms
// of the linear contact (docs/physics.md §3): two disks pressed together by u push each other
// apart with F = k_n u, equal and opposite; two equal disks colliding head-on without damping
// exchange their velocities after a contact of pi sqrt(m_eff / k_n), m_eff = m / 2.
// Exit code 0 when both hold, 1 with a line per failed check.
#include <cmath>
#include <cstdio>

#include "core/engine.hpp"
#include "core/timestep.hpp"

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kR = 0.004, kRho = 2650.0, kKn = 2.1e8, kKs = 6e7;

int failures = 0;

void check(bool ok, const char* what, double got, double want) {
  std::printf("%s %s: %.17g (expected %.17g)\n", ok ? "ok  " : "FAIL", what, got, want);
  if (!ok) ++failures;
}

double mass() { return kRho * kPi * kR * kR * 1.0; }

/// An engine with two free disks of radius kR on the x axis, at x = 0 and x = x2.
bdem::Engine two_disks(double x2, double v, double dt) {
  bdem::ModelParams m;
  m.material.kn = kKn;
  m.material.ks = kKs;
  m.dt = dt;
  m.skin = 0.2 * kR;
  bdem::Engine e;
  e.configure(m);
  e.particles.add_owned(1, 0.0, 0.0, kR, mass(), bdem::Motion::Free, v, 0.0);
  e.particles.add_owned(2, x2, 0.0, kR, mass(), bdem::Motion::Free, -v, 0.0);
  e.rebuild();
  e.compute_forces(0.0, 0);
  return e;
}

}  // namespace

int main() {
  // Static: an overlap of u = 1e-5 m (0.125 % of the radius).
  {
    const double u = 1e-5;
    bdem::Engine e = two_disks(2.0 * kR - u, 0.0, 1e-7);
    const auto& p = e.particles;
    const double f = kKn * u;
    check(std::fabs(p.fx[0] + f) <= 1e-9 * f, "force on disk 1 along x, -k_n u", p.fx[0], -f);
    check(p.fx[1] == -p.fx[0], "force on disk 2, the opposite of disk 1's", p.fx[1], -p.fx[0]);
    check(p.fy[0] == 0.0 && p.fy[1] == 0.0, "no force across the line of centres", p.fy[0], 0.0);
    check(p.tq[0] == 0.0 && p.tq[1] == 0.0, "no torque", p.tq[0], 0.0);
  }
  // Dynamic: approach at 0.1 m/s each from a gap of 1e-5 m, dt a hundredth of the critical step.
  {
    const double v0 = 0.1;
    const double dt = 0.01 * bdem::critical_step(mass(), kKn, kKs, 0.0).dt;
    bdem::Engine e = two_disks(2.0 * kR + 1e-5, v0, dt);
    const auto& p = e.particles;
    long touching = 0;
    bool separated = false;
    for (std::int64_t step = 1; step <= 100000 && !separated; ++step) {
      e.step_serial(step);
      if (p.fx[1] != 0.0) ++touching;
      separated = touching > 0 && p.fx[1] == 0.0;
    }
    const double tc = kPi * std::sqrt(0.5 * mass() / kKn);
    check(separated, "the disks separate", separated ? 1.0 : 0.0, 1.0);
    check(std::fabs(touching * dt - tc) <= 0.01 * tc, "contact duration pi sqrt(m_eff/k_n), s", touching * dt, tc);
    check(std::fabs(p.vx[0] + v0) <= 1e-4 * v0, "velocity of disk 1 after, m/s", p.vx[0], -v0);
    check(std::fabs(p.vx[1] - v0) <= 1e-4 * v0, "velocity of disk 2 after, m/s", p.vx[1], v0);
  }
  return failures == 0 ? 0 : 1;
}
