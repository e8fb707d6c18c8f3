// The stress servo (drivers/servo.hpp) against its closed form: walls pressing on springs and
// dashpots held still, the force error shrinks by (1 - alpha) a step, with or without dashpots.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "drivers/servo.hpp"

using bdem::ServoPair;
using bdem::ServoWallReading;

namespace {

/// A wall pressing on `n` disks held still, each a spring k and a dashpot c in parallel: after a
/// step at speed u (along the inward normal) the overlap has grown by u dt and the force is
/// n (k overlap + c u). Runs `steps` steps of the servo from overlap 0.
struct Loop {
  double first_ratio = 0;  ///< e_1 / e_0, the force errors after and before the first step
  double worst = 0;        ///< largest |e_s| / |e_0| after the first step
  double last = 0;         ///< |e| / F* at the end
};
Loop run(double alpha, double k, double c, int n, double target, double len, double t, double dt, int steps) {
  ServoPair pair;
  double overlap = 0, u = 0;
  auto force = [&] { return n * (k * overlap + c * u); };
  const double f_target = target * len * t;
  const double e0 = f_target - force();
  Loop out;
  for (int s = 0; s < steps; ++s) {
    const ServoWallReading w{force() / (len * t), n, k, n * c, 0.0};
    u = pair.speed(w, w, target, len, t, alpha, 1e9, dt);
    overlap += u * dt;
    const double e = f_target - force();
    if (s == 0) out.first_ratio = e / e0;
    out.worst = std::max(out.worst, std::fabs(e / e0));
    out.last = std::fabs(e) / f_target;
  }
  return out;
}

}  // namespace

TEST_CASE("the servo's force error shrinks by (1 - alpha) a step on springs, and on springs with dashpots", "[servo]") {
  const double k = 4.2e9, dt = 1.5e-6, target = 1e5, len = 0.3, t = 1.0;
  const int n = 40;
  // c = 2 beta sqrt(k m) for a 0.1 kg disk: beta = 0.1 gives c / (k dt) of about 0.65, beta = 1
  // about 6.5; alpha c / (k dt) beyond about 1 made the servo of springs alone diverge.
  for (const double beta : {0.0, 0.1, 0.3, 1.0})
    for (const double alpha : {0.3, 0.8, 1.0}) {
      const double c = 2.0 * beta * std::sqrt(k * 0.1);
      const Loop l = run(alpha, k, c, n, target, len, t, dt, 20000);
      const double cr = c / (k * dt);
      CAPTURE(beta, alpha, cr, l.first_ratio, l.worst, l.last);
      // The first step: the proportional term takes alpha of the error away, the integral term's
      // first increment (1/500 of alpha e_0 / (K dt), which moves the dashpots as well) a little more.
      CHECK(l.first_ratio == Approx(1.0 - alpha - alpha * (1.0 + cr) / 500.0).margin(1e-9));
      // Then the slow integral term settles (time constant 500 steps) without the error ever
      // growing back to where it started.
      CHECK(l.worst < 1.0);
      CHECK(l.last < 1e-6);
    }
}

TEST_CASE("without the dashpot term the same loop diverges (the term is what keeps it stable)", "[servo]") {
  // The loop with the controller told there is no dashpot (C = 0) while the walls' contacts have
  // one: the shape of the servo before it accounted for dashpots.
  const double k = 4.2e9, dt = 1.5e-6, target = 1e5, len = 0.3, t = 1.0, alpha = 0.8;
  const int n = 40;
  const double c = 2.0 * 0.3 * std::sqrt(k * 0.1);  // alpha c / (k dt) about 1.6
  ServoPair pair;
  double overlap = 0, u = 0, error = 0;
  for (int s = 0; s < 200; ++s) {
    const double sigma = n * (k * overlap + c * u) / (len * t);
    const ServoWallReading blind{sigma, n, k, 0.0, 0.0};
    u = pair.speed(blind, blind, target, len, t, alpha, 1e9, dt);
    overlap += u * dt;
    error = std::fabs(target - n * (k * overlap + c * u) / (len * t)) / target;
  }
  CHECK(error > 1.0);
}

TEST_CASE("a pair of walls is steered by its mean stress and stiffness; one wall is the pair (a, a)", "[servo]") {
  const double dt = 1e-6, len = 0.2, t = 1.0, target = 5e4;
  const ServoWallReading a{4e4, 10, 1e9, 0.0, 0.0}, b{8e4, 30, 1e9, 0.0, 0.0};
  ServoPair pair, one;
  const double u = pair.speed(a, b, target, len, t, 0.5, 1e9, dt);
  // Mean stress 6e4, mean stiffness 20 k: u = alpha (target - 6e4) L t / (20 k dt), plus the
  // integral's first increment (1/500 of it).
  const double p = 0.5 * (target - 6e4) * len * t / (20 * 1e9 * dt);
  CHECK(u == Approx(p * (1.0 + 1.0 / 500.0)).epsilon(1e-12));
  const double ua = one.speed(a, a, target, len, t, 0.5, 1e9, dt);
  const double pa = 0.5 * (target - 4e4) * len * t / (10 * 1e9 * dt);
  CHECK(ua == Approx(pa * (1.0 + 1.0 / 500.0)).epsilon(1e-12));
  // No contact: half the smaller gap a step plus the arrival speed of one contact.
  ServoPair apart;
  const ServoWallReading g1{0, 0, 1e9, 0, 2e-4}, g2{0, 0, 1e9, 0, 1e-4};
  CHECK(apart.speed(g1, g2, target, len, t, 0.5, 1e9, dt) ==
        Approx(0.5 * 1e-4 / dt + 0.5 * target * len * t / (1e9 * dt)).epsilon(1e-12));
  const ServoWallReading far{0, 0, 1e9, 0, std::numeric_limits<double>::infinity()};
  CHECK(apart.speed(far, far, target, len, t, 0.5, 3.0, dt) == 3.0);  // nothing in reach: the cap
  // The walls follow their contacts: at the target the speed is the mean of the contacts' speeds
  // along the normals, and a specimen moving sideways as a whole (+v at one wall, -v at the
  // other) moves a pair not at all.
  ServoPair follow, rigid;
  const ServoWallReading s1{target, 10, 1e9, 0.0, 0.0, 0.01}, s2{target, 10, 1e9, 0.0, 0.0, 0.03};
  CHECK(follow.speed(s1, s2, target, len, t, 0.5, 1e9, dt) == Approx(0.02).epsilon(1e-12));
  const ServoWallReading m1{target, 10, 1e9, 0.0, 0.0, 0.05}, m2{target, 10, 1e9, 0.0, 0.0, -0.05};
  CHECK(rigid.speed(m1, m2, target, len, t, 0.5, 1e9, dt) == 0.0);
}
