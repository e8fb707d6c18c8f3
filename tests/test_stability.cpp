// Stiff and extreme cases: each runs stably (bounded energy, finite state, overlaps within the
// bound their loads set) or stops at once with a diagnostic; none may finish quietly wrong.
#include <fmt/format.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/engine.hpp"
#include "tests/support.hpp"

using bdem::testing::Csv;
using bdem::testing::kPi;
using bdem::testing::num;
using bdem::testing::run_scene;

namespace {
constexpr double kRho = 2650.0, kKn = 2.1e8;
double mass(double r) { return kRho * kPi * r * r; }
}  // namespace

TEST_CASE("disks pressed into box corners come to rest with the overlaps their weights set", "[stability]") {
  const auto r = bdem::testing::run_bdem(bdem::testing::fresh_dir("stability/corners"),
                                         {"run", BDEM_SOURCE_DIR "/tests/scenes/corners.toml", "--out", "out", "-q"});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const Csv h = Csv::read(r.out_dir / "history.csv");
  double ke_max = 0;
  for (std::size_t k = 0; k < h.rows(); ++k) ke_max = std::max(ke_max, h["ke"][k]);
  CHECK(h["ke"][h.rows() - 1] < 1e-3 * ke_max);
  const Csv f = Csv::read(r.out_dir / "final.csv");
  REQUIRE(f.rows() == 4);
  // Disk 1 sits in the bottom-left corner, disk 4 leaning on it from the right: the left wall
  // carries the x-weight of both, the bottom wall at least disk 1's y-weight. Gravity is 7 m/s^2
  // along each axis (tests/scenes/corners.toml).
  const double m1 = mass(0.003), m4 = mass(0.004), g = 7.0;
  const double over_left = 0.003 - f["x"][0], over_bottom = 0.003 - f["y"][0];
  CAPTURE(over_left, over_bottom);
  CHECK(over_left == Approx((m1 + m4) * g / kKn).epsilon(0.05));
  CHECK(over_bottom >= 0.95 * m1 * g / kKn);
  CHECK(over_bottom <= 1.05 * (m1 + m4) * g / kKn);
  CHECK(std::hypot(f["vx"][0], f["vy"][0]) < 1e-9);
}

TEST_CASE("disks of size ratio 10:1 settle under gravity without runaway or deep overlaps", "[stability]") {
  // One disk of r = 30 mm dropped on a bed of 3 mm disks in a box; the cell size follows the big
  // disk, so every small disk shares cells with many others.
  std::string parts = "particles = [\n  {id = 1, x = 0.1, y = 0.1, r = 0.03},\n";
  int id = 2;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 30; ++i)
      parts += fmt::format("  {{id = {}, x = {}, y = {}, r = 0.003}},\n", id++,
                           num(0.0035 + 0.0065 * i + 0.001 * (j % 2)), num(0.0035 + 0.0065 * j));
  parts += "]\n";
  const std::string scene = parts + R"(
[box]
xmin = 0.0
xmax = 0.2
ymin = 0.0
ymax = 0.2

[damping]
local = 0.5

[run]
steps = 40000
gravity = [0.0, -9.81]

[output]
every = 1000
final_state = true
)";
  const auto run = run_scene("stability/size_ratio", scene);
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  const Csv h = Csv::read(run.out_dir / "history.csv");
  double ov = 0;
  for (std::size_t k = 0; k < h.rows(); ++k) ov = std::max(ov, h["overlap_max"][k]);
  // The heaviest load on a small disk is about the big disk's weight: overlap ~ m g / k.
  const double bound = 10.0 * (mass(0.03) + 120 * mass(0.003)) * 9.81 / kKn;
  CAPTURE(ov, bound);
  CHECK(ov < bound);
  CHECK(h["ke"][h.rows() - 1] < 1e-3 * mass(0.03) * 9.81 * 0.1);  // at rest: far below its drop energy
  const Csv f = Csv::read(run.out_dir / "final.csv");
  CHECK(f["y"][0] > 0.03);           // the big disk rests on the bed, not through it
  CHECK(f["y"][0] < 0.03 + 0.0275);  // and has come down onto it
}

TEST_CASE("a dense packing at 0.99 of the two-disk critical step is never quietly wrong", "[stability]") {
  // The estimate is for two disks; a disk with several stiff contacts is unstable below it, so
  // this run may diverge. Either it finishes with its energy bounded by the initial elastic
  // energy scale, or it stops with the runaway diagnostic (exit 3).
  std::string parts = "particles = [\n";
  int id = 1;
  const double a = 0.00599;  // lattice pitch just under the diameter: every pair is compressed
  for (int j = 0; j < 12; ++j)
    for (int i = 0; i < 12; ++i)
      parts += fmt::format("  {{id = {}, x = {}, y = {}, r = 0.003}},\n", id++, num(0.006 + a * i + (j % 2) * 0.5 * a),
                           num(0.006 + a * std::sqrt(3.0) / 2.0 * j));
  parts += "]\n";
  const double crit = std::sqrt(2.0 * mass(0.003) / kKn);
  const std::string scene = parts + fmt::format(R"(
[run]
dt = {}
steps = 20000

[output]
every = 100
)",
                                                num(0.99 * crit));
  const auto run = run_scene("stability/dt099", scene);
  INFO(run.err);
  REQUIRE((run.exit_code == 0 || run.exit_code == 3));
  const Csv h = Csv::read(run.out_dir / "history.csv");
  if (run.exit_code == 3) {
    CHECK(run.err.find("the motion diverged") != std::string::npos);
  } else {
    // Elastic energy at the start: every nearest pair compressed by (6e-3 - a), 3 per disk.
    const double e0 = 144 * 3 * 0.5 * kKn * (0.006 - a) * (0.006 - a);
    double ke_max = 0;
    for (std::size_t k = 0; k < h.rows(); ++k) ke_max = std::max(ke_max, h["ke"][k]);
    CAPTURE(ke_max, e0);
    CHECK(ke_max < 2.0 * e0);
  }
}

