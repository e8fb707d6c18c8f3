#pragma once
/// \file stage.hpp
/// The protocol's stages, one file each (drivers/stages/<kind>.cpp): a stage kind is a function
/// over a StageContext, which is all of the run a stage sees (the engine, the specimen's boundary
/// with its measures and servo, the protocol cursor, and the run's step, statistics and records as
/// calls). A new kind is its parameters' struct, an alternative of StageSpec::Params
/// (io/scene.hpp), its rules (`rules<K>`) and keys (io/scene/stages.cpp), its run_stage overload
/// declared here and defined in its file (listed in drivers/CMakeLists.txt), and its word in the
/// `kind` row of docs/scene-format.md (the docs test checks it).
///
/// Sign conventions: stresses are > 0 in compression, Pa; the axial strain eps_a = (h0 - h) / h0
/// (> 0 shortening) from the boundary's strain reference (Boundary::eps_a); speeds in m/s along +x, +y.
#include <cstdint>
#include <string>

#include "core/engine.hpp"
#include "drivers/run_state.hpp"
#include "io/scene.hpp"

namespace bdem {

class Boundary;
struct ShearStats;
struct Stats;

/// Where the protocol is, for a checkpoint to resume at (saved by name, StageCursor::archive).
struct StageCursor {
  std::int64_t stage = 0;     ///< index of the stage under way
  std::int64_t pressure = 0;  ///< isotropic: index of the pressure under way
  std::int64_t steps = 0;     ///< steps done in the current loop (the stage's, or its pressure's)
  bool started = false;       ///< the stage's set-up has run (a resumed stage skips it)
  double start_height = 0;    ///< biaxial: height of the box at the stage's start, m
  double side_speed_cap = 0;  ///< biaxial: cap of the side walls' speed, m/s
  void archive(StateArchive& a);
};

/// What a stage's loop reaches of the run. The driver (Simulation) implements the calls; the data
/// members are its state, which the stage reads and advances. Every call is collective: every rank
/// runs the same stage loop and makes the same calls at the same steps.
class StageContext {
 public:
  StageContext(const Scene& scene, const StageSpec& stage, std::size_t index, bool resume, Engine& engine,
               Boundary* boundary, StageCursor& cursor, ShearStats& shear)
      : scene(scene),
        stage(stage),
        index(index),
        resume(resume),
        engine(engine),
        cursor(cursor),
        shear(shear),
        boundary_(boundary) {}
  StageContext(const StageContext&) = delete;
  StageContext& operator=(const StageContext&) = delete;
  virtual ~StageContext() = default;

  const Scene& scene;
  const StageSpec& stage;
  const std::size_t index;  ///< of the stage in scene.stages
  const bool resume;        ///< continued from a checkpoint inside this stage (its set-up has run)
  Engine& engine;
  StageCursor& cursor;
  ShearStats& shear;  ///< a biaxial stage's quasi-static measures

  /// The stage's wall-speed cap: max_wall_speed, or 1e-4 d_min per step, m/s.
  [[nodiscard]] virtual double wall_speed_cap() const = 0;
  [[nodiscard]] virtual double d_mean() const = 0;  ///< mean disk diameter, m
  [[nodiscard]] virtual bool root() const = 0;      ///< this rank writes the terminal lines
  [[nodiscard]] virtual const std::string& out_dir() const = 0;
  [[nodiscard]] virtual std::int64_t step_number() const = 0;  ///< steps done since the run began
  /// The axial strain rate of a biaxial stage (history.csv and the progress line read it), 1/s.
  virtual void set_strain_rate(double rate) = 0;
  [[nodiscard]] virtual double strain_rate() const = 0;

  /// The specimen's boundary: its sizes and stresses, measured after every step, and its servo.
  /// \throws std::logic_error in a scene without one (the scene's checks refuse a stage that
  ///         needs it there)
  [[nodiscard]] Boundary& boundary() const;

  /// One time step with its outputs at their intervals (history, snapshots, checkpoints due).
  virtual void step() = 0;
  /// The run's statistics now, without the contact network's time-step bound.
  virtual Stats stats() = 0;
  /// The larger relative difference of the contacts' and the walls' normal stresses, xx and yy.
  [[nodiscard]] virtual double stress_mismatch(const Stats& st) const = 0;
  /// End of a loop iteration: timed checkpoints and stop requests.
  virtual void poll() = 0;
  /// A snapshot now (snapshot_strains).
  virtual void snapshot() = 0;
  /// If the next of the scene's snapshot strains is at most eps_a, advances past it and returns true.
  virtual bool snapshot_strain_passed(double eps_a) = 0;
  /// The bonds the bond stage formed, summed over ranks, as the run's N_0.
  virtual void count_bonds_formed() = 0;
  /// The stage's row of stages.csv (`target` its target value; `shear` a biaxial stage's measures).
  virtual void record(double target, const ShearStats* shear) = 0;
  /// The protocol has reached (next_stage, next_sub): stage-end snapshot and checkpoint.
  virtual void reached(std::int64_t next_stage, std::int64_t next_sub) = 0;
  /// A stage that did not reach equilibrium within max_steps at `target` (Pa), with the largest
  /// relative stress error `stress_error` of the boundary's parts. \throws StageError
  [[noreturn]] virtual void failed(double target, double stress_error, double unbalanced, double mismatch) = 0;
  /// A biaxial stage's quasi-static measures on the terminal (a warning when out of its tolerances).
  virtual void report_shear() = 0;

 private:
  Boundary* boundary_;
};

/// Runs the stage `c.stage` from `c.cursor` to its end. Collective.
void run_stage_kind(StageContext& c);

/// The loop of one kind of stage (drivers/stages/<kind>.cpp), `kind` the stage's parameters of
/// that kind (c.stage.params): one overload per alternative of StageSpec::Params.
void run_stage(StageContext& c, const stage::Consolidate& kind);
void run_stage(StageContext& c, const stage::Bond& kind);
void run_stage(StageContext& c, const stage::Isotropic& kind);
void run_stage(StageContext& c, const stage::Biaxial& kind);
void run_stage(StageContext& c, const stage::Run& kind);

/// Consolidation and isotropic compression: servo every wall towards `target` (x, y; Pa) until
/// the stresses, the unbalanced-force ratio and the contacts' stress meet the stage's tolerances
/// (docs/physics.md §6); then records the stage with `report` and reaches (next_stage, next_sub).
/// \throws StageError past the stage's max_steps
void equilibrate(StageContext& c, const double target[2], double report, std::int64_t next_stage,
                 std::int64_t next_sub);

}  // namespace bdem
