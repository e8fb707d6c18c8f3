#include "drivers/servo.hpp"

#include <algorithm>
#include <cmath>

namespace bdem {

double ServoPair::speed(const ServoWallReading& a, const ServoWallReading& b, double target, double length,
                        double thickness, double gain, double vmax, double dt) {
  const double stiffness = 0.5 * (static_cast<double>(a.contacts) * a.kn + static_cast<double>(b.contacts) * b.kn);
  // The walls move with their contacts (the mean of the two walls' contacts' speeds along the
  // normals: zero for a pair whose specimen translates as a whole), plus the correction.
  const double follow = 0.5 * (a.contact_speed + b.contact_speed);
  double u;
  if (stiffness > 0) {
    const double error = gain * (target - 0.5 * (a.sigma + b.sigma)) * length * thickness;  // N
    const double dashpot = 0.5 * (a.dashpot + b.dashpot);
    // The proportional term and the integral's increment as without a dashpot (dashpot = 0
    // gives error / (stiffness dt) for both).
    const double pterm = error / (stiffness * dt);
    const double p = dashpot > 0 ? (error + dashpot * proportional) / (stiffness * dt + dashpot) : pterm;
    integral = std::clamp(integral + pterm / kIntegralSteps, -vmax, vmax);
    u = follow + p + integral;
  } else {
    // No contact: close half the smaller gap a step, and arrive at the speed of a wall with one
    // contact, so that the first touch of a stiff wall overshoots the target force by at most the
    // gain. No integral builds up while the walls travel.
    integral = 0.0;
    const double kn = std::max(a.kn, b.kn);
    const double arrive = gain * target * length * thickness / (kn * dt);
    const double gap = std::min(a.gap, b.gap);
    u = std::isfinite(gap) ? 0.5 * std::max(gap, 0.0) / dt + arrive : vmax;
  }
  u = std::clamp(u, -vmax, vmax);
  // The part of the speed applied that moves the walls relative to their contacts, for the
  // dashpot term of the next step.
  proportional = u - follow - integral;
  return u;
}

}  // namespace bdem
