#pragma once
/// \file scene.hpp
/// A scene: what one bdem run simulates, parsed from TOML and validated before anything runs.
///
/// Every key is documented in docs/scene-format.md. Errors are reported as SceneError with a
/// single line "FILE:LINE: KEY: what was expected".
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "core/engine.hpp"
#include "core/grading.hpp"
#include "core/timestep.hpp"
#include "parallel/domain_options.hpp"

namespace bdem {

/// Bad input: the message is one line that names the file, line and key. Control characters
/// (a newline inside a user's string, say) are escaped, so what() is always a single line.
class SceneError : public std::runtime_error {
 public:
  explicit SceneError(const std::string& what);
  explicit SceneError(const char* what);
  /// `text` with newlines, tabs and other control characters written as \n, \t, \xNN.
  static std::string one_line(const std::string& text);
};

struct ParticleSpec {
  Gid id = 0;
  double x = 0, y = 0, r = 0;
  double vx = 0, vy = 0, w = 0;
  Motion motion = Motion::Free;
  TypeId type = 0;  ///< index of its type in ModelParams::types (0: the first, [material])
};

struct WallSpec {
  std::string name;
  double px = 0, py = 0, nx = 0, ny = 1, vx = 0, vy = 0, kn = 0;
  bool encloses = true;  ///< every particle centre must lie on the normal's side
  double mu = 0;         ///< friction coefficient (0: frictionless)
  double ks = 0;         ///< shear stiffness of a frictional wall, N/m
};

/// [parallel]: the domain decomposition's settings and the engine's lane width; they never
/// change a result, only how fast it comes.
struct ParallelSettings : DomainOptions {
  /// Evaluate the contact laws, kick and drift eight at a time where the build allows
  /// (Engine::simd); false: one at a time. The same bits either way.
  bool simd = true;
};

/// The kinds of load stage (docs/physics.md §6), each with only its own keys. A kind is one
/// alternative of StageSpec::Params: its struct here (with `name`, the word a scene writes, and
/// `servo`, whether the box's walls are servo-controlled), its rules (`rules<K>`) and keys in
/// io/scene/stages.cpp, its loop in drivers/stages/<name>.cpp (declared in drivers/stages/stage.hpp),
/// and its word in docs/scene-format.md (drivers/stages/stage.hpp lists the same).
namespace stage {
/// Consolidation: every wall servo-controlled to its target until equilibrium.
struct Consolidate {
  static constexpr const char* name = "consolidate";
  static constexpr bool servo = true;
  double stress_x = 0, stress_y = 0;  ///< targets of the side and of the bottom and top walls, Pa
};
/// Bonding: every touching pair bonded at once.
struct Bond {
  static constexpr const char* name = "bond";
  static constexpr bool servo = false;
  double Rt = -1, Rs = -1;  ///< strengths of the bonds formed, N; < 0 keeps [bond]'s
};
/// Isotropic compression: equilibrium at each pressure in turn.
struct Isotropic {
  static constexpr const char* name = "isotropic";
  static constexpr bool servo = true;
  std::vector<double> pressures;  ///< targets in order (loading, unloading, reloading), Pa
};
/// Biaxial compression: the platens close at a constant axial strain rate while the side walls
/// hold the confining stress.
struct Biaxial {
  static constexpr const char* name = "biaxial";
  static constexpr bool servo = true;
  double confining = 0;     ///< sigma_2 held by the side walls, Pa
  double strain_rate = 0;   ///< axial strain rate, 1/s (0: from inertial)
  double inertial = 0;      ///< target inertial number I = eps_dot d sqrt(rho/p)
  double axial_strain = 0;  ///< the stage ends at this axial strain
  /// axial strain over which the axial walls' speed grows linearly from 0 to full (0: full speed
  /// from the first step)
  double ramp_strain = 0;
};
/// A fixed number of steps with the walls as they are.
struct Run {
  static constexpr const char* name = "run";
  static constexpr bool servo = false;
  std::int64_t steps = 0;  ///< number of steps
};
}  // namespace stage

/// One load stage of the test programme (docs/physics.md §6), run in scene order: its kind with
/// the kind's own keys (`params`), and the keys every kind, or several, share.
struct StageSpec {
  using Params = std::variant<stage::Consolidate, stage::Bond, stage::Isotropic, stage::Biaxial, stage::Run>;
  Params params = stage::Run{};
  std::string name;   ///< for messages and stages.csv; defaults to the kind
  std::string where;  ///< FILE:LINE of the stage, for messages
  // Equilibrium and servo control (consolidate, isotropic; the servo also in biaxial).
  /// |sigma_wall - target| / target at equilibrium; biaxial: the largest rms error of the side
  /// walls' stress over the stage that counts as quasi-static (default 0.02)
  double stress_tol = 0.01;
  /// unbalanced-force ratio at equilibrium; biaxial: its largest mean over the stage that counts
  /// as quasi-static
  double unbalanced_tol = 0.005;
  /// |sigma_contacts - sigma_walls| / sigma_walls (xx and yy) at equilibrium: the walls' stress
  /// has reached the inside of the specimen
  double balance_tol = 0.2;
  double servo_gain = 0.3;           ///< alpha: the stress error shrinks by (1 - alpha) a step
  double max_wall_speed = 0;         ///< m/s cap of a servo wall; 0: 1e-4 d_min per step
  std::int64_t check_every = 100;    ///< steps between equilibrium checks
  std::int64_t max_steps = 5000000;  ///< a stage that has not converged by then stops the run
  bool zero_strain = false;          ///< strains are measured from the start of this stage
  double local_damping = 0.7;        ///< Cundall alpha during the stage (quasi-static stages)
  double global_damping = 0.0;       ///< global damping c during the stage, 1/s ([damping] global unless set)
  double friction = 0.2;             ///< mu of unbonded contacts during the stage (material.mu unless set)
  double rolling_friction = 0.0;     ///< mu_r of unbonded contacts during the stage (material's unless set)
  bool rotation = true;              ///< false: disks do not turn during the stage (spins held at 0)
  /// Local damping measures velocities from the box's homogeneous deformation (true; default for
  /// biaxial stages) or from rest (false).
  bool affine_damping = false;
  /// The servo moves each pair of facing walls together about its fixed centre (true; default for
  /// biaxial stages) or each wall on its own (false; drivers/servo.hpp).
  bool paired_walls = false;

