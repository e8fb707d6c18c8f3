#pragma once
/// \file params.hpp
/// Material, bond and damping parameters, SI units throughout.
///
/// Defaults are the values of the bonded-sand study as restated in docs/physics.md §4:
/// glued-rod stiffnesses used as the stiffness of one contact of a unit-thickness disk.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace bdem {

/// Disk material. Every disk is the cross-section of a cylinder of length `thickness`.
struct MaterialParams {
  double density = 2650.0;  ///< kg/m^3
  double thickness = 1.0;   ///< m; forces are per cylinder of this length
  double kn = 2.1e8;        ///< N/m, normal stiffness of an unbonded contact (compression)
  double ks = 6.0e7;        ///< N/m, tangential stiffness of an unbonded contact
  double mu = 0.2;          ///< inter-particle friction coefficient (unbonded and broken bonds)
  /// Rolling resistance of unbonded contacts (core/laws/rolling.hpp): the rolling friction
  /// coefficient mu_r (the limit moment over R_r F_n; 0: none) and the rolling stiffness's factor
  /// beta_r (k_r = beta_r k_s R_r^2), the same for every pair of types.
  double mu_roll = 0.0;
  double beta_roll = 1.0;
  [[nodiscard]] bool rolling() const { return mu_roll > 0.0; }
};

/// Cement bond law (docs/physics.md §3). Strengths are forces for the whole thickness.
struct BondParams {
  double knc = 2.1e8;  ///< N/m, normal stiffness in compression (u_n >= 0)
  double knt = 8.0e7;  ///< N/m, normal stiffness in tension (u_n < 0)
  double ks = 6.0e7;   ///< N/m, shear stiffness while intact
  double Rt = 0.0;     ///< N, tensile strength (> 0 for a bond to exist)
  double Rs = 0.0;     ///< N, shear strength at zero normal force
  double n = 0.2;      ///< exponent of R_sb = R_s (1 + F_n/R_t)^n, 0 < n <= 1
};

/// Damping. Viscous dashpots act in parallel with the contact springs and are given as
/// fractions of critical damping of the two-body contact; local (Cundall) damping acts on each
/// disk's net force and torque: F_i <- F_i - alpha |F_i| sign(v_i).
struct DampingParams {
  double local_alpha = 0.0;   ///< Cundall's coefficient, 0 <= alpha < 1
  double normal_ratio = 0.0;  ///< critical-damping ratio of the normal dashpot, 0 <= beta < 1
  double shear_ratio = 0.0;   ///< critical-damping ratio of the shear dashpot, 0 <= beta < 1
  bool clip_normal = true;    ///< an unbonded contact never pulls: F_n = max(F_n, 0)
  /// Global (mass-proportional viscous) damping c, 1/s: every free disk has the acceleration
  /// -c v and the angular acceleration -c omega added, v measured in the damping frame like local
  /// damping, so that a disk on its own slows by (1 - c dt/2)^2 a step, about exp(-c t). It damps
  /// every mode of the packing at the same rate c/2, the slowest included, where Cundall's local
  /// damping takes the same fraction of each mode's energy a cycle, so slow modes take long
  /// (Cundall & Strack 1979 name both; dynamic relaxation tunes c to the slowest mode: Underwood
  /// 1983, in Belytschko & Hughes, Computational Methods for Transient Analysis). 0 <= c dt < 1.
  double global_rate = 0.0;
  [[nodiscard]] bool viscous() const { return normal_ratio > 0.0 || shear_ratio > 0.0; }
  [[nodiscard]] bool local() const { return local_alpha > 0.0; }
  [[nodiscard]] bool global() const { return global_rate > 0.0; }
};

/// A disk's type: the index of its entry in TypeTable (0: the first type, [material]/[bond]).
using TypeId = std::uint8_t;

/// A symmetric table of one value per pair of types, n_types^2 entries: the value where a disk of
/// type a meets one of type b is at [n a + b] and [n b + a], written together by set(). After
/// MESA-PD's LinearSpringDashpot (waLBerla, src/mesa_pd/kernel/LinearSpringDashpot.h), whose
/// setStiffnessN(t1, t2, v) writes both entries of its type x type tables.
template <class T>
class LawTable {
 public:
  explicit LawTable(std::size_t n_types = 1, const T& v = T{}) : n_(n_types), v_(n_types * n_types, v) {}
  [[nodiscard]] std::size_t n_types() const { return n_; }
  /// The value of the pair (a, b) and of (b, a).
  void set(std::size_t a, std::size_t b, const T& v) {
    check(a, b);
    v_[n_ * a + b] = v;
    v_[n_ * b + a] = v;
  }
  [[nodiscard]] const T& operator()(std::size_t a, std::size_t b) const {
    check(a, b);
    return v_[n_ * a + b];
  }
  /// The entries, row by row ([n a + b] the pair (a, b)).
  [[nodiscard]] const std::vector<T>& entries() const { return v_; }

 private:
  void check(std::size_t a, std::size_t b) const {
    if (a >= n_ || b >= n_) throw std::out_of_range("LawTable: no such type");
  }
  std::size_t n_;
  std::vector<T> v_;
};

/// What differs between the contacts of two types: the frictional law's constants and the bond
/// law's (MaterialParams's kn, ks, mu; BondParams).
struct PairParams {
  double kn = 0.0;  ///< N/m, normal stiffness of an unbonded contact
  double ks = 0.0;  ///< N/m, tangential stiffness of an unbonded contact
  double mu = 0.0;  ///< friction coefficient
  BondParams bond;  ///< the cement bond between the two types
};

/// The disk types of a run beyond one: each type's density and each pair's PairParams. Empty
/// (no types): every disk is of type 0, whose material and bond are ModelParams's `material` and
/// `bond`, and the contact laws are today's single laws. With n >= 2 types, type 0 is still
/// [material]/[bond] (its density, its pair (0, 0)), and the table holds every pair. A pair's
/// bond strengths (Rt, Rs, n) are the run's, ModelParams::bond's, for every pair.
struct TypeTable {
  std::vector<double> density;    ///< kg/m^3 per type (empty: one type)
  LawTable<PairParams> pairs{0};  ///< per pair of types
  [[nodiscard]] std::size_t size() const { return density.size(); }
  /// Whether the run has several types (the pair loop then gathers each pair's laws by type).
  [[nodiscard]] bool several() const { return density.size() > 1; }
};

}  // namespace bdem