TEST_CASE("a very loose specimen (e = 0.34) with rattlers consolidates with finite statistics", "[stability]") {
  const auto run = run_scene("stability/loose", R"(
[specimen]
count = 300
void_ratio = 0.34
seed = 9

[run]
dt_factor = 0.25

[output]
every = 500

[[stages]]
kind = "consolidate"
stress = 12.5e3
)");
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  const Csv h = Csv::read(run.out_dir / "history.csv");
  REQUIRE(h.rows() > 2);
  // Right after generation most disks touch nothing (C near 0): the unbalanced-force ratio and
  // the stresses must still be finite numbers, and the specimen ends consolidated.
  CHECK(h["C"][0] < 1.0);
  for (std::size_t k = 0; k < h.rows(); ++k) {
    CAPTURE(k);
    CHECK(std::isfinite(h["unbalanced"][k]));
    CHECK(std::isfinite(h["sxx"][k]));
    CHECK(std::isfinite(h["p"][k]));
  }
  CHECK(h["C"][h.rows() - 1] > 2.0);
  CHECK(std::fabs(h["wall_syy"][h.rows() - 1] / 12.5e3 - 1.0) < 0.01);
}

TEST_CASE("a bonded pair with k_nc / k_s = 1e3 conserves its energy over many shear periods", "[stability]") {
  // Two bonded disks moving sideways against each other: the soft shear spring (k_s = k_n /
  // 1000) and the rotations oscillate slowly while dt is set by the stiff normal spring. No
  // damping: kinetic plus spring energy (from the traced pair) must stay constant.
  const double r = 0.003, v = 0.05, kn = 2.1e8, ks = 2.1e5;
  const std::string scene = fmt::format(R"(particles = [
  {{id = 1, x = {}, y = 0.0, r = {}, vy = {}}},
  {{id = 2, x = {}, y = 0.0, r = {}, vy = {}}},
]

[bond]
pairs = [[1, 2]]
Rt = 1e5
knc = {}
knt = {}
ks = {}

[run]
dt_factor = 0.5
steps = 100000

[output]
every = 50
trace_pairs = [[1, 2]]
)",
                                        num(-r), num(r), num(v), num(r), num(r), num(-v), num(kn), num(kn), num(ks));
  const auto run = run_scene("stability/stiffness_ratio", scene);
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  const Csv h = Csv::read(run.out_dir / "history.csv");
  const Csv p = Csv::read(run.out_dir / "pairs.csv");
  REQUIRE(h.rows() == p.rows());
  const double e0 = h["ke"][0];
  double worst = 0, spring_max = 0;
  for (std::size_t k = 0; k < h.rows(); ++k) {
    const double spring = 0.5 * p["fn"][k] * p["fn"][k] / kn + 0.5 * p["fs"][k] * p["fs"][k] / ks;
    spring_max = std::max(spring_max, spring);
    worst = std::max(worst, std::fabs(h["ke"][k] + spring - e0) / e0);
  }
  CAPTURE(e0, spring_max, worst);
  CHECK(spring_max > 0.1 * e0);  // the soft spring takes up a real share of the energy
  CHECK(worst < 1e-3);           // and the total stays put: no numerical growth or loss
  CHECK(h["bonds_broken"][h.rows() - 1] == 0);
}

TEST_CASE("the drift reports a non-finite position at once, and names the disk", "[stability][core]") {
  bdem::Engine e;
  bdem::ModelParams m;
  m.dt = 1e-6;
  m.skin = 1e-4;
  e.configure(m);
  e.particles.add_owned(1, 0.0, 0.0, 0.003, mass(0.003), bdem::Motion::Free);
  e.particles.add_owned(2, 0.1, 0.0, 0.003, mass(0.003), bdem::Motion::Free, std::numeric_limits<double>::infinity(),
                        0.0);
  e.particles.add_owned(3, 0.2, 0.0, 0.003, mass(0.003), bdem::Motion::Free);
  e.rebuild();
  e.compute_forces(0.0, 0);
  CHECK(std::isnan(e.kick_drift()));
  CHECK(e.runaway(1.0) == std::vector<bdem::Gid>{2});
  // A finite but fast disk: not a runaway position, but a step longer than the limit.
  bdem::Engine f;
  f.configure(m);
  f.particles.add_owned(5, 0.0, 0.0, 0.003, mass(0.003), bdem::Motion::Free, 100.0, 0.0);
  f.rebuild();
  f.compute_forces(0.0, 0);
  const double d2 = f.kick_drift();
  CHECK(std::isfinite(d2));
  CHECK(f.max_step() == Approx(100.0 * 1e-6));
  CHECK(f.runaway(1e-3).empty());
  CHECK(f.runaway(5e-5) == std::vector<bdem::Gid>{5});
}
