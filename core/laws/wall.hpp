#pragma once
/// \file wall.hpp
/// The wall law: a rigid, frictionless wall pushes an overlapping disk along its normal with a
/// linear spring k_n (the wall's), plus the scene's normal dashpot. Used by the force
/// evaluation, the stress measures (the spring alone) and the network bound (the stiffness).
#include <cmath>

#include "core/params.hpp"
#include "core/walls.hpp"

namespace bdem {

/// Force of a wall on one disk, along the wall's normal n (into the particles).
struct WallForce {
  double f = 0.0;       ///< along the wall's normal, N (> 0 pushes the disk away from the wall)
  double c = 0.0;       ///< dashpot coefficient c = 2 beta sqrt(k_n m), N s/m
  bool damped = false;  ///< whether the dashpot acts (a normal dashpot, on a free disk)
};

/// The law of one wall: F = k_n u + c u' on a disk of overlap u = r - (x - p)·n > 0 (m) and
/// closing rate u' (m/s), c = 2 beta sqrt(k_n m) with beta the scene's normal damping ratio; the
/// dashpot acts only on a free disk, and with clip_normal the total force is never negative
/// (the wall never pulls). F > 0 pushes the disk along n, away from the wall.
struct WallLaw {
  double kn = 0.0;          ///< N/m
  double sq_kn = 0.0;       ///< sqrt(kn)
  double two_beta = 0.0;    ///< twice the critical-damping ratio of the normal dashpot
  bool clip_normal = true;  ///< with a dashpot, the force never pulls the disk

  WallLaw(const Wall& w, const DampingParams& d)
      : kn(w.kn), sq_kn(std::sqrt(w.kn)), two_beta(2.0 * d.normal_ratio), clip_normal(d.clip_normal) {}

  /// The spring's force at an overlap (m), N: what the wall pushes with at equilibrium, where the
  /// dashpot vanishes.
  [[nodiscard]] double spring(double overlap) const { return kn * overlap; }

  /// \param overlap m (> 0: in contact)
  /// \param rate closing rate d(overlap)/dt, m/s, for the dashpot
  /// \param m the disk's mass, kg; \param inv_m 1/m, 0 for a disk of prescribed motion (no dashpot)
  [[nodiscard]] WallForce operator()(double overlap, double rate, double m, double inv_m) const {
    WallForce r;
    r.f = spring(overlap);
    if (two_beta > 0.0 && inv_m > 0.0) {
      r.damped = true;
      r.c = two_beta * sq_kn * std::sqrt(m);
      r.f += r.c * rate;
      if (clip_normal && r.f < 0.0) r.f = 0.0;
    }
    return r;
  }
};

}  // namespace bdem
