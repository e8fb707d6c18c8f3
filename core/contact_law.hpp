#pragma once
/// \file contact_law.hpp
/// The bonded-sand contact law as small functions that know nothing of storage.
///
/// Reference: the 2D bond contact law of M. J. Jiang and co-workers for cemented sands, fitted
/// to shear, tension and compression tests on pairs of aluminium rods glued along 50 mm, as
/// restated in docs/physics.md §3-§4 (the study bdem reproduces). Notation and sign conventions:
///  - u_n > 0 is overlap (compression), u_n < 0 a gap (tension, only while bonded);
///  - F_n > 0 is compression; F_s = k_s u_s grows with the accumulated shear displacement u_s;
///  - a bond fails when (|F_s|/R_s)^(1/n) - F_n/R_t >= 1 or F_n <= -R_t, evaluated on the
///    elastic (spring) forces, so that dashpots never break a bond.
#include <cmath>
#include <cstdint>

#include "core/params.hpp"

namespace bdem {

/// How a bond failed. Values are written to breakage.csv.
enum class BreakMode : std::uint8_t {
  None = 0,
  Tension = 1,           ///< F_n <= -R_t
  TensionShear = 2,      ///< F_n < 0 on the shear part of the envelope
  CompressionShear = 3,  ///< F_n >= 0 on the shear part of the envelope
};

/// Force of one contact in its local frame, N.
struct PairForce {
  double fn = 0.0;  ///< normal force, > 0 compression
  double fs = 0.0;  ///< shear force
};

/// Unbonded frictional (Coulomb) contact. Exists only while u_n > 0.
struct FrictionalLaw {
  double kn;  ///< N/m
  double ks;  ///< N/m
  double mu;  ///< friction coefficient

  /// \param un overlap, m (> 0 in contact)
  /// \param us accumulated shear displacement including this step's increment, m; reset to
  ///           F_s/k_s when the contact slides, and to 0 when it opens
  /// \param fn_visc normal dashpot force to add, N
  /// \param fs_visc shear dashpot force to add while sticking, N
  /// \param clip_normal if true the total normal force is never tensile
  PairForce operator()(double un, double& us, double fn_visc, double fs_visc, bool clip_normal) const {
    if (un <= 0.0) {
      us = 0.0;
      return {};
    }
    double fn = kn * un + fn_visc;
    if (clip_normal && fn < 0.0) fn = 0.0;
    const double limit = mu * (fn > 0.0 ? fn : 0.0);
    const double fs_el = ks * us;
    if (std::fabs(fs_el) > limit) {
      const double fs = std::copysign(limit, fs_el);
      us = fs / ks;
      return {fn, fs};
    }
    double fs = fs_el + fs_visc;
    if (std::fabs(fs) > limit) fs = std::copysign(limit, fs);
    return {fn, fs};
  }
};

/// Failure test of the bond envelope on elastic forces. Returns BreakMode::None while intact.
///
/// The exact criterion needs a pow(); a cheaper sufficient condition for "intact" is tried
/// first: for 0 < n <= 1 and -R_t < F_n, (1 + F_n/R_t)^n >= min(1, 1 + F_n/R_t), so
/// |F_s| below R_s min(1, 1 + F_n/R_t) (with a 1e-12 relative margin) cannot fail.
inline BreakMode bond_failure(const BondParams& b, double fn, double fs) {
  if (fn <= -b.Rt) return BreakMode::Tension;
  const double afs = std::fabs(fs);
  const double x = fn / b.Rt;
  const double safe = b.Rs * (x < 0.0 ? 1.0 + x : 1.0) * (1.0 - 1e-12);
  if (afs < safe) return BreakMode::None;
  if (std::pow(afs / b.Rs, 1.0 / b.n) - x >= 1.0)
    return fn >= 0.0 ? BreakMode::CompressionShear : BreakMode::TensionShear;
  return BreakMode::None;
}

/// Peak shear strength of an intact bond under normal force F_n, R_sb = R_s (1 + F_n/R_t)^n.
/// \pre F_n > -R_t
inline double bond_shear_strength(const BondParams& b, double fn) { return b.Rs * std::pow(1.0 + fn / b.Rt, b.n); }

/// Intact cement bond: linear elastic with separate tension and compression stiffness.
struct BondLaw {
  BondParams bond;
  FrictionalLaw residual;  ///< the law the contact follows once the bond has failed
  /// sqrt of knc, knt and ks, for the dashpots (taken once: the same bits as per evaluation)
  double sq_knc = 0.0, sq_knt = 0.0, sq_ks = 0.0;

  BondLaw() = default;
  BondLaw(const BondParams& b, const FrictionalLaw& r)
      : bond(b), residual(r), sq_knc(std::sqrt(b.knc)), sq_knt(std::sqrt(b.knt)), sq_ks(std::sqrt(b.ks)) {}

  /// Result of one bonded-contact evaluation.
  struct Result {
    PairForce force;
    BreakMode broke = BreakMode::None;  ///< != None: the bond failed in this evaluation
    PairForce at_failure;               ///< elastic forces at failure (for breakage.csv)
  };

  /// \param un overlap (m), negative when stretched
  /// \param us accumulated shear displacement including this step's increment (m)
  /// \param vn_rate d(u_n)/dt (m/s) and vs the shear rate (m/s), for the dashpots
  /// \param cn_ratio,cs_ratio dashpot coefficient over sqrt(k): c = ratio*sqrt(k); i.e.
  ///        2 beta sqrt(m_eff), so that each branch is damped at its own stiffness
  Result operator()(double un, double& us, double vn_rate, double vs, double cn_ratio, double cs_ratio,
                    bool clip_normal) const {
    Result r;
    const bool compressed = un >= 0.0;
    const double kn = compressed ? bond.knc : bond.knt;
    const double fn_el = kn * un;
    const double fs_el = bond.ks * us;
    r.broke = bond_failure(bond, fn_el, fs_el);
    if (r.broke == BreakMode::None) {
      r.force.fn = fn_el + (cn_ratio != 0.0 ? cn_ratio * (compressed ? sq_knc : sq_knt) * vn_rate : 0.0);
      r.force.fs = fs_el + (cs_ratio != 0.0 ? cs_ratio * sq_ks * vs : 0.0);
      return r;
    }
    r.at_failure = {fn_el, fs_el};
    const double fn_visc = cn_ratio != 0.0 ? cn_ratio * std::sqrt(residual.kn) * vn_rate : 0.0;
    const double fs_visc = cs_ratio != 0.0 ? cs_ratio * std::sqrt(residual.ks) * vs : 0.0;
    r.force = residual(un, us, fn_visc, fs_visc, clip_normal);
    return r;
  }
};

}  // namespace bdem
