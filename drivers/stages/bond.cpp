/// \file bond.cpp
/// Bonding: every touching pair bonded at once (the study's cementation of the consolidated
/// specimen), with the stage's strengths R_t, R_s if it sets them.
#include "drivers/stages/stage.hpp"

namespace bdem {

void run_stage(StageContext& c, const stage::Bond& k) {
  Engine& e = c.engine;
  if (k.Rt > 0) {
    e.model.bond.Rt = k.Rt;
    e.model.bond.Rs = k.Rs;
    e.configure(e.model);
  }
  e.form_touching_bonds();
  c.count_bonds_formed();
  e.compute_forces(0.0, c.step_number());  // same positions: forces now include the bond law
  c.record(e.model.bond.Rt, nullptr);
  c.reached(static_cast<std::int64_t>(c.index) + 1, 0);
}

}  // namespace bdem
