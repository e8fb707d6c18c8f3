/// \file run.cpp
/// A stage of a fixed number of steps with the walls as they are.
#include "drivers/stages/stage.hpp"

namespace bdem {

void run_stage(StageContext& c, const stage::Run& k) {
  const std::int64_t steps = k.steps;
  for (std::int64_t n = c.cursor.steps + 1; n <= steps; ++n) {
    c.step();
    c.cursor.steps = n;
    if (n < steps) c.poll();
  }
  c.record(0.0, nullptr);
  c.reached(static_cast<std::int64_t>(c.index) + 1, 0);
}

}  // namespace bdem
