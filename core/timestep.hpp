#pragma once
/// \file timestep.hpp
/// Critical time step of the explicit scheme (docs/physics.md §7).
///
/// For the stiffest spring k on the lightest disk m (mass m, I = m r^2/2):
///  - normal mode of two free disks: omega^2 = 2k/m, dt_c = sqrt(2m/k);
///  - a disk on a wall of stiffness k_w: dt_c = 2 sqrt(m/k_w);
///  - shear with rotation of two free disks: omega^2 = 6 k_s/m, dt_c = 2/sqrt(6 k_s/m);
///  - the rolling spring k_r = beta_r k_s R_r^2 (R_r = r_i r_j/(r_i + r_j)) on the spins of two
///    disks: omega^2 = k_r (1/I_i + 1/I_j) = 2 beta_r k_s (r_j^2/m_i + r_i^2/m_j)/(r_i + r_j)^2,
///    beta_r k_s/m for two equal disks and at most 2 beta_r k_s/m_min (the lightest disk against
///    a much larger or fixed one): dt_c = 2/sqrt(2 beta_r k_s/m_min);
///  - shear with rotation of a disk on a frictional wall of shear stiffness k_sw (the contact
///    point moves at v - omega r, so 1/m_eff = 1/m + r^2/I = 3/m): dt_c = 2/sqrt(3 k_sw/m).
/// The estimate is the minimum over the modes present; a run uses a safety factor below it.
///
/// A dashpot of critical-damping ratio z on a mode lowers its limit by sqrt(1 + z^2) - z (the
/// stability bound of the damped central-difference scheme). The normal dashpot damps the normal
/// and wall modes at beta_n; the shear dashpot damps the shear-rotation mode at sqrt(3) beta_s,
/// since that mode's effective mass is m_eff/3 while the dashpot is sized on m_eff.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace bdem {

struct CriticalStep {
  double dt = std::numeric_limits<double>::infinity();  ///< s
  std::string mode;                                     ///< which mode sets it
  void consider(double value, const char* name) {
    if (value < dt) {
      dt = value;
      mode = name;
    }
  }
};

/// \param m_min lightest free disk, kg
/// \param kn_max stiffest normal spring between disks, N/m; ks_max stiffest shear spring
/// \param kw_max stiffest wall (0 if none)
/// Factor by which a dashpot of critical-damping ratio z lowers a mode's stability limit.
inline double damped_limit_factor(double z) { return std::sqrt(1.0 + z * z) - z; }

/// \param beta_n,beta_s critical-damping ratios of the normal and shear dashpots (0: none)
/// \param ksw_max stiffest shear spring of a frictional wall, N/m (0 if none)
/// \param beta_roll the rolling stiffness's factor beta_r with rolling resistance (0: none)
inline CriticalStep critical_step(double m_min, double kn_max, double ks_max, double kw_max, double beta_n = 0.0,
                                  double beta_s = 0.0, double ksw_max = 0.0, double beta_roll = 0.0) {
  CriticalStep c;
  const double fn = damped_limit_factor(beta_n), fs = damped_limit_factor(std::sqrt(3.0) * beta_s);
  if (kn_max > 0) c.consider(fn * std::sqrt(2.0 * m_min / kn_max), "normal, two free disks");
  if (ks_max > 0) c.consider(fs * 2.0 / std::sqrt(6.0 * ks_max / m_min), "shear-rotation, two free disks");
  if (kw_max > 0) c.consider(fn * 2.0 * std::sqrt(m_min / kw_max), "normal, disk on a wall");
  if (ksw_max > 0) c.consider(fs * 2.0 / std::sqrt(3.0 * ksw_max / m_min), "shear-rotation, disk on a frictional wall");
  if (beta_roll > 0 && ks_max > 0) c.consider(2.0 / std::sqrt(2.0 * beta_roll * ks_max / m_min), "rolling spring");
  return c;
}

/// Critical step of a contact network whose highest angular frequency is at most sqrt(omega2)
/// (Engine::network_bound): 2/sqrt(omega2), lowered by the dashpot factors as critical_step lowers
/// the two-disk modes (the smaller of the normal and the shear factor, since a network mode mixes
/// both).
inline double network_critical_step(double omega2, double beta_n = 0.0, double beta_s = 0.0) {
  const double f = std::min(damped_limit_factor(beta_n), damped_limit_factor(std::sqrt(3.0) * beta_s));
  return f * 2.0 / std::sqrt(omega2);
}

}  // namespace bdem
