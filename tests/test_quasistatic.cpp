// Quasi-static stages (docs/scene-format.md, "Stress control" and "Quasi-static shear"): side walls
// servoed as a pair hold the specimen in place and its confining stress while bonds break, a stage
// outside the regime it asks for says so, and the servo reaches its target with contact dashpots.
#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>

#include "support.hpp"

using namespace bdem::testing;

namespace {

/// A bonded study specimen of `count` disks (radius expansion, the study scenes' preparation),
/// compressed to 100 kPa and sheared to 5 % at I = 1e-3, the side walls servoed as `walls`.
std::string bonded_biaxial(int count, const std::string& walls) {
  return fmt::format(R"([specimen]
method = "expansion"
count = {}
void_ratio = 0.28
seed = 1
friction = 0.35

[material]
stiffness_set = "rod_per_length"

[run]
dt_factor = 0.25

[output]
every = 500

[[stages]]
kind = "consolidate"
stress = 12.5e3
max_wall_speed = 0.5
friction = 0.35
rotation = false

[[stages]]
kind = "bond"
Rt = 20e3

[[stages]]
kind = "isotropic"
pressures = [100e3]
max_wall_speed = 0.5

[[stages]]
kind = "biaxial"
confining = 100e3
inertial = 1e-3
axial_strain = 0.05
servo_walls = "{}"
)",
                     count, walls);
}

}  // namespace

TEST_CASE(
    "side walls servoed as a pair keep the box and the mass centre in place and hold the confining stress "
    "while bonds break; walls each on their own let the specimen drift",
    "[stages]") {
  // The specimen is random, so its bonds fail unevenly and every failure pushes it sideways: with
  // the side walls each on its own (the way biaxial stages were servoed before) nothing holds it.
  const auto runs = run_scenes(
      {{"quasistatic/pair", bonded_biaxial(2000, "pair")}, {"quasistatic/each", bonded_biaxial(2000, "each")}});
  for (const auto& r : runs) {
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
  }
  const auto pair = stages_csv(runs[0]), each = stages_csv(runs[1]);
  REQUIRE(pair.rows() == 4);
  REQUIRE(each.rows() == 4);
  auto col = [](const Csv& st, const char* c) { return st[c][3]; };
  auto broken = [](const Csv& st, std::size_t row) {
    return st["broken_tension"][row] + st["broken_tension_shear"][row] + st["broken_compression_shear"][row];
  };
  CAPTURE(broken(pair, 3), col(pair, "centre_shift"), col(pair, "cm_shift"), col(pair, "drift_rms"),
          col(pair, "drift_max"), col(pair, "servo_rms"), col(pair, "servo_max"), col(each, "centre_shift"),
          col(each, "cm_shift"), col(each, "drift_rms"), col(each, "servo_rms"));
  CHECK(broken(pair, 3) - broken(pair, 2) >= 50);  // bonds do break in the shear
  // As a pair: the box centre does not move (to rounding), the mass centre by a small part of a
  // diameter, at under 5 % of the platens' speed over 0.2 % windows.
  CHECK(col(pair, "centre_shift") < 1e-9);
  CHECK(col(pair, "cm_shift") < 0.1);
  CHECK(col(pair, "drift_rms") < 0.05);
  // The confining stress is held: rms error within 2 %, never 10 % off (the ramp included).
  CHECK(col(pair, "servo_rms") < 0.02);
  CHECK(col(pair, "servo_max") < 0.10);
  // Each wall on its own: the box and the specimen move sideways together, faster than the
  // platens, and the walls chasing them lose the stress.
  CHECK(col(each, "centre_shift") > 1.0);
  CHECK(col(each, "drift_rms") > 1.0);
  CHECK(col(each, "servo_rms") > 0.05);
  // At I = 1e-3 the unbalanced-force ratio of this specimen is about 0.026, over the study's
  // 0.005: the stage says so, once, with its figures.
  CHECK(col(pair, "unbalanced_mean") > 0.005);
  const std::string warn = "stage 'biaxial' was not quasi-static as the stage asks";
  CHECK(runs[0].err.find(warn) != std::string::npos);
  CHECK(runs[0].err.find(warn) == runs[0].err.rfind(warn));
}

TEST_CASE("a servo stage reaches its target with contact dashpots, at a high gain too", "[stages]") {
  // A loose polydisperse lattice in a box, compressed isotropically to 50 kPa: with a normal
  // dashpot the walls' force grows with their own speed, which the servo must account for (at
  // gain 0.8 and beta = 0.1 the servo of springs alone flipped the stress every step and ended
  // 28 % off after 4,000 steps).
  std::string pack = "id,x,y,r\n";
  int id = 1;
  for (int j = 0; j < 14; ++j)
    for (int i = 0; i < 14; ++i)
      pack += fmt::format("{},{},{},{}\n", id++, 0.006 + i * 0.0082 + (j % 2 ? 0.0041 : 0.0), 0.006 + j * 0.0071,
                          0.0030 + 0.0010 * ((i * 7 + j * 3) % 5) / 4.0);
  auto scene = [](double beta, double gain, const std::string& kind) {
    return fmt::format(R"([packing]
file = "pack.csv"

[damping]
local = 0.7
normal = {}

[box]
xmin = 0.0
xmax = 0.1250
ymin = 0.0
ymax = 0.1043

[run]
dt_factor = 0.25

[output]
every = 100

[[stages]]
kind = "{}"
{} = 50e3
servo_gain = {}
max_steps = 20000
)",
                       beta, kind, kind == "isotropic" ? "pressures" : "stress", gain);
  };
  struct Case {
    double beta, gain;
    std::string kind;
  };
  for (const Case& c : {Case{0.1, 0.8, "isotropic"}, Case{0.3, 0.3, "consolidate"}, Case{0.9, 1.0, "isotropic"}}) {
    const auto dir = fresh_dir(fmt::format("quasistatic/dashpot_{}_{}_{}", c.kind, c.beta, c.gain));
    write_file(dir, "pack.csv", pack);
    std::string text = scene(c.beta, c.gain, c.kind);
    if (c.kind == "isotropic") {
      const auto at = text.find("pressures = 50e3");
      text.replace(at, 16, "pressures = [50e3]");
    }
    write_file(dir, "scene.toml", text);
    const Run r = run_bdem(dir, {"run", "scene.toml", "--out", "out", "--quiet"});
    CAPTURE(c.beta, c.gain, c.kind, r.err);
    REQUIRE(r.exit_code == 0);
    const auto st = stages_csv(r);
    REQUIRE(st.rows() == 1);
    CHECK(std::fabs(st["p"][0] / 50e3 - 1.0) < 0.01);
  }
}
