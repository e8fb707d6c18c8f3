#include <stdexcept>
#include <variant>

#include "drivers/stages/stage.hpp"

namespace bdem {

void StageCursor::archive(StateArchive& a) {
  a.field("cursor.stage", stage);
  a.field("cursor.pressure", pressure);
  a.field("cursor.steps", steps);
  a.field("cursor.started", started);
  a.field("cursor.start_height", start_height);
  a.field("cursor.side_speed_cap", side_speed_cap);
}

Boundary& StageContext::boundary() const {
  if (!boundary_) throw std::logic_error("a stage that needs a boundary in a scene without one");
  return *boundary_;
}

void run_stage_kind(StageContext& c) {
  std::visit([&c](const auto& kind) { run_stage(c, kind); }, c.stage.params);
}

}  // namespace bdem
