#pragma once
/// \file servo.hpp
/// Stress control of a box of four walls: each pair of facing walls (left and right, bottom and
/// top) is moved symmetrically about its centre, so that the pair's mean normal stress meets a
/// target while the centre stays where it is.
///
/// Moving the two walls of a pair together keeps the specimen from translating as a whole: a
/// specimen that drifts sideways presses harder on one wall and less on the other, and the pair
/// does not follow it, so the walls' reactions push it back and the local damping (measured
/// about the same fixed centre, DampingFrame) removes the motion. Servoing each wall on its own
/// lets both walls follow such a drift, which then goes undamped (docs/model.md, "Stress
/// control").
///
/// The walls move with their contacts, at the mean speed of the disks touching them along the
/// normals (for a pair, the mean over both walls: a specimen that translates as a whole moves
/// the two walls' contacts by opposite amounts, which cancel), plus a proportional correction and
/// a slow integral term. For the correction the pair is modelled as the walls' contacts acting as
/// springs of stiffness k_w each, and, with a normal dashpot, as dashpots of coefficient
/// c = 2 beta sqrt(k_w m) each: moving both walls inward at w_{n+1} relative to their contacts
/// raises the pair's mean force by K w_{n+1} dt + C (w_{n+1} - w_n), with K and C the means of the
/// two walls' sums. Choosing
///   w_{n+1} = (alpha (F* - F_n) + C w_n) / (K dt + C)
/// makes the force error shrink by (1 - alpha) a step whatever C is (without the C terms the
/// dashpot's response C w_{n+1} adds to the spring's and the loop diverges once alpha C / (K dt)
/// exceeds about 1). The integral term (time constant kIntegralSteps steps) removes a steady bias.
/// Following the contacts is what lets the walls keep the stress while the specimen dilates or
/// bonds fail: on the default scene's shear at I = 1e-3 it took the side walls' rms stress error
/// from 2.5 % to 0.06 % and the largest from 12 % to 3 % (benchmarks/RESULTS.md, "Strengths that
/// do not depend on the numerics").
#include <cstdint>
#include <string>

namespace bdem {

class StateArchive;

/// What the servo reads of one wall (reduced over ranks: the same on every rank).
struct ServoWallReading {
  double sigma = 0;           ///< normal stress on the wall, Pa (> 0 compression)
  std::int64_t contacts = 0;  ///< disks touching it
  double kn = 0;              ///< the wall's contact stiffness, N/m
  double dashpot = 0;         ///< sum of its contacts' normal dashpot coefficients, N s/m
  double gap = 0;             ///< smallest gap to a disk, m (+infinity: none within reach)
  double contact_speed = 0;   ///< mean speed of its contacts along its inward normal, m/s
};

/// State of the controller of one pair of walls (part of a checkpoint).
struct ServoPair {
  double integral = 0;      ///< integral term, m/s
  double proportional = 0;  ///< the last speed applied relative to the contacts, less the integral, m/s

  /// Time constant of the integral term, steps.
  static constexpr double kIntegralSteps = 500.0;

  /// The speed at which both walls move along their inward normals this step, m/s (> 0: the pair
  /// closes), and the controller's state updated.
  /// \param a, b the two walls of the pair
  /// A single wall is controlled as the pair (a, a).
  /// \param target the pair's target mean stress, Pa
  /// \param length the walls' length, m, and \param thickness the disks', m (force = sigma length thickness)
  /// \param gain alpha, 0 < alpha <= 1
  /// \param vmax cap of the speed, m/s
  /// \param dt time step, s
  double speed(const ServoWallReading& a, const ServoWallReading& b, double target, double length, double thickness,
               double gain, double vmax, double dt);

  void reset() { integral = proportional = 0; }
  /// Saves or restores the state, named PREFIX + field (drivers/run_state.hpp).
  void archive(StateArchive& a, const std::string& prefix);
};

}  // namespace bdem
