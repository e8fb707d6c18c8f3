#pragma once
/// \file engine.hpp
/// The explicit DEM step of one rank's particles, without communication.
///
/// Velocity Verlet for translation and rotation:
///   v(t+dt/2) = v(t) + dt/2 F(t)/m;  x(t+dt) = x(t) + dt v(t+dt/2);
///   F(t+dt) from x(t+dt) and v(t+dt/2);  v(t+dt) = v(t+dt/2) + dt/2 F(t+dt)/m.
/// Cundall's local damping modifies the force used in each half kick. The force on each owned
/// disk is gravity, then its pairs in increasing partner id, then walls in wall order.
///
/// The step is split into phases so that a parallel driver can exchange ghosts between them;
/// the engine itself knows no MPI, files or protocol.
#include <cstdint>
#include <vector>

#include "core/bond_store.hpp"
#include "core/cell_list.hpp"
#include "core/contact_store.hpp"
#include "core/errors.hpp"
#include "core/lanes.hpp"
#include "core/laws/cement_bond.hpp"
#include "core/laws/frictional.hpp"
#include "core/laws/rolling.hpp"
#include "core/params.hpp"
#include "core/particle_store.hpp"
#include "core/walls.hpp"

namespace bdem {

/// Model constants of a run, fixed for a stage.
struct ModelParams {
  MaterialParams material;  ///< the material of type 0 (with one type, of every disk)
  BondParams bond;          ///< the bond law of the pair (0, 0) (with one type, of every pair)
  DampingParams damping;
  TypeTable types;            ///< several disk types (empty: one type, `material` and `bond`)
  double gx = 0.0, gy = 0.0;  ///< gravity, m/s^2
  double dt = 0.0;            ///< time step, s
  double skin = 0.0;          ///< Verlet skin, m
  /// Whether free disks turn: false holds every spin at its value (zero, as a stage sets it), so
  /// that a loose packing under preparation cannot collapse by rolling.
  bool rotation = true;

  /// Number of disk types (1 without a type table).
  [[nodiscard]] std::size_t n_types() const { return types.several() ? types.size() : 1; }
  /// Density of type t, kg/m^3.
  [[nodiscard]] double density(TypeId t) const { return types.several() ? types.density[t] : material.density; }
  /// Mass of a disk of type t and radius r, rho pi r^2 thickness, kg.
  [[nodiscard]] double disk_mass(TypeId t, double r) const;
  /// The contact parameters where types a and b meet.
  [[nodiscard]] PairParams pair(TypeId a, TypeId b) const {
    if (types.several()) return types.pairs(a, b);
    return {material.kn, material.ks, material.mu, bond};
  }
  /// The stiffest values over every pair of types present, for the time-step estimates: kn, ks
  /// (unbonded) and knc, knt, ks of the bond (max over pairs each).
  [[nodiscard]] PairParams stiffest() const;
  /// The lightest density of the types, kg/m^3.
  [[nodiscard]] double min_density() const;
};

/// The homogeneous deformation of a box, v_a(x) = v0 + diag(exx, eyy) (x - x0), against which
/// Cundall's local damping measures each disk's velocity when `on`. Local damping opposes the sign
/// of a disk's velocity; measured from rest it also opposes the steady affine motion of a specimen
/// sheared between moving walls, a drag that the walls must overcome (at an inertial number of
/// 1e-3 and alpha = 0.7 it doubles the peak deviator stress of an unbonded biaxial test). Measured
/// from the affine field it damps only the fluctuations. Off: absolute velocities.
struct DampingFrame {
  bool on = false;
  double x0 = 0.0, y0 = 0.0;    ///< a point of the field, m (the box centre)
  double vx0 = 0.0, vy0 = 0.0;  ///< velocity of the field at (x0, y0), m/s
  double exx = 0.0, eyy = 0.0;  ///< velocity gradient dvx/dx, dvy/dy, 1/s (> 0: extension)
};

/// Gershgorin bound on the highest angular frequency of the linearised contact network, over one
/// rank's owned disks (Engine::network_bound). omega^2 <= omega2 for every mode of the undamped
/// system, so the central-difference scheme is stable for dt < 2/sqrt(omega2): a conservative
/// (lower) estimate of the critical step of the packing as it stands, where the two-disk estimate
/// of core/timestep.hpp ignores that a disk has several contacts (a triangular lattice of equal
/// disks: omega^2 = 6 k/m against 2 k/m for two disks).
struct NetworkBound {
  double omega2 = 0.0;  ///< largest Gershgorin row sum of M^-1/2 K M^-1/2, rad^2/s^2 (0: no contact)
  Gid disk = 0;         ///< the owned disk of that row (the lowest id on a tie)
};

/// The phases of Engine::step_serial, in order, for a caller that observes them.
enum class StepPhase {
  Drifted,  ///< after kick_drift
  Rebuilt,  ///< after a rebuild (only in a step that needed one)
  Forces,   ///< after compute_forces, before the second half kick
  Kicked,   ///< after kick: the step is complete
};

/// Counts of one rank (owned contacts and bonds); sum them over ranks as integers.
struct LocalCounts {
  std::int64_t contacts = 0;  ///< pairs carrying force, counted by the owner of the lower id
  std::int64_t bonds_intact = 0;
  std::int64_t bonds_formed = 0;
  std::int64_t broken[4] = {0, 0, 0, 0};  ///< cumulative, indexed by BreakMode
};

class Engine {
 public:
  ParticleStore particles;
  ContactStore contacts;
  BondStore bonds;
  std::vector<Wall> walls;
  ModelParams model;