  /// The kind's parameters if the stage is of kind K, else null.
  template <class K>
  [[nodiscard]] const K* as() const {
    return std::get_if<K>(&params);
  }
  /// The word a scene writes for the stage's kind ("consolidate").
  [[nodiscard]] const char* kind_name() const {
    return std::visit([](const auto& k) { return std::remove_cvref_t<decltype(k)>::name; }, params);
  }
  /// The stage's walls are servo-controlled.
  [[nodiscard]] bool servo() const {
    return std::visit([](const auto& k) { return std::remove_cvref_t<decltype(k)>::servo; }, params);
  }
};

/// [start]: a run that begins at the end of a stage of another run of the same preparation (the
/// same scene up to and including that stage), from that run's checkpoint, with that run's
/// outputs up to there: so that several tests share one specimen and give, byte for byte, what
/// each scene gives run from its beginning (docs/restart.md).
struct StartSpec {
  std::string from;       ///< the other run's output folder
  std::size_t after = 0;  ///< index of the stage (in this scene) whose end the run starts from
};

struct Scene {
  std::string path;      ///< file the scene came from
  std::string resolved;  ///< the resolved scene as TOML (after --set), for provenance

  ModelParams model;       ///< model.dt is the resolved time step
  double dt_factor = 0.2;  ///< dt = dt_factor * critical, when dt is not given
  bool dt_given = false;
  CriticalStep critical;        ///< estimate of the critical step
  bool bonds_possible = false;  ///< the scene forms bonds (listed or from contacts)
  std::int64_t steps = 0;       ///< steps to run
  /// [run] rebuild_frame: "box" (true) measures the disks' drift for the neighbour-list rebuild
  /// from the deformation of the scene's box of four walls, if it has one (Engine::set_rebuild_box);
  /// "absolute" from rest.
  bool rebuild_box = true;

  std::vector<ParticleSpec> particles;
  std::vector<WallSpec> walls;
  std::vector<PairKey> bond_pairs;      ///< bonds listed in the scene
  std::vector<std::string> type_names;  ///< the names of [[types]], by type index (empty: none given)
  bool bond_all_contacts = false;       ///< bond every contact of the initial state

