// Frictional walls (core/laws/wall.hpp) against the closed forms of a rigid disk (I = m r^2/2)
// on a rough plane: a disk launched sliding ends rolling at 2/3 of its speed; on an incline it
// rolls at (2/3) g sin(theta) while tan(theta) <= 3 mu and slides at g (sin - mu cos) beyond;
// without rotation it sticks while tan(theta) <= mu. Then the bookkeeping of the wall slots and
// the wall's reaction at rest, and a frictionless wall that stays what it was.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "core/engine.hpp"
#include "core/errors.hpp"
#include "core/measures.hpp"
#include "core/timestep.hpp"
#include "support.hpp"

using bdem::testing::kPi;

namespace {

constexpr double kR = 0.005;            // m
constexpr double kDensity = 2650.0;     // kg/m^3
constexpr double kThickness = 1.0;      // m
constexpr double kKn = 1e7, kKs = 5e6;  // N/m
constexpr double kG = 9.81;             // m/s^2

double mass() { return kDensity * kPi * kR * kR * kThickness; }

/// One disk and one frictional wall through the origin whose normal makes `theta` (rad) with the
/// vertical, n = (-sin theta, cos theta), under gravity (0, -g); the disk rests on the wall at
/// its static overlap, at distance `along` down the slope, moving at speed v0 along it (down the
/// slope for v0 > 0) with spin w0.
bdem::Engine incline(double theta, double mu, bool rotation, double v0 = 0.0, double w0 = 0.0) {
  bdem::Engine e;
  bdem::ModelParams mp;
  mp.material.kn = kKn;
  mp.material.ks = kKs;
  mp.material.mu = mu;
  mp.rotation = rotation;
  mp.gy = -kG;
  mp.skin = 0.2 * kR;
  mp.dt = 0.05 * 2.0 / std::sqrt(3.0 * kKs / mass());
  e.configure(mp);
  const double nx = -std::sin(theta), ny = std::cos(theta);
  // Down the slope: s = (-n_y, n_x) = (-cos theta, -sin theta) points down it for theta > 0.
  const double sx = -ny, sy = nx;
  const double overlap = mass() * kG * std::cos(theta) / kKn;
  const double d = kR - overlap;
  e.particles.add_owned(1, d * nx, d * ny, kR, mass(), bdem::Motion::Free, v0 * sx, v0 * sy, w0);
  bdem::Wall w = bdem::plane_wall("slope", 0.0, 0.0, nx, ny, 0.0, 0.0, kKn);
  w.ks = kKs;
  w.mu = mu;
  e.walls.push_back(w);
  e.rebuild();
  e.compute_forces(0.0, 0);
  return e;
}

/// Runs `steps` steps (the disk keeps touching the wall, so no neighbour list is needed but the
/// wall's candidates, which the engine rebuilds when the disk has moved far enough).
void run(bdem::Engine& e, int steps) {
  for (int n = 1; n <= steps; ++n) e.step_serial(n);
}

/// Distance travelled down the slope of `theta` from the start (the disk's centre).
double down_slope(const bdem::Engine& e, double theta) {
  const double sx = -std::cos(theta), sy = -std::sin(theta);
  const double nx = -std::sin(theta), ny = std::cos(theta);
  const double d = kR - mass() * kG * std::cos(theta) / kKn;
  return (e.particles.x[0] - d * nx) * sx + (e.particles.y[0] - d * ny) * sy;
}

}  // namespace

TEST_CASE("a disk launched sliding on a rough floor ends rolling at 2/3 of its speed", "[physics][wall]") {
  const double mu = 0.3, v0 = 0.5;
  // Along the floor (theta = 0) s = (-1, 0): a disk moving +x has v0 < 0 in the slope's sense.
  bdem::Engine e = incline(0.0, mu, true, -v0);
  const double dt = e.model.dt;
  // Sliding lasts t* = v0 / (3 mu g) (v0 - mu g t = 2/3 v0 with omega r = mu g t * 2).
  const double t_roll = v0 / (3.0 * mu * kG);
  const int slide_steps = static_cast<int>(t_roll / dt);
  // Halfway through the slide: v = v0 - mu g t, omega = -2 mu g t / r.
  run(e, slide_steps / 2);
  const double t_half = (slide_steps / 2) * dt;
  CHECK(e.particles.vx[0] == Approx(v0 - mu * kG * t_half).epsilon(1e-3));
  CHECK(e.particles.w[0] * kR == Approx(-2.0 * mu * kG * t_half).epsilon(1e-3));
  // Well after t*: rolling, v = -omega r = 2/3 v0, the distance that of the closed form.
  const int total = 3 * slide_steps;
  run(e, total - slide_steps / 2);
  const double t = total * dt;
  const double vf = 2.0 * v0 / 3.0;
  CHECK(e.particles.vx[0] == Approx(vf).epsilon(2e-3));
  CHECK(-e.particles.w[0] * kR == Approx(vf).epsilon(2e-3));
  const double x_closed = v0 * t_roll - 0.5 * mu * kG * t_roll * t_roll + vf * (t - t_roll);
  CHECK(-down_slope(e, 0.0) == Approx(x_closed).epsilon(2e-3));
  // The energy lost is the work of friction while sliding: mu m g times the slip distance,
  // slip speed v + omega r falling from v0 to 0 at 3 mu g: v0^2 / (6 mu g).
  const double ke0 = 0.5 * mass() * v0 * v0;
  const double ke = 0.5 * mass() * e.particles.vx[0] * e.particles.vx[0] +
                    0.25 * mass() * kR * kR * e.particles.w[0] * e.particles.w[0];
  CHECK(ke0 - ke == Approx(mu * mass() * kG * v0 * v0 / (6.0 * mu * kG)).epsilon(1e-2));
}