  /// The frame of local damping; the driver sets it before each half kick (identical on all ranks).
  DampingFrame frame;

  /// Break events of the last force evaluation, for pairs whose lower-id particle is owned.
  std::vector<BreakEvent> events;
  LocalCounts counts;

  /// Evaluate the contact laws eight pair-table rows at a time, and kick and drift eight disks at
  /// a time, where the build has AVX-512 (BDEM_PAIR_SIMD) or with the portable eight-lane type
  /// (lane_backend); false: one at a time. All give the same bits: the laws and the half kick are
  /// written once over a lane type (core/lanes.hpp), and the forces are summed onto the disks in
  /// the same row order; tests/test_pair_simd.cpp compares them.
  bool simd = true;
  /// The eight-lane type where `simd` is on: Native (AVX-512 where the build has it, else one at
  /// a time) or Portable (plain arrays lane by lane, any build; for tests).
  LaneBackend lane_backend = LaneBackend::Native;
  /// Whether this build has the AVX-512 eight-lane loops.
  static constexpr bool simd_available() { return BDEM_PAIR_SIMD != 0; }

  /// Sets the parameters; prepares the contact laws (one pair of laws, or one per pair of types).
  void configure(const ModelParams& m);

  /// First half kick and drift: v(t) -> v(t+dt/2), x(t) -> x(t+dt), walls moved.
  /// \return the largest squared drift of an owned disk since the last rebuild (its displacement,
  ///         or with a rebuild box its displacement less the box's deformation), m^2, or
  ///         NaN if a disk has run away: its position is not finite, or so far away that the
  ///         squared displacement overflows (checked every step, at the cost of one addition
  ///         per disk).
  double kick_drift();

  /// Largest distance an owned disk moved in the last drift, m. A step longer than half the
  /// skin can carry a disk into a contact the neighbour list does not hold.
  [[nodiscard]] double max_step() const { return max_step_; }
  /// Ids of the owned disks that have run away (as kick_drift detects it), whose spin is not
  /// finite, or whose velocity would carry them further than `max_step` (m) in a step, sorted.
  [[nodiscard]] std::vector<Gid> runaway(double max_step) const;
  /// Second half kick: v(t+dt/2) -> v(t+dt) with F(t+dt).
  void kick();

  /// True if a pair or a disk and a wall not in the neighbour list may have come into contact
  /// since the last rebuild. Without a rebuild box: a disk or a wall has moved more than half
  /// the skin. With one (set_rebuild_box), each disk's drift is measured from where the box's
  /// homogeneous deformation since the last rebuild carries it, A(x_ref) = c + S (x_ref - c_ref),
  /// S = diag(s_x, s_y) the ratios of the box's current sides to its sides at the rebuild and c,
  /// c_ref its centres: two disks whose gap was at least the skin are then at least
  /// skin - 2 max|drift| - max(0, 1 - min(s_x, s_y)) (2 r_max + skin) apart (the box walls
  /// follow A exactly, with r_max for 2 r_max), so the list holds while that is positive. The
  /// box walls' own travel then no longer counts; other walls keep the test of their travel.
  /// \param max_disp2 the square of the largest drift of an owned disk, as kick_drift returns it
  [[nodiscard]] bool needs_rebuild(double max_disp2) const;

