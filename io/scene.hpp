#pragma once
/// \file scene.hpp
/// A scene: what one bdem run simulates, parsed from TOML and validated before anything runs.
///
/// Every key is documented in docs/scene-format.md. Errors are reported as SceneError with a
/// single line "FILE:LINE: KEY: what was expected".
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/engine.hpp"
#include "core/timestep.hpp"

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
};

struct WallSpec {
  std::string name;
  double px = 0, py = 0, nx = 0, ny = 1, vx = 0, vy = 0, kn = 0;
  bool encloses = true;  ///< every particle centre must lie on the normal's side
};

/// Domain-decomposition settings; they never change a result, only how fast it comes.
struct ParallelSettings {
  bool repartition = true;   ///< re-partition when imbalanced or when the specimen outgrows the grid
  double imbalance = 1.10;   ///< threshold of max/mean owned particles per rank
  int blocks_per_rank = 64;  ///< target number of partition blocks per rank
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

  std::vector<ParticleSpec> particles;
  std::vector<WallSpec> walls;
  std::vector<PairKey> bond_pairs;  ///< bonds listed in the scene
  bool bond_all_contacts = false;   ///< bond every contact of the initial state

  std::int64_t output_every = 100;   ///< history.csv row interval, steps
  std::int64_t trace_every = 0;      ///< trace interval (defaults to output_every)
  std::vector<Gid> trace_particles;  ///< particles.csv
  std::vector<PairKey> trace_pairs;  ///< pairs.csv
  bool final_state = false;          ///< write final.csv (every particle, by id) at the end

  ParallelSettings parallel;
};

/// Parses and validates a scene file. `overrides` are "dotted.key=value" assignments applied
/// before validation (value in TOML syntax; a bare word is taken as a string). An override of
/// run.steps or run.duration replaces the other one given in the file; so do run.dt and
/// run.dt_factor. Unknown keys are refused before any value is checked.
/// \throws SceneError on any bad input
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides = {});

/// Every key the scene format accepts, table by table: "" is the top level, "particles[]" and
/// "walls[]" the entries of those arrays, any other name a table ("run" is [run]).
std::vector<std::pair<std::string, std::vector<std::string>>> scene_keys();

/// Multi-line, human-readable listing of the resolved parameters (bdem check).
std::string describe(const Scene& s);

}  // namespace bdem
