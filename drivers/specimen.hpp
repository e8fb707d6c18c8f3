#pragma once
/// \file specimen.hpp
/// Generation of a specimen (core/grading.hpp). Undercompaction runs bdem's own engine on one
/// rank; every rank generates the same specimen (same inputs, same serial arithmetic), so the
/// specimen does not depend on the rank count. Radius expansion places the disks here (the same on
/// every rank) and grows them in the decomposed step loop (Simulation), which is rank-count
/// independent by construction.
#include <functional>
#include <string>
#include <vector>

#include "core/engine.hpp"
#include "core/grading.hpp"
#include "io/scene.hpp"

namespace bdem {

struct GeneratedSpecimen {
  std::vector<ParticleSpec> particles;   ///< at rest, ids 1..N
  double width = 0, height = 0;          ///< box, m
  std::vector<double> layer_void_ratio;  ///< e of each of the n horizontal bands of equal height
  /// e of each of the n bands of the interior, the box shrunk by `interior_trim` on every side
  /// (for_each_interior_band_area, core/grading.hpp)
  std::vector<double> interior_void_ratio;
  double interior_trim = 0;  ///< m: two of the grading's largest diameters
  double void_ratio = 0;     ///< e of the whole box
  double coordination = 0;   ///< 2 N_c / N at the end
  std::int64_t steps = 0;    ///< steps the generation took
  double start_scale = 1.0;  ///< expansion: the disks are placed at this fraction of r
  /// Undercompaction: the friction the last layer was compacted at when the generation's jammed
  /// (generate_ucm), or -1 (it did not).
  double last_layer_friction = -1.0;
};

/// The model of a generation: the run's material and time step, the generation's friction and
/// rotation, no gravity, and local damping 0.7 (the preparation is quasi-static: damp it hard).
ModelParams generation_model(const ModelParams& model, const SpecimenSpec& spec);

/// Radius expansion, first part: the disks of the grading placed by random sequential addition in
/// the final box at expansion_start_scale(spec) of their radii, without overlap. `particles`
/// hold the full radii; ids follow space (bands of one largest diameter from the bottom, by x in a
/// band), so that neighbours in the store are neighbours in the box at any specimen size.
/// \throws SceneError if the disks cannot be placed at that area fraction (start_fraction too high)
GeneratedSpecimen place_expansion(const SpecimenSpec& spec);

/// Runs the undercompaction method. `model` gives the material, the time step and the skin.
/// `poll`, if given, is called every 1,000 steps with where the generation is ("layer 2 of 5,
/// generation step 41000"); it may throw to give the generation up (a stop signal), so that a
/// stop during a long generation does not wait for its end.
/// \throws SceneError if the target void ratio cannot be reached (the packing jams first)
GeneratedSpecimen generate_ucm(const SpecimenSpec& spec, const ModelParams& model, double wall_kn,
                               const std::function<void(const std::string& where)>& poll = {});

}  // namespace bdem
