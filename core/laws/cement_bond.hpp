#pragma once
/// \file cement_bond.hpp
/// The cement bond between two disks and its failure envelope.
///
/// Reference: the 2D bond contact law of M. J. Jiang and co-workers for cemented sands (their
/// two-dimensional DEM study of bonded granular material), fitted to shear, tension and
/// compression tests on pairs of aluminium rods glued along 50 mm, as restated in
/// docs/physics.md §3-§4 (the study bdem reproduces; docs/physics.md, "Sources"). Notation and
/// sign conventions:
///  - u_n > 0 is overlap (compression), u_n < 0 a gap (tension, only while bonded);
///  - F_n > 0 is compression; F_s = k_s u_s grows with the accumulated shear displacement u_s;
///  - a bond fails when (|F_s|/R_s)^(1/n) - F_n/R_t >= 1 or F_n <= -R_t, evaluated on the
///    elastic (spring) forces, so that dashpots never break a bond.
///
/// The intact law and the cheap test of the envelope are written once over a lane type V
/// (core/lanes.hpp); the exact envelope (a pow) and the failure, rare, take one row at a time.
#include <cmath>
#include <cstdint>

#include "core/geometry.hpp"
#include "core/lanes.hpp"
#include "core/laws/frictional.hpp"
#include "core/params.hpp"

namespace bdem {

/// How a bond failed. Values are written to breakage.csv.
enum class BreakMode : std::uint8_t {
  None = 0,
  Tension = 1,           ///< F_n <= -R_t
  TensionShear = 2,      ///< F_n < 0 on the shear part of the envelope
  CompressionShear = 3,  ///< F_n >= 0 on the shear part of the envelope
};

/// Whether a bond at elastic forces (fn, fs) (N) is certainly intact, without the pow() of the
/// exact criterion: F_n > -R_t and |F_s| < R_s min(1, 1 + F_n/R_t) (with a 1e-12 relative
/// margin). For 0 < n <= 1 and -R_t < F_n, (1 + F_n/R_t)^n >= min(1, 1 + F_n/R_t), so such a bond
/// cannot fail; false says nothing (bond_failure decides).
template <class V>
lane::MaskOf<V> bond_surely_intact(const BondParams& b, const V& fn, const V& fs) {
  const V x = fn / b.Rt;
  const V safe = b.Rs * lane::select(x < 0.0, 1.0 + x, V(1.0)) * (1.0 - 1e-12);
  return (lane::abs(fs) < safe) & !(fn <= -b.Rt);
}

/// Failure test of the bond envelope on elastic forces (N). Returns BreakMode::None while intact.
inline BreakMode bond_failure(const BondParams& b, double fn, double fs) {
  if (fn <= -b.Rt) return BreakMode::Tension;
  if (bond_surely_intact(b, fn, fs)) return BreakMode::None;
  if (std::pow(std::fabs(fs) / b.Rs, 1.0 / b.n) - fn / b.Rt >= 1.0)
    return fn >= 0.0 ? BreakMode::CompressionShear : BreakMode::TensionShear;
  return BreakMode::None;
}

/// Peak shear strength of an intact bond under normal force F_n, R_sb = R_s (1 + F_n/R_t)^n.
/// \pre F_n > -R_t
inline double bond_shear_strength(const BondParams& b, double fn) { return b.Rs * std::pow(1.0 + fn / b.Rt, b.n); }

/// The elastic (spring) forces of an intact bond, N, and the branch of its normal spring.
template <class V>
struct BondSpringsOf {
  V fn, fs;
  lane::MaskOf<V> compressed;  ///< u_n >= 0: the compression stiffness knc, else knt
};

/// Intact cement bond: linear elastic with separate tension and compression stiffness.
struct BondLaw {
  BondParams bond;
  FrictionalLaw residual;  ///< the law the contact follows once the bond has failed
  /// sqrt of knc, knt and ks, for the dashpots (taken once: the same bits as per evaluation)
  double sq_knc = 0.0, sq_knt = 0.0, sq_ks = 0.0;

  BondLaw() = default;
  BondLaw(const BondParams& b, const FrictionalLaw& r)
      : bond(b), residual(r), sq_knc(std::sqrt(b.knc)), sq_knt(std::sqrt(b.knt)), sq_ks(std::sqrt(b.ks)) {}

  /// F_n = k_n u_n (knc in compression, knt in tension) and F_s = k_s u_s.
  /// \param un overlap, m (negative when stretched); \param us accumulated shear displacement
  ///        including this step's increment, m
  template <class V>
  BondSpringsOf<V> springs(const V& un, const V& us) const {
    const lane::MaskOf<V> compressed = un >= 0.0;
    return {lane::select(compressed, V(bond.knc), V(bond.knt)) * un, bond.ks * us, compressed};
  }

  /// The forces of the intact bond: its springs plus each dashpot at its branch's stiffness,
  /// c = ratio sqrt(k) (+0 where a ratio is zero).
  template <class V>
  PairForceOf<V> intact(const BondSpringsOf<V>& s, const PairKinematicsOf<V>& k, const DashpotOf<V>& d) const {
    const V zero(0.0);
    const V sq_kn = lane::select(s.compressed, V(sq_knc), V(sq_knt));
    return {s.fn + lane::select(d.cn != 0.0, d.cn * sq_kn * k.vn, zero),
            s.fs + lane::select(d.cs != 0.0, d.cs * sq_ks * k.vs, zero)};
  }

  /// Result of one bonded-contact evaluation.
  struct Result {
    PairForce force;
    BreakMode broke = BreakMode::None;  ///< != None: the bond failed in this evaluation
    PairForce at_failure;               ///< elastic forces at failure (for breakage.csv)
  };

  /// The bond of one contact, with its failure: while intact, intact(); once failed (in this
  /// evaluation), the residual frictional law with the accumulated u_s, its dashpots at the
  /// material's stiffness.
  /// \param k the pair's overlap and rates
  /// \param us accumulated shear displacement including this step's increment, m; the residual
  ///           law resets it as FrictionalLaw does
  /// \param d dashpot coefficients over sqrt(k), 2 beta sqrt(m_eff)
  /// \param clip_normal if true the residual normal force is never tensile
  Result operator()(const PairKinematics& k, double& us, const Dashpot& d, bool clip_normal) const {
    Result r;
    const BondSpringsOf<double> s = springs(k.un, us);
    r.broke = bond_failure(bond, s.fn, s.fs);
    if (r.broke == BreakMode::None) {
      r.force = intact(s, k, d);
      return r;
    }
    r.at_failure = {s.fn, s.fs};
    const PairForce visc{d.cn != 0.0 ? d.cn * residual.sq_kn * k.vn : 0.0,
                         d.cs != 0.0 ? d.cs * residual.sq_ks * k.vs : 0.0};
    r.force = residual(k.un, us, visc, clip_normal);
    return r;
  }
};

}  // namespace bdem
