#pragma once
/// \file rolling.hpp
/// Rolling resistance of an unbonded contact, written once over a lane type V (core/lanes.hpp).
///
/// Reference: the elastic-plastic spring of Iwashita and Oda (1998), "Rolling resistance at
/// contacts in simulation of shear band development by DEM", J. Eng. Mech. 124(3), 285-292, in
/// the form Ai, Chen, Rotter and Ooi (2011), "Assessment of rolling resistance models in discrete
/// element simulations", Powder Technology 206(3), 269-282, call their type C (the spring and its
/// limit, without their optional dashpot): the relative rotation of the two disks theta_r
/// accrues (omega_j - omega_i) dt, the spring's moment on j is M = -k_r theta_r, never above
/// mu_r R_r F_n in magnitude, with R_r = r_i r_j / (r_i + r_j) the rolling radius. Beyond the
/// limit the contact rolls: M keeps the limit and theta_r is reset to -M/k_r, as Coulomb's
/// slider resets u_s. k_r = beta_r k_s R_r^2 (Iwashita and Oda's rolling stiffness scales with the
/// contact's shear stiffness and the square of its radius). The moment is a couple: -M on i,
/// +M on j, no force; it exists only while the contact is closed (theta_r = 0 once it opens), and
/// not on an intact bond.
#include "core/lanes.hpp"

namespace bdem {

/// The rolling spring of an unbonded contact. Off (mu_r = 0) it is never evaluated.
struct RollingLaw {
  double mu_r = 0.0;    ///< rolling friction coefficient: the limit moment over R_r F_n
  double beta_r = 0.0;  ///< k_r over k_s R_r^2
  double ks = 0.0;      ///< the contact's shear stiffness k_s, N/m

  /// \param fn the contact's normal force, N (0 for an open contact)
  /// \param theta the relative rotation including this step's increment, rad; reset to -M/k_r
  ///              when the contact rolls
  /// \param rr the rolling radius R_r = r_i r_j / (r_i + r_j), m
  /// \return the moment on disk j, N m (counter-clockwise positive; -M on disk i)
  template <class V>
  V operator()(const V& fn, V& theta, const V& rr) const {
    using M = lane::MaskOf<V>;
    const V zero(0.0);
    const V kr = (beta_r * ks) * (rr * rr);
    const V limit = mu_r * (rr * lane::select(fn > 0.0, fn, zero));
    const V elastic = zero - kr * theta;
    const M rolls = lane::abs(elastic) > limit;
    const V moment = lane::select(rolls, lane::copysign(limit, elastic), elastic);
    if (lane::any(rolls)) theta = lane::select(rolls, zero - moment / kr, theta);
    return moment;
  }
};

}  // namespace bdem
