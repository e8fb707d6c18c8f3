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

void run_stage_kind(StageContext& c) {
  using K = StageSpec::Kind;
  switch (c.stage.kind) {
    case K::Consolidate:
      return run_consolidate(c);
    case K::Bond:
      return run_bond(c);
    case K::Isotropic:
      return run_isotropic(c);
    case K::Biaxial:
      return run_biaxial(c);
    case K::Run:
      return run_steps(c);
  }
}

}  // namespace bdem
