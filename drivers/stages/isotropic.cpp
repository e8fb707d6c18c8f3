/// \file isotropic.cpp
/// Isotropic compression: equilibrium at each of the stage's pressures in turn (a checkpoint
/// inside the stage resumes at the pressure under way, StageCursor::pressure).
#include "drivers/stages/stage.hpp"

namespace bdem {

void run_stage(StageContext& c, const stage::Isotropic& k) {
  const auto& pressures = k.pressures;
  const auto index = static_cast<std::int64_t>(c.index);
  for (auto i = static_cast<std::size_t>(c.cursor.pressure); i < pressures.size(); ++i) {
    const double p = pressures[i];
    const double target[2] = {p, p};
    const bool last = i + 1 == pressures.size();
    equilibrate(c, target, p, last ? index + 1 : index, last ? 0 : static_cast<std::int64_t>(i + 1));
  }
}

}  // namespace bdem
