#include "drivers/boundary.hpp"
#include "drivers/simulation.hpp"
#include "drivers/stages/stage.hpp"

namespace bdem {

void equilibrate(StageContext& c, const double target[2], double report, std::int64_t next_stage,
                 std::int64_t next_sub) {
  const StageSpec& g = c.stage;
  const bool both[2] = {true, true};
  Boundary& boundary = c.boundary();
  for (std::int64_t n = c.cursor.steps + 1;; ++n) {
    boundary.servo(target, both, g.paired_walls, g.servo_gain, c.wall_speed_cap());
    c.step();
    c.cursor.steps = n;
    if (n % g.check_every == 0) {
      const Stats st = c.stats();
      bool ok = st.unbalanced <= g.unbalanced_tol && boundary.stresses_within(target, g.stress_tol);
      // The contacts' (Love-Weber) stress must agree with the walls' as well (docs/physics.md
      // §5: at equilibrium the two agree). The unbalanced-force ratio is a mean over all disks:
      // in a large specimen it is small while the inside, at rest, has not yet taken up the
      // walls' stress (docs/scene-format.md, "balance_tol").
      const double mismatch = c.stress_mismatch(st);
      ok = ok && mismatch <= g.balance_tol;
      if (ok) break;
      if (n >= g.max_steps) {
        boundary.stop();
        c.failed(report, boundary.largest_stress_error(target), st.unbalanced, mismatch);
      }
    }
    c.poll();
  }
  boundary.stop();
  c.record(report, nullptr);
  c.reached(next_stage, next_sub);
}

}  // namespace bdem