  /// Measures the disks' drift from the homogeneous deformation of `box` (four walls of `walls`)
  /// from now on, for needs_rebuild: a specimen sheared between moving walls then rebuilds for
  /// its grains' relative motion only, not for the walls' travel. An incomplete box turns it
  /// off (drift from rest). Takes effect at the next rebuild.
  /// \param r_max largest disk radius, m (the same on every rank, so that every rank decides alike)
  void set_rebuild_box(const WallBox& box, double r_max);

  /// Rebuilds the pair table and wall candidate lists from the current particles (owned and
  /// ghosts), carrying the pair history over (ContactStore::rebuild). Throws if an intact bond
  /// would be lost (a bond longer than the skin).
  void rebuild();

  /// Evaluates all pair and wall forces and sums them onto the owned disks: weight, then the
  /// pairs in increasing partner global id, then the walls in wall order.
  /// \param dt_shear time over which this evaluation's shear increment accrues (dt in a step, 0
  ///        for the first evaluation of a run)
  /// \param step step number stamped on break events
  void compute_forces(double dt_shear, std::int64_t step);

  /// One velocity-Verlet step of an engine that exchanges nothing with other ranks (specimen
  /// generation, benchmarks, tests; the parallel driver runs the same phases with ghost updates
  /// between them): kick_drift; rebuild if needs_rebuild; compute_forces(model.dt, step); kick.
  /// Calls on(phase) after each phase (StepPhase), for a caller that times the phases or sets
  /// the damping frame before the second half kick.
  /// \return kick_drift's largest squared drift, m^2 (NaN: a disk has run away; the step goes on)
  template <class Observer>
  double step_serial(std::int64_t step, Observer&& on) {
    const double d2 = kick_drift();
    on(StepPhase::Drifted);
    if (needs_rebuild(d2)) {
      rebuild();
      on(StepPhase::Rebuilt);
    }
    compute_forces(model.dt, step);
    on(StepPhase::Forces);
    kick();
    on(StepPhase::Kicked);
    return d2;
  }
  /// step_serial without an observer.
  double step_serial(std::int64_t step);

  /// Bonds those of the given pairs that are in the pair table; already-known bonds are skipped.
  /// \return number of bonds formed whose lower id is owned.
  std::int64_t form_bonds(const std::vector<PairKey>& keys);

  /// Bonds every pair of the table currently in contact (u_n > 0), as form_bonds(touching_pairs())
  /// does, without a list of keys. \return number of bonds formed whose lower id is owned.
  std::int64_t form_touching_bonds();

  /// Keys of all pairs of the table currently in contact (u_n > 0).
  [[nodiscard]] std::vector<PairKey> touching_pairs() const;

  [[nodiscard]] std::int64_t rebuilds() const { return rebuilds_; }

  /// The network's frequency bound over the owned disks' rows (NetworkBound), from the pair table
  /// and the wall candidates as they stand (call after compute_forces or rebuild). Every touching
  /// pair counts with the stiffness of its law (its pair of types'): an unbonded one with kn and ks,
  /// an intact bond (touching or not) with max(knc, knt) and the bond's ks; a wall with its kn on an overlapping
  /// disk. Spins count only with rotation on; prescribed disks are fixed. Each row is summed in
  /// the disk's partner order, so the result is the same on any number of ranks.
  [[nodiscard]] NetworkBound network_bound() const;

