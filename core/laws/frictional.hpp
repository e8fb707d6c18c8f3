#pragma once
/// \file frictional.hpp
/// The unbonded frictional (Coulomb) contact law, written once over a lane type V
/// (core/lanes.hpp): the same operations in the same order at one and eight lanes.
///
/// Reference: the unbonded law of the 2D bond contact model of M. J. Jiang and co-workers for
/// cemented sands (linear normal and shear springs, a Coulomb slider), as restated in
/// docs/physics.md §3 (the study bdem reproduces; docs/physics.md, "Sources"); it is also the
/// residual law of a failed bond (core/laws/cement_bond.hpp). Sign conventions (docs/model.md):
/// u_n > 0 is overlap (compression); F_n > 0 compression; F_s = k_s u_s grows with the
/// accumulated shear displacement u_s; the contact exists only while u_n > 0.
#include <cmath>

#include "core/geometry.hpp"
#include "core/lanes.hpp"

namespace bdem {

/// Dashpot coefficients of one contact over sqrt(k), c / sqrt(k) = 2 beta sqrt(m_eff): each
/// branch of a law multiplies them by the square root of its own stiffness.
template <class V>
struct DashpotOf {
  V cn;  ///< normal, sqrt(kg)
  V cs;  ///< shear, sqrt(kg)
};
using Dashpot = DashpotOf<double>;

/// The dashpots of a pair whose inverse masses add up to `inv_m_sum` (1/kg; 0: both disks fixed,
/// no dashpot), for critical-damping ratios beta_n, beta_s given doubled (two_beta_n = 2 beta_n):
/// c / sqrt(k) = 2 beta sqrt(m_eff), m_eff = 1 / inv_m_sum.
template <class V>
DashpotOf<V> pair_dashpot(double two_beta_n, double two_beta_s, const V& inv_m_sum) {
  const V sq_meff = lane::select(inv_m_sum > 0.0, lane::sqrt(1.0 / inv_m_sum), V(0.0));
  return {two_beta_n * sq_meff, two_beta_s * sq_meff};
}

/// Coulomb's slider, the shear part of every frictional contact (between disks here, between a
/// disk and a wall in core/laws/wall.hpp): the shear force of a spring k_s u_s with a dashpot
/// force `visc_s` (N), never above `limit` = mu F_n (N, >= 0) in magnitude. The elastic force
/// beyond the limit slides: F_s is the limit with the spring's sign and u_s is reset to F_s/k_s.
/// \param us accumulated shear displacement including this step's increment, m
template <class V>
V coulomb_shear(const V& limit, double ks, V& us, const V& visc_s) {
  using M = lane::MaskOf<V>;
  const V fs_el = ks * us;
  // Sliding: the elastic force exceeds the limit, and is set to it (with its sign).
  const M slide = lane::abs(fs_el) > limit;
  const V fs_slide = lane::copysign(limit, fs_el);
  // Sticking: the elastic force plus the dashpot, itself clipped to the limit.
  V fs = fs_el + visc_s;
  fs = lane::select(lane::abs(fs) > limit, lane::copysign(limit, fs), fs);
  fs = lane::select(slide, fs_slide, fs);
  if (lane::any(slide)) us = lane::select(slide, fs_slide / ks, us);
  return fs;
}

/// Unbonded frictional (Coulomb) contact. Exists only while u_n > 0.
struct FrictionalLaw {
  double kn = 0.0;     ///< N/m
  double ks = 0.0;     ///< N/m
  double mu = 0.0;     ///< friction coefficient
  double sq_kn = 0.0;  ///< sqrt(kn), sqrt(N/m), for the dashpots (taken once: the same bits as each time)
  double sq_ks = 0.0;  ///< sqrt(ks)

  FrictionalLaw() = default;
  FrictionalLaw(double kn_, double ks_, double mu_)
      : kn(kn_), ks(ks_), mu(mu_), sq_kn(std::sqrt(kn_)), sq_ks(std::sqrt(ks_)) {}

  /// The dashpot forces of an unbonded contact, c_n u_n' and c_s v_s (N), c = ratio sqrt(k).
  template <class V>
  PairForceOf<V> dashpot(const DashpotOf<V>& d, const PairKinematicsOf<V>& k) const {
    return {d.cn * sq_kn * k.vn, d.cs * sq_ks * k.vs};
  }

  /// \param un overlap, m (> 0 in contact)
  /// \param us accumulated shear displacement including this step's increment, m; reset to
  ///           F_s/k_s when the contact slides, and to 0 when it opens
  /// \param visc the dashpot forces to add, N: the normal one always, the shear one while the
  ///           contact sticks (the total shear force never exceeds mu F_n)
  /// \param clip_normal if true the total normal force is never tensile
  /// \return F_n and F_s, N (zero for an open contact)
  template <class V>
  PairForceOf<V> operator()(const V& un, V& us, const PairForceOf<V>& visc, bool clip_normal) const {
    using M = lane::MaskOf<V>;
    const V zero(0.0);
    const M open = un <= 0.0;
    V fn = kn * un + visc.fn;
    if (clip_normal) fn = lane::select(fn < 0.0, zero, fn);
    const V limit = mu * lane::select(fn > 0.0, fn, zero);
    const V fs = coulomb_shear(limit, ks, us, visc.fs);
    us = lane::select(open, zero, us);
    return {lane::select(open, zero, fn), lane::select(open, zero, fs)};
  }
};

}  // namespace bdem
