/// \file consolidate.cpp
/// Consolidation: every wall servoed to its axis' stress (stress_x, stress_y) until equilibrium.
#include "drivers/stages/stage.hpp"

namespace bdem {

void run_consolidate(StageContext& c) {
  const double target[2] = {c.stage.stress_x, c.stage.stress_y};
  equilibrate(c, target, c.stage.stress_y, static_cast<std::int64_t>(c.index) + 1, 0);
}

}  // namespace bdem
