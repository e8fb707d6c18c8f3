#pragma once
/// \file wall.hpp
/// The wall law: a rigid wall pushes an overlapping disk along its normal with a linear spring
/// k_n (the wall's), plus the scene's normal dashpot; a frictional wall (mu > 0) also resists
/// sliding along it with a shear spring k_s and Coulomb's limit mu F_n, the slider of the
/// disk-disk law (coulomb_shear, core/laws/frictional.hpp), plus the scene's shear dashpot. Used
/// by the force evaluation, the stress measures (the springs alone) and the network bound (the
/// stiffnesses).
///
/// Reference: the linear spring and Coulomb slider of Cundall and Strack (1979), "A discrete
/// numerical model for granular assemblies", Geotechnique 29(1), 47-65, with the wall as a disk
/// of infinite radius and mass; it is the unbonded law of docs/physics.md §3 against a wall.
///
/// Kinematics (docs/model.md, "Walls"): the wall takes the place of the pair's disk i and the
/// disk that of j, so n is the wall's normal (into the particles) and s = (-n_y, n_x); the shear
/// rate is v_s = (v - v_w)·s - omega r, the force on the disk F_n n - F_s s and its torque
/// F_s r (counter-clockwise positive).
#include <cmath>

#include "core/laws/frictional.hpp"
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
  double ks = 0.0;          ///< shear stiffness, N/m (a frictional wall's)
  double mu = 0.0;          ///< friction coefficient (0: frictionless)
  double sq_ks = 0.0;       ///< sqrt(ks)
  double two_beta_s = 0.0;  ///< twice the critical-damping ratio of the shear dashpot

  WallLaw(const Wall& w, const DampingParams& d)
      : kn(w.kn),
        sq_kn(std::sqrt(w.kn)),
        two_beta(2.0 * d.normal_ratio),
        clip_normal(d.clip_normal),
        ks(w.frictional() ? w.ks : 0.0),
        mu(w.frictional() ? w.mu : 0.0),
        sq_ks(std::sqrt(ks)),
        two_beta_s(2.0 * d.shear_ratio) {}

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

  /// The shear force F_s (N) of a frictional wall on a disk in contact, |F_s| <= mu max(F_n, 0).
  /// \param fn the wall's normal force on the disk (operator()), N
  /// \param us the spring's shear displacement including this step's increment v_s dt, m; reset
  ///           to F_s/k_s when the contact slides
  /// \param vs shear rate v_s, m/s, for the shear dashpot (acting on a free disk while it sticks)
  /// \param m,inv_m the disk's mass (kg) and its inverse (0 for a disk of prescribed motion)
  /// \pre mu > 0
  [[nodiscard]] double shear(double fn, double& us, double vs, double m, double inv_m) const {
    const double visc = two_beta_s > 0.0 && inv_m > 0.0 ? two_beta_s * std::sqrt(m) * sq_ks * vs : 0.0;
    return coulomb_shear(mu * (fn > 0.0 ? fn : 0.0), ks, us, visc);
  }
};

/// Shear rate of a disk on a wall, v_s = (v - v_w)·s - omega r with s = (-n_y, n_x), m/s.
inline double wall_shear_rate(const Wall& w, double vx, double vy, double omega, double r) {
  return -(vx - w.vx) * w.ny + (vy - w.vy) * w.nx - omega * r;
}

}  // namespace bdem
