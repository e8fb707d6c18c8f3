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

/// Bad input: the message is one line that names the file, line and key.
class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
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
};

/// Parses and validates a scene file. `overrides` are "dotted.key=value" assignments applied
/// before validation (value in TOML syntax; a bare word is taken as a string).
/// \throws SceneError on any bad input
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides = {});

/// Multi-line, human-readable listing of the resolved parameters (bdem check).
std::string describe(const Scene& s);

}  // namespace bdem
