/// \file consolidate.cpp
/// Consolidation: every wall servoed to its axis' stress (stress_x, stress_y) until equilibrium.
#include "drivers/stages/stage.hpp"

namespace bdem {

void run_stage(StageContext& c, const stage::Consolidate& k) {
  const double target[2] = {k.stress_x, k.stress_y};
  equilibrate(c, target, k.stress_y, static_cast<std::int64_t>(c.index) + 1, 0);
}

}  // namespace bdem
