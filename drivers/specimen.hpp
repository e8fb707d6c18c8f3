#pragma once
/// \file specimen.hpp
/// Generation of a specimen by multi-layer undercompaction (core/specimen.hpp), with bdem's
/// own engine on one rank. Every rank generates the same specimen (same inputs, same serial
/// arithmetic), so the specimen does not depend on the rank count.
#include <functional>
#include <string>
#include <vector>

#include "core/engine.hpp"
#include "core/specimen.hpp"
#include "io/scene.hpp"

namespace bdem {

struct GeneratedSpecimen {
  std::vector<ParticleSpec> particles;   ///< at rest, ids 1..N
  double width = 0, height = 0;          ///< box, m
  std::vector<double> layer_void_ratio;  ///< e of each of the n horizontal bands of equal height
  double void_ratio = 0;                 ///< e of the whole box
  double coordination = 0;               ///< 2 N_c / N at the end
  std::int64_t steps = 0;                ///< steps the generation took
};

/// Runs the undercompaction method. `model` gives the material, the time step and the skin.
/// `poll`, if given, is called every 1,000 steps with where the generation is ("layer 2 of 5,
/// generation step 41000"); it may throw to give the generation up (a stop signal), so that a
/// stop during a long generation does not wait for its end.
/// \throws SceneError if the target void ratio cannot be reached (the packing jams first)
GeneratedSpecimen generate_ucm(const SpecimenSpec& spec, const ModelParams& model, double wall_kn,
                               const std::function<void(const std::string& where)>& poll = {});

}  // namespace bdem