  std::int64_t output_every = 100;   ///< history.csv row interval, steps
  std::int64_t trace_every = 0;      ///< trace interval (defaults to output_every)
  std::vector<Gid> trace_particles;  ///< particles.csv
  std::vector<PairKey> trace_pairs;  ///< pairs.csv
  bool final_state = false;          ///< write final.csv (every particle, by id) at the end
  /// HDF5 snapshots (docs/snapshots.md): every N steps (0: none), at the end of every stage, and
  /// where a biaxial stage passes these axial strains.
  std::int64_t snapshot_every = 0;
  bool snapshot_stage_end = false;
  std::vector<double> snapshot_strains;

  /// Checkpoints (docs/restart.md): every N steps (0: none), every T seconds of wall time (0:
  /// none), at the end of every stage (and of every pressure of an isotropic stage); the newest
  /// `keep` are kept.
  struct Checkpointing {
    std::int64_t every = 0;
    double seconds = 3600;
    bool stage_end = true;
    std::int64_t keep = 2;
  } checkpoint;

  ParallelSettings parallel;

  std::vector<StageSpec> stages;   ///< load stages; when given, [run] has no steps or duration
  std::optional<StartSpec> start;  ///< [start], if the run begins where another ended a stage

  /// A specimen to generate (multi-layer undercompaction or radius expansion) instead of listed
  /// particles; `particles` is then empty (the run generates the disks).
  std::optional<SpecimenSpec> specimen;
  /// "FILE:LINE: KEY" of what sets the number of disks (specimen.count, packing.file or
  /// particles), for messages about the run's size.
  std::string count_at;

  /// Disks of the run: the listed ones, or the specimen's count.
  [[nodiscard]] std::size_t particle_count() const {
    return specimen ? static_cast<std::size_t>(specimen->count) : particles.size();
  }
};

/// Parses and validates a scene file. `overrides` are "dotted.key=value" assignments applied
/// before validation (value in TOML syntax; a bare word is taken as a string). An override of
/// run.steps or run.duration replaces the other one given in the file; so do run.dt and
/// run.dt_factor. Unknown keys are refused before any value is checked.
/// \throws SceneError on any bad input
/// \param allow_unstable_dt accept a run.dt above the critical step (for stability studies)
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides = {},
                 bool allow_unstable_dt = false);

/// Every key the scene format accepts, table by table: "" is the top level, "particles[]",
/// "walls[]" and "stages[]" the entries of those arrays, any other name a table ("run" is [run]).
std::vector<std::pair<std::string, std::vector<std::string>>> scene_keys();

/// One key of the scene format as docs/scene-format.md documents it (the row of its table).
struct SceneKeyDoc {
  std::string key;
  std::string type;                ///< keys of the top level: "table" or "array of tables"; else ""
  std::string unit;                ///< "" for a value without a unit
  std::string default_text;        ///< the default: a value in TOML syntax, or its rule in words
  std::string summary;             ///< one line; the docs' description of the key starts with it
  std::vector<std::string> words;  ///< a key that takes one of some words: the words
};

/// The keys of scene_keys() with what the docs say of each, table by table, in the same order.
std::vector<std::pair<std::string, std::vector<SceneKeyDoc>>> scene_key_docs();

/// The engine's wall for a scene's wall (at rest where the scene gives no velocity).
inline Wall to_wall(const WallSpec& w) {
  Wall wall;
  wall.name = w.name;
  wall.px = w.px;
  wall.py = w.py;
  wall.nx = w.nx;
  wall.ny = w.ny;
  wall.vx = w.vx;
  wall.vy = w.vy;
  wall.kn = w.kn;
  wall.mu = w.mu;
  wall.ks = w.ks;
  return wall;
}

/// How two resolved scenes (Scene::resolved) differ: the first dotted key that differs outside
/// [output], [checkpoint] and [parallel] (a change of the physics or the protocol), and the first
/// that differs inside them (a change that leaves the results alone). Empty: no such difference.
struct SceneChange {
  std::string unsafe, safe;
};
SceneChange compare_scenes(const std::string& a, const std::string& b);

/// The first dotted key in which two resolved scenes differ as far as the outputs of their first
/// `stages` stages go: everything outside [start], [checkpoint], [parallel] and
/// output.snapshot_strains (used by biaxial stages only, which a preparation does not end in),
/// with only the first `stages` entries of [[stages]]. Empty: the first `stages` stages of both
/// give the same outputs.
std::string prefix_difference(const std::string& source, const std::string& target, std::size_t stages);

/// Multi-line, human-readable listing of the resolved parameters (bdem check).
std::string describe(const Scene& s);

}  // namespace bdem
