#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "drivers/simulation.hpp"
#include "drivers/stages/stage.hpp"

namespace bdem {

void equilibrate(StageContext& c, const double target[2], double report, std::int64_t next_stage,
                 std::int64_t next_sub) {
  const StageSpec& g = c.stage;
  const bool both[2] = {true, true};
  const double wall_target[4] = {target[0], target[0], target[1], target[1]};
  for (std::int64_t n = c.cursor.steps + 1;; ++n) {
    c.servo(target, both, g.paired_walls, g.servo_gain, c.wall_speed_cap());
    c.step();
    c.cursor.steps = n;
    if (n % g.check_every == 0) {
      const Stats st = c.stats();
      bool ok = st.unbalanced <= g.unbalanced_tol;
      for (int k = 0; k < 4; ++k)
        ok = ok && std::fabs(c.box.sigma[k] - wall_target[k]) <= g.stress_tol * wall_target[k];
      // The contacts' (Love-Weber) stress must agree with the walls' as well (docs/physics.md
      // §5: at equilibrium the two agree). The unbalanced-force ratio is a mean over all disks:
      // in a large specimen it is small while the inside, at rest, has not yet taken up the
      // walls' stress (docs/scene-format.md, "balance_tol").
      const double mismatch = c.stress_mismatch(st);
      if (std::getenv("BDEM_DEBUG_EQ") && n % 5000 == 0 && c.root())
        std::fprintf(stderr, "EQ %lld %.0f %.0f %.0f %.0f unb %.4f mis %.4f\n", (long long)n, c.box.sigma[0],
                     c.box.sigma[1], c.box.sigma[2], c.box.sigma[3], st.unbalanced, mismatch);
      ok = ok && mismatch <= g.balance_tol;
      if (ok) break;
      if (n >= g.max_steps) {
        c.stop_walls();
        c.failed(report, st.unbalanced, mismatch);
      }
    }
    c.poll();
  }
  c.stop_walls();
  c.record(report, nullptr);
  c.reached(next_stage, next_sub);
}

}  // namespace bdem