 private:
  struct PairConsts;
  template <class V>
  struct RowLanes;
  /// The pair loop's laws, chosen once per evaluation (after MercuryDPM's policy species). OneType:
  /// friction_ and bond_law_ for every row, their constants hoisted out of the loop (the only
  /// case of the eight-row loop). TypePairs: each row's laws gathered from pair_laws_ by the
  /// disks' types, one row at a time.
  struct OneType {};
  struct TypePairs {};
  /// Whether the pair loop evaluates rolling resistance (RollingLaw), chosen once per evaluation:
  /// without it the loop never touches the rolling history or moments.
  struct NoRolling {
    static constexpr bool on = false;
  };
  struct Rolling {
    static constexpr bool on = true;
  };
  template <bool kBonds, bool kViscous>
  void pair_forces(double dt_shear, std::int64_t step);
  template <bool kBonds, bool kViscous, class R>
  void pair_forces_with(double dt_shear, std::int64_t step);
  /// Evaluates rows k.. (lanes `valid`) over lane type V: stores u_s, F_n, F_s and the force on
  /// j of each, or zeros for a row that carries no force (apart and unbonded), and calls
  /// hard(RowLanes, bond law) for the bonded rows that may fail, which it leaves to the exact law. Sums
  /// nothing onto the disks. \return the rows that carry force
  template <class V, bool kBonds, bool kViscous, class T, class R, class Hard>
  lane::MaskOf<V> pair_lanes(std::size_t k, lane::MaskOf<V> valid, const PairConsts& pc, Hard&& hard);
  /// The exact bond law `law` of row k, a bond that may fail: stores its columns, records a failure.
  void bond_row_exact(std::size_t k, const RowLanes<double>& r, const PairConsts& pc, const BondLaw& law);
  /// Row k at one lane, laws of policy T; false for a row that carries no force.
  template <bool kBonds, bool kViscous, class T, class R>
  bool pair_row(std::size_t k, const PairConsts& pc);
  /// pair_row out of line, for the eight-row loop's rare rows (a bond that may fail).
  template <bool kBonds, bool kViscous, class R>
  void pair_row_outline(std::size_t k, const PairConsts& pc);
  /// The pair loop eight rows at a time (lane type V).
  template <class V, bool kBonds, bool kViscous, class R>
  void pair_forces_lanes(const PairConsts& pc);
  /// The pair loop one row at a time, laws of policy T (a function of its own for each, so that
  /// the one-type loop is compiled as it is without the other).
  template <bool kBonds, bool kViscous, class T, class R>
  void pair_forces_rows(const PairConsts& pc);
  /// The drift and first half kick, and the second half kick, over lane type V with damping D
  /// (core/integrator.hpp).
  template <class V, class D>
  double kick_drift_loop();
  template <class V, class D>
  void kick_loop();
  /// Sets every disk's force to its weight and its torque to 0 (ghosts too: the pair loop adds
  /// to both disks of a row; a ghost's sums are partial and never read).
  void start_forces();
  /// Adds the walls' forces to the owned disks and sums each wall's reaction.
  void wall_forces(double dt_shear);

  /// The box's map since the last rebuild, x -> s x + b per axis (identity without a box).
  struct BoxMap {
    double sx = 1.0, sy = 1.0, bx = 0.0, by = 0.0;
  };
  /// The rebuild box's map for the walls as they stand.
  [[nodiscard]] BoxMap box_map() const;

  WallBox rebuild_box_{};             ///< complete: drift measured against its deformation
  double rebuild_rmax_ = 0.0;         ///< largest radius, m
  double box_ref_[4] = {0, 0, 0, 0};  ///< left, right, bottom, top walls' positions at the last rebuild, m
  bool box_ref_set_ = false;          ///< box_ref_ holds the walls at the last rebuild
  BoxMap map_{};                      ///< the map of the last kick_drift
  FrictionalLaw friction_{};
  BondLaw bond_law_{};
  RollingLaw rolling_{};
  /// The laws of one pair of types, for a run of several types.
  struct PairLaws {
    FrictionalLaw friction;
    BondLaw bond;
    RollingLaw rolling;
  };
  /// Per pair of types, [n a + b] (empty with one type: friction_ and bond_law_ serve every pair).
  std::vector<PairLaws> pair_laws_;
  std::size_t n_types_ = 1;
  std::int64_t rebuilds_ = 0;
  double max_step_ = 0.0;
  std::vector<std::pair<PairKey, BreakMode>> broken_here_;
};

}  // namespace bdem