TEST_CASE("without rotation a disk sliding on a rough floor stops at v0^2 / (2 mu g)", "[physics][wall]") {
  const double mu = 0.3, v0 = 0.5;
  bdem::Engine e = incline(0.0, mu, false, -v0);
  const double t_stop = v0 / (mu * kG);
  run(e, static_cast<int>(2.0 * t_stop / e.model.dt));
  CHECK(std::fabs(e.particles.vx[0]) < 1e-3 * v0);
  CHECK(-down_slope(e, 0.0) == Approx(v0 * v0 / (2.0 * mu * kG)).epsilon(2e-3));
  CHECK(e.particles.w[0] == 0.0);
}

TEST_CASE("a disk on a rough incline rolls or slides at the angle the theory gives", "[physics][wall]") {
  const double mu = 0.2;
  struct Case {
    double theta_deg;
    bool rotation;
    double accel;  // down the slope, m/s^2
    const char* what;
  };
  const double deg = kPi / 180.0;
  auto roll = [&](double th) { return 2.0 / 3.0 * kG * std::sin(th * deg); };
  auto slide = [&](double th) { return kG * (std::sin(th * deg) - mu * std::cos(th * deg)); };
  // 3 mu = 0.6 = tan(31.0 deg); mu = tan(11.3 deg).
  const Case cases[] = {{20.0, true, roll(20.0), "rolls (tan 20 < 3 mu)"},
                        {29.0, true, roll(29.0), "rolls (tan 29 < 3 mu)"},
                        {33.0, true, slide(33.0), "slides (tan 33 > 3 mu)"},
                        {45.0, true, slide(45.0), "slides (tan 45 > 3 mu)"},
                        {10.0, false, 0.0, "sticks without rotation (tan 10 < mu)"},
                        {20.0, false, slide(20.0), "slides without rotation (tan 20 > mu)"}};
  for (const Case& c : cases) {
    INFO(c.what);
    const double th = c.theta_deg * deg;
    bdem::Engine e = incline(th, mu, c.rotation);
    // The distance down the slope at three equal intervals: its second difference is the
    // acceleration, whatever the first fraction of a millisecond did while the shear spring
    // took up the load (the disk starts on an unloaded spring).
    const int steps = static_cast<int>(0.02 / e.model.dt);
    double s[3];
    for (double& si : s) {
      run(e, steps);
      si = down_slope(e, th);
    }
    const double dt = steps * e.model.dt;
    const double a = (s[2] - 2.0 * s[1] + s[0]) / (dt * dt);
    const double t = 3 * dt;
    const double v = -(e.particles.vx[0] * std::cos(th) + e.particles.vy[0] * std::sin(th));
    if (c.accel == 0.0) {
      // It comes to rest within a micrometre (a slide would take it 1.5 mm in the time).
      CHECK(std::fabs(s[2]) < 1e-6);
      CHECK(std::fabs(v) < 1e-4);
      continue;
    }
    CHECK(a == Approx(c.accel).epsilon(2e-3));
    // Rolling down the slope along s turns the disk counter-clockwise, omega r = v; sliding, its
    // spin grows at 2 mu g cos(theta) / r.
    if (!c.rotation) {
      CHECK(e.particles.w[0] == 0.0);
    } else if (c.accel == roll(c.theta_deg)) {
      CHECK(e.particles.w[0] * kR == Approx(v).epsilon(2e-3));
    } else {
      CHECK(e.particles.w[0] * kR == Approx(2.0 * mu * kG * std::cos(th) * t).epsilon(5e-3));
    }
  }
}

