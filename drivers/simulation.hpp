#pragma once
/// \file simulation.hpp
/// The step loop of a run: sets up the engine and the domain decomposition from a scene,
/// steps it, gathers statistics and writes the outputs on rank 0.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/engine.hpp"
#include "core/measures.hpp"
#include "drivers/boundary.hpp"
#include "drivers/progress.hpp"
#include "drivers/run_state.hpp"
#include "drivers/servo.hpp"
#include "drivers/specimen.hpp"
#include "drivers/stages/stage.hpp"
#include "drivers/stepper.hpp"
#include "io/checkpoint.hpp"
#include "io/output.hpp"
#include "io/scene.hpp"
#include "io/snapshot.hpp"
#include "parallel/comm.hpp"
#include "parallel/domain.hpp"

namespace bdem {

struct RunOptions {
  std::string out_dir = "out";
  bool overwrite = false;
  bool quiet = false;  ///< no summary line and no progress line
  Progress progress = Progress::Auto;
  std::string restart;  ///< checkpoint file to continue from ("" for a new run)
  bool force = false;   ///< continue although the scene changed in [output], [checkpoint] or [parallel]
};

/// Files DIR/PREFIX<10-digit step>.h5 (checkpoints ckpt_, snapshots snap_), by increasing step.
std::vector<std::pair<std::int64_t, std::filesystem::path>> numbered_files(const std::filesystem::path& dir,
                                                                           const std::string& prefix);

/// The run stopped on SIGTERM or SIGINT after writing a checkpoint (exit code 75).
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Stopped by SIGTERM or SIGINT before there was a state to checkpoint (during the specimen
/// generation, which every rank runs alone): exit code 75, nothing to continue from. The ranks do
/// not agree on the stop, so every rank stops the run on its own.
class InterruptedAlone : public Interrupted {
 public:
  using Interrupted::Interrupted;
};

/// A load stage did not reach equilibrium within its step budget: the run stops, state saved.
class StageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Global statistics of one output step (identical on every rank, whatever the rank count).
struct Stats {
  double ke = 0.0;  ///< kinetic energy, translational + rotational, J
  std::int64_t contacts = 0;
  std::int64_t bonds_intact = 0;
  std::int64_t broken[4] = {0, 0, 0, 0};
  double unbalanced = 0.0;   ///< mean |net force| on free disks / mean |contact force|
  double overlap_max = 0.0;  ///< largest overlap, m
  std::int64_t free_disks = 0;
  double lw[3] = {0, 0, 0};  ///< Love-Weber stress xx, yy, xy (symmetric part), Pa, > 0 compression
  /// Stability bound on dt of the contact network as it stands (NetworkBound, lowered for the
  /// dashpots as the two-disk estimate is), s; +infinity with no contact.
  double dt_bound = std::numeric_limits<double>::infinity();
  Gid bound_disk = 0;  ///< the disk of the highest frequency bound
  /// With a box: the kinetic energy split about the box's affine field (box_affine_field).
  AffineEnergy energy;
  /// (energy.mean + energy.fluct) / energy.affine: how far the motion is from the imposed
  /// deformation's; NaN where the box does not deform (energy.affine = 0).
  [[nodiscard]] double ke_ratio() const {
    return energy.affine > 0 ? (energy.mean + energy.fluct) / energy.affine : std::numeric_limits<double>::quiet_NaN();
  }
};

/// Quasi-static measures of a biaxial stage (part of a checkpoint): the side walls' stress error at
/// every step, the unbalanced-force ratio, the kinetic energy ratio and the mass centre's motion at
/// every check, from the end of the ramp (the stress error's maximum from the start). The mass
/// centre's horizontal speed is its displacement over windows of kDriftWindow axial strain, over
/// the time they take: the specimen translating as a whole, not its vibration between the walls
/// (whose period is of the order of the time a wave takes to cross the specimen, hundreds of
/// steps).
struct ShearStats {
  std::int64_t steps = 0;  ///< steps past the ramp
  double servo_sq = 0;     ///< sum over them of ((wall_sxx - confining) / confining)^2
  double servo_max = 0;    ///< largest |wall_sxx - confining| / confining over the whole stage
  /// Axial strain over which the mass centre's horizontal speed is averaged (the increment of the
  /// breakage rate, docs/physics.md §5).
  static constexpr double kDriftWindow = 0.002;
  std::int64_t samples = 0;  ///< checks past the ramp
  std::int64_t windows = 0;  ///< drift windows completed
  double unbalanced = 0;     ///< sum over them of the unbalanced-force ratio
  double ke_ratio = 0;       ///< sum over them of Stats::ke_ratio()
  double drift_sq = 0;       ///< sum over them of (mass centre's horizontal speed / platen speed)^2
  double drift_max = 0;      ///< largest |mass centre's horizontal speed| / platen speed
  double centre_max = 0;     ///< largest distance of the box centre from its start / d_mean
  double cm_max = 0;         ///< largest horizontal distance of the mass centre from its start / d_mean
  double x0 = 0, y0 = 0;     ///< box centre at the start of the stage, m
  double cm0 = 0;            ///< the mass centre's x at the first check past the ramp, m
  double cm_last = 0;        ///< its x at the start of the current drift window, m
  double eps_last = 0;       ///< the axial strain there
  [[nodiscard]] double servo_rms() const { return steps > 0 ? std::sqrt(servo_sq / static_cast<double>(steps)) : 0.0; }
  [[nodiscard]] double unbalanced_mean() const { return samples > 0 ? unbalanced / static_cast<double>(samples) : 0.0; }
  void archive(StateArchive& a, const std::string& prefix);
  [[nodiscard]] double ke_ratio_mean() const { return samples > 0 ? ke_ratio / static_cast<double>(samples) : 0.0; }
  [[nodiscard]] double drift_rms() const {
    return windows > 0 ? std::sqrt(drift_sq / static_cast<double>(windows)) : 0.0;
  }
};

/// The specimen's macroscopic state at the boundary's last measure (what history.csv, stages.csv,
/// breakage.csv and the snapshots write of it). Without a boundary: strains and stresses 0, the
/// void ratio and eps_v those of an empty box (-1 and NaN).
struct Macroscopic {
  double eps_a = 0;     ///< axial strain, > 0 shortening
  double eps_v = 0;     ///< volumetric strain, > 0 contraction
  double e = 0;         ///< void ratio (area inside the boundary - disk area) / disk area
  double p = 0, q = 0;  ///< mean stress and deviator (syy - sxx) / 2 the boundary exerts, Pa
};

/// Coordination numbers of one output step: 2 contacts / free disks and 2 intact bonds / free
/// disks, and m, the fraction of the bonds formed that has broken (0 before any bond is formed).
struct Coordination {
  double contacts = 0, bonds = 0, m = 0;
};

/// Sums over the radii of every disk of a run (exact: the same in any order, on any rank).
struct DiskSums {
  ExactSum area, diameter;  ///< sum of pi r^2 and of 2 r
  double d_min = std::numeric_limits<double>::infinity();
  double r_max = 0;
  std::size_t n = 0;
  void add(double r) {
    area.add(M_PI * r * r);
    diameter.add(2.0 * r);
    d_min = std::min(d_min, 2.0 * r);
    r_max = std::max(r_max, r);
    ++n;
  }
};

class Simulation {
  friend class SimulationStage;  ///< the StageContext a stage runs in (simulation.cpp)

 public:
  /// Takes the scene over: its list of disks is released once the engine holds them.
  Simulation(Scene scene, const Comm& comm);

  /// Runs the scene to its last step, writing outputs into opt.out_dir. Collective.
  void run(const RunOptions& opt);

  [[nodiscard]] const Engine& engine() const { return engine_; }
  [[nodiscard]] const Domain& domain() const { return domain_; }

 private:
  void setup();
  /// Radius expansion, second part: grows the placed disks (at start_scale of `full_radius`, the
  /// full radius of disk id at id - 1) to their full size in the box, then relaxes them until the
  /// unbalanced-force ratio is under 0.01; leaves them at rest with the run's model. Collective.
  /// \throws Interrupted on a stop signal, DivergedError, SceneError if the packing jams
  void grow_specimen(const std::vector<double>& full_radius);
  /// Rank 0: specimen.csv and the specimen's line on the terminal.
  void report_specimen(double seconds);
  /// \param network also the contact network's time-step bound (Stats::dt_bound), which only the
  ///        rows of history.csv need (one more pass over the pairs and two reductions)
  Stats gather_stats(bool network = true);
  /// One time step, with its outputs at their intervals. Collective.
  void advance();
  /// Sets the engine's damping frame from the boundary's current deformation (affine damping).
  void set_damping_frame();
  void run_stage(std::size_t index, const StageSpec& g, bool resume);
  /// End of a step loop's iteration: timed and periodic checkpoints, and a stop request. Collective (every rank reaches
  /// it at the same step).
  void poll();
  /// Writes a checkpoint of the current state, resuming at cursor_. Collective.
  void checkpoint();
  /// Writes an HDF5 snapshot and the XDMF index, stamped with the name of stage `stage` (an
  /// index into the scene's stages; -1: the stage running now). Collective.
  void snapshot(std::int64_t stage = -1);
  /// Re-reads the snapshot index of a continued run, dropping snapshots after the checkpoint.
  void snapshots_resume();
  /// Refuses a checkpoint of another scene (unless only safe keys changed and opt.force).
  void check_restart_scene(const CheckpointInfo& info, const RunOptions& opt) const;
  /// Sets up the engine, domain and driver state from a checkpoint instead of setup().
  void restore(const Checkpoint& ck);
  /// [start]: finds the checkpoint of the run in start.from written at the end of stage
  /// start.after, checks that the run is of this scene's preparation (prefix_difference), copies
  /// its outputs up to that checkpoint into opt.out_dir and restores from it. Collective.
  /// \throws CheckpointError naming what is missing or differs
  Checkpoint start_from(const StartSpec& start, const RunOptions& opt);
  /// Centre x, y and radius r of a disk, m.
  static std::array<double, 3> shape_of(const ParticleSpec& d) { return {d.x, d.y, d.r}; }
  static std::array<double, 3> shape_of(const ParticleRecord& d) {
    return {get<&ParticleStore::x>(d), get<&ParticleStore::y>(d), get<&ParticleStore::r>(d)};
  }
  /// Lays the block grid and the partition over disks at (x, y), the largest radius r_max and the
  /// walls' anchor points. Collective; every rank passes the same values.
  void partition_over(std::vector<double> x, std::vector<double> y, double r_max, const std::vector<double>& wall_x,
                      const std::vector<double>& wall_y);
  /// partition_over the centres of `disks` (a scene's disks or a checkpoint's records) and the
  /// anchors of `walls` (each with px, py), from copies that are gone when it returns; the disks'
  /// sums as well. Collective; every rank passes the same disks and walls.
  template <class Disks, class Walls>
  DiskSums partition_disks(const Disks& disks, const Walls& walls) {
    DiskSums sums;
    std::vector<double> x, y, wx, wy;
    x.reserve(disks.size() + walls.size());
    y.reserve(disks.size() + walls.size());
    for (const auto& d : disks) {
      const auto [dx, dy, dr] = shape_of(d);
      x.push_back(dx);
      y.push_back(dy);
      sums.add(dr);
    }
    for (const auto& w : walls) {
      wx.push_back(w.px);
      wy.push_back(w.py);
    }
    partition_over(std::move(x), std::move(y), sums.r_max, wx, wy);
    return sums;
  }
  /// What follows from the disks and walls once they are in place: the wall box, the sum of disk
  /// areas, mean and smallest diameter (exact sums: the same from any source order), the traced
  /// ids.
  void derive_run_constants(const DiskSums& disks);
  /// Frees the scene's (or the generated specimen's) list of disks: the engine holds them.
  void release_scene_disks();
  void set_traced_ids();
  /// Runs f on rank 0 and rethrows its error on every rank, so that a failure there cannot
  /// leave the other ranks waiting in a collective call. Collective.
  void on_root(const std::function<void()>& f) const;
  /// Refuses an --out folder that does not hold the checkpoint's run, or whose outputs are
  /// shorter than the checkpoint records, before any file is changed. Rank 0.
  void check_run_folder(const Checkpoint& ck, const RunOptions& opt) const;
  static void install_stop_handlers();
  static int stop_signal();
  /// A row of stages.csv; `shear`, for a biaxial stage, its quasi-static measures.
  void record_stage(std::size_t index, const StageSpec& g, double target, const ShearStats* shear = nullptr);
  /// The end of a biaxial stage: its quasi-static measures on the terminal, and a warning when
  /// they leave what the stage asks for (stress_tol, unbalanced_tol).
  void report_shear(const StageSpec& g) const;
  /// The larger relative difference between the contacts' (Love-Weber) and the walls' normal
  /// stresses, xx and yy (needs a box of walls).
  [[nodiscard]] double stress_mismatch(const Stats& st) const;
  /// A stage that did not reach equilibrium at `target` (Pa), its largest relative stress error
  /// `worst`. \throws StageError
  [[noreturn]] void stage_failed(const StageSpec& g, double target, double worst, double unbalanced, double mismatch);
  std::string history_row(std::int64_t step, const Stats& st);
  [[nodiscard]] Macroscopic macroscopic() const;
  [[nodiscard]] Coordination coordination(const Stats& st) const;
  /// The progress line of the run's step.
  void show_progress();
  /// Stops every rank together on a failed numerical check (collective; throws DivergedError).
  [[noreturn]] void diverged(const std::string& check);
  void write_history(std::int64_t step, const Stats& st);
  /// The numerical checks of an output step: stops the run on a non-finite energy or an overlap
  /// beyond half the smallest diameter (DivergedError); warns once when the largest overlap
  /// passes 5 % of it, and once when dt exceeds the contact network's bound. Collective.
  void check_stats(const Stats& st);
  void write_traces(std::int64_t step);
  void flush_events();
  void write_final_state(const std::string& path);

  Scene scene_;  ///< without its disks once they are in the engine (release_scene_disks)
  const Comm& comm_;
  Engine engine_;
  Domain domain_;
  CsvFile history_, particles_, pairs_, breakage_, stages_;
  std::string out_dir_;
  bool created_out_ = false;  ///< rank 0: this run created the --out folder
  bool quiet_ = false;
  StepTimes step_times_;        ///< rank 0's view of the steps' communication (summary.json)
  ProgressLine progress_;       ///< rank 0's progress line (RunOptions::progress)
  GeneratedSpecimen specimen_;  ///< the generated specimen, if the scene asks for one
  std::int64_t step_ = 0;
  std::int64_t last_history_step_ = -1;
  bool traces_ = false;
  /// The specimen's boundary (the box of four walls), or null for a scene without one.
  std::unique_ptr<Boundary> boundary_;
  bool box_every_step_ = false;
  bool affine_damping_ = false;  ///< the stage's local damping is measured from the box's deformation
  bool overlap_warned_ = false;  ///< the overlap warning has been printed
  bool bound_warned_ = false;    ///< the network time-step warning has been printed
  double dt_bound_min_ = std::numeric_limits<double>::infinity();  ///< smallest Stats::dt_bound seen, s
  double solid_area_ = 0;                                          ///< sum of disk areas, m^2
  double d_mean_ = 0, d_min_ = 0;                                  ///< mean and smallest diameter, m
  double strain_rate_ = 0;                                         ///< current axial strain rate (biaxial), 1/s
  ShearStats shear_;               ///< the current biaxial stage's quasi-static measures
  std::int64_t bonds_formed_ = 0;  ///< N_0 over all ranks

  /// Saves or restores the driver's state (everything a checkpoint holds besides the engine and
  /// the output lengths); reading, the list of snapshot strains the checkpoint was written with
  /// goes to *snapshot_strains.
  void archive(StateArchive& a, std::vector<double>* snapshot_strains = nullptr);
  /// The parts of the model a stage sets (friction, local damping, strengths, rotation).
  static void archive_model(StateArchive& a, ModelParams& m);
  StageCursor cursor_;
  std::int64_t resumed_stage_ = -1;
  bool resumed_started_ = false;
  bool stop_requested_ = false, checkpoint_due_ = false;
  std::chrono::steady_clock::time_point last_checkpoint_time_;
  std::size_t next_snapshot_strain_ = 0;
  double checkpoint_seconds_ = 0;  ///< wall time spent writing checkpoints, s
  std::int64_t checkpoints_written_ = 0;
  double restart_seconds_ = 0;            ///< wall time of reading the checkpoint and rebuilding the state, s
  double snapshot_seconds_ = 0;           ///< wall time spent writing snapshots, s
  std::vector<SnapshotEntry> snapshots_;  ///< the snapshots written, for the XDMF index

  std::vector<Gid> traced_ids_;  ///< particles whose state rank 0 needs for traces
  /// A break event with the macroscopic state of its step (from the walls), for breakage.csv.
  struct EventRow {
    BreakEvent ev;
    double eps_a, p, q;
    friend bool operator<(const EventRow& a, const EventRow& b) { return a.ev < b.ev; }
  };
  std::vector<EventRow> pending_events_;  ///< this rank's break events not yet written
};

}  // namespace bdem
