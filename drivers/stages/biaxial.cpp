/// \file biaxial.cpp
/// Biaxial compression: the platens close at a constant axial strain rate (after a linear ramp)
/// while the side walls hold the confining stress, to the stage's axial strain; the quasi-static
/// measures of ShearStats gathered on the way (docs/model.md, "Quasi-static measures").
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "drivers/boundary.hpp"
#include "drivers/simulation.hpp"
#include "drivers/stages/stage.hpp"

namespace bdem {

namespace {
/// Specimen-scale inertial number (strain rate x larger side x sqrt(rho / confining)) above which
/// a biaxial stage warns that it is not quasi-static at the specimen's scale.
constexpr double kBoxInertialWarn = 0.2;
}  // namespace

void run_stage(StageContext& c, const stage::Biaxial& k) {
  const StageSpec& g = c.stage;
  const Scene& scene = c.scene;
  StageCursor& cur = c.cursor;
  ShearStats& shear = c.shear;
  Boundary& box = c.boundary();
  const double rho = scene.model.material.density;
  if (!c.resume) {
    c.set_strain_rate(k.strain_rate > 0 ? k.strain_rate : k.inertial / (c.d_mean() * std::sqrt(rho / k.confining)));
    cur.start_height = box.height();
    // The side walls must keep up with the dilation the shearing drives: cap at four times the
    // lateral speed of an isochoric deformation unless the stage sets its own cap.
    cur.side_speed_cap =
        g.max_wall_speed > 0 ? g.max_wall_speed : std::max(c.wall_speed_cap(), 4.0 * c.strain_rate() * box.width());
    shear = ShearStats{};
    const auto centre = box.centre();
    shear.x0 = centre[0];
    shear.y0 = centre[1];
  }
  const double rate = c.strain_rate();
  // The inertial number I is the grains' measure of a quasi-static shear; at the specimen's
  // scale the same rate gives I L / d_mean. Beyond about 0.2 the specimen's own inertia
  // shows: the side walls' stress overshoots the confining while the walls speed up, and the
  // peak rises with the size (benchmarks/RESULTS.md, "The 1,000,000-disk bonded biaxial test").
  const double box_side = std::max(box.width(), box.height());
  const double box_inertial = rate * box_side * std::sqrt(rho / k.confining);
  if (c.root() && box_inertial > kBoxInertialWarn)
    std::fprintf(stderr,
                 "bdem: warning: %s: stage '%s': the shear is not quasi-static at the specimen's scale: "
                 "strain_rate L sqrt(rho / confining) = %.3g with L = %.4g m, the larger side, beyond %.2g; the "
                 "side walls' stress can overshoot the confining by about that fraction while the walls speed up, "
                 "and the peak is then the specimen's inertia as much as its strength (inertial below %.2g, "
                 "i.e. strain_rate below %.3g 1/s, keeps it under %.2g)\n",
                 g.where.c_str(), g.name.c_str(), box_inertial, box_side, kBoxInertialWarn,
                 kBoxInertialWarn * c.d_mean() / box_side, rate * kBoxInertialWarn / box_inertial, kBoxInertialWarn);
  const double v = 0.5 * rate * cur.start_height;
  // Ramp: the speed grows linearly over ramp_steps steps, in which the walls cover ramp_strain
  // (half of what they would at full speed), so that the stage does not start with a jolt.
  const double ramp_steps = 2.0 * k.ramp_strain / (rate * scene.model.dt);
  const double target[2] = {k.confining, 0};
  const bool sides[2] = {true, false};
  const double ly0 = box.reference_height();
  const double h_end = ly0 * (1.0 - k.axial_strain);
  for (std::int64_t n = cur.steps + 1;; ++n) {
    box.close_platens(static_cast<double>(n) < ramp_steps ? v * (static_cast<double>(n) / ramp_steps) : v);
    box.servo(target, sides, g.paired_walls, g.servo_gain, cur.side_speed_cap);
    c.step();
    cur.steps = n;
    // Quasi-static measures: the side walls' stress error every step, the rest at each check.
    const double error = std::fabs(box.sxx() - k.confining) / k.confining;
    shear.servo_max = std::max(shear.servo_max, error);
    if (static_cast<double>(n) >= ramp_steps) {
      ++shear.steps;
      shear.servo_sq += error * error;
      if (n % g.check_every == 0) {
        const Stats st = c.stats();
        ++shear.samples;
        shear.unbalanced += st.unbalanced;
        const double ratio = st.ke_ratio();
        shear.ke_ratio += std::isnan(ratio) ? 0.0 : ratio;
        const double eps_a = box.eps_a();
        if (shear.samples == 1) {
          shear.cm0 = shear.cm_last = st.energy.cx;
          shear.eps_last = eps_a;
        } else if (eps_a - shear.eps_last >= ShearStats::kDriftWindow) {
          // The platens close at v each while the axial strain grows by eps_dot = 2 v / h0.
          const double drift = std::fabs(st.energy.cx - shear.cm_last) / (0.5 * (eps_a - shear.eps_last) * ly0);
          ++shear.windows;
          shear.drift_sq += drift * drift;
          shear.drift_max = std::max(shear.drift_max, drift);
          shear.cm_last = st.energy.cx;
          shear.eps_last = eps_a;
        }
        shear.cm_max = std::max(shear.cm_max, std::fabs(st.energy.cx - shear.cm0) / c.d_mean());
        const auto centre = box.centre();
        shear.centre_max =
            std::max(shear.centre_max, std::hypot(centre[0] - shear.x0, centre[1] - shear.y0) / c.d_mean());
      }
    }
    const double eps_a = box.eps_a();
    while (c.snapshot_strain_passed(eps_a)) c.snapshot();
    if (box.height() <= h_end) break;
    if (n >= g.max_steps) {
      box.stop();
      throw StageError(fmt::format(
          "{}: stage '{}' reached axial strain {:.4g} of {:.4g} within its max_steps = {}; state saved in {}; raise "
          "max_steps or the strain rate",
          g.where, g.name, box.eps_a(), k.axial_strain, g.max_steps, c.out_dir()));
    }
    c.poll();
  }
  box.stop();
  c.record(k.confining, &shear);
  c.report_shear();
  c.set_strain_rate(0);
  c.reached(static_cast<std::int64_t>(c.index) + 1, 0);
}

}  // namespace bdem