TEST_CASE("a disk at rest on a rough incline: the wall carries its weight, the stress its moment", "[physics][wall]") {
  const double mu = 0.5, th = 15.0 * kPi / 180.0;
  bdem::Engine e = incline(th, mu, false);
  // Local damping brings it to rest on its springs.
  e.model.damping.local_alpha = 0.7;
  run(e, 20000);
  const bdem::Wall& w = e.walls[0];
  // The force on the wall is the disk's weight, (0, -m g), normal and shear parts together.
  CHECK(w.force_x.value() == Approx(0.0).margin(1e-6 * mass() * kG));
  CHECK(w.force_y.value() == Approx(-mass() * kG).epsilon(1e-6));
  // The shear spring holds m g sin(theta): u_s = m g sin / k_s, in the disk's slot for wall 0.
  const double* us = e.particles.wall_slip(0, 0);
  REQUIRE(us != nullptr);
  CHECK(std::fabs(*us) == Approx(mass() * kG * std::sin(th) / kKs).epsilon(1e-4));
  // Love-Weber: the contact force (the wall's on the disk, (0, m g)) times the branch from the
  // contact point to the centre, d n: sigma_yy A = m g d cos, sigma_yx A = -m g d sin.
  const auto s = bdem::love_weber_sums(e);
  const double d = kR - mass() * kG * std::cos(th) / kKn;
  CHECK(s[3].value() == Approx(mass() * kG * d * std::cos(th)).epsilon(1e-5));
  CHECK(s[2].value() == Approx(-mass() * kG * d * std::sin(th)).epsilon(1e-5));
  CHECK(s[0].value() == Approx(0.0).margin(1e-9));
}

TEST_CASE("wall slots: one per frictional wall touched, freed when the contact opens", "[physics][wall]") {
  bdem::Engine e;
  bdem::ModelParams mp;
  mp.material.kn = kKn;
  mp.material.ks = kKs;
  mp.skin = 0.2 * kR;
  mp.dt = 1e-6;
  e.configure(mp);
  // A corner of a floor and a left wall (both frictional) and a frictionless right wall.
  auto add = [&](const char* name, double px, double nx, double ny, double mu) {
    bdem::Wall w = bdem::plane_wall(name, px, 0.0, nx, ny, 0.0, 0.0, kKn);
    w.ks = kKs;
    w.mu = mu;
    e.walls.push_back(w);
  };
  add("floor", 0.0, 0.0, 1.0, 0.3);
  add("left", 0.0, 1.0, 0.0, 0.3);
  add("right", 2.0 * kR - 1e-5, -1.0, 0.0, 0.0);
  // Disk 1 in the corner overlapping all three (the right wall frictionless), moving up.
  e.particles.add_owned(1, kR - 1e-5, kR - 1e-5, kR, mass(), bdem::Motion::Free, 0.0, 0.2);
  e.rebuild();
  e.compute_forces(e.model.dt, 1);
  auto& p = e.particles;
  CHECK(p.wall_slip(0, 0) != nullptr);
  CHECK(p.wall_slip(0, 1) != nullptr);
  CHECK(p.wall_slip(0, 2) == nullptr);  // frictionless: no slot
  CHECK(p.wall_a[0] != p.wall_b[0]);
  // Leaving the floor: its slot is freed, the left wall's kept.
  p.y[0] = 3.0 * kR;
  e.compute_forces(e.model.dt, 2);
  CHECK(p.wall_slip(0, 0) == nullptr);
  CHECK(p.wall_slip(0, 1) != nullptr);
  // A third frictional wall touched at once is refused, naming the disk.
  add("ceiling", 0.0, 0.0, -1.0, 0.3);
  e.walls.back().py = 2.0 * kR - 3e-5;
  p.y[0] = kR - 1e-5;
  e.rebuild();
  try {
    e.compute_forces(e.model.dt, 3);
    FAIL("three frictional walls at once were accepted");
  } catch (const bdem::InstabilityError& err) {
    CHECK(std::string(err.what()).find("disk 1 touches frictional wall") != std::string::npos);
  }
}

TEST_CASE("a frictionless wall neither holds a slot nor turns a disk", "[physics][wall]") {
  bdem::Engine e = incline(20.0 * kPi / 180.0, 0.0, true);
  e.walls[0].mu = 0.0;
  run(e, 2000);
  CHECK(e.particles.w[0] == 0.0);
  CHECK(e.particles.wall_a[0] == 0);
  CHECK(e.particles.wall_b[0] == 0);
  // It slides at g sin(theta), as on a smooth slope.
  const double th = 20.0 * kPi / 180.0, t = 2000 * e.model.dt;
  CHECK(2.0 * down_slope(e, th) / (t * t) == Approx(kG * std::sin(th)).epsilon(5e-3));
}

TEST_CASE("the network bound and the critical step count a frictional wall's shear spring", "[physics][wall]") {
  // A disk on a rough floor: its stiffest mode is the shear spring on translation and spin,
  // omega^2 = k_s (1/m + r^2/I) = 3 k_s/m, above the normal one (k_n/m) here.
  bdem::Engine e = incline(0.0, 0.3, true);
  const double w2 = 3.0 * kKs / mass();
  REQUIRE(w2 > kKn / mass());
  CHECK(e.network_bound().omega2 >= w2);
  CHECK(e.network_bound().omega2 < 4.0 * w2);
  const bdem::CriticalStep c = bdem::critical_step(mass(), 0.0, 0.0, kKn, 0.0, 0.0, kKs);
  CHECK(c.dt == Approx(2.0 / std::sqrt(w2)));
}
