// Output files as their readers take them: summary.json is valid JSON whatever the scene's name,
// and a value that does not exist (no contact to bound the time step, no box for a strain) is an
// empty field, never inf or nan.
#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support.hpp"

using namespace bdem::testing;

namespace {

/// Two disks apart, falling freely for 20 steps: nothing ever touches.
const char* kApart = R"(particles = [
  {id = 1, x = 0.0, y = 0.5, r = 0.005},
  {id = 2, x = 0.1, y = 0.5, r = 0.005, vx = -0.1},
]

[run]
steps = 20
dt = 1e-6
gravity = [0.0, -9.81]

[output]
every = 10
)";

}  // namespace

TEST_CASE("summary.json is valid JSON for a scene whose name has quotes, a backslash and non-ASCII letters",
          "[outputs]") {
  const auto dir = fresh_dir("outputs/json");
  const std::string name = "we\"ird \\ sc\xc3\xa8ne.toml";
  write_file(dir, name, kApart);
  const Run r = run_bdem(dir, {"run", name, "--out", "out", "--quiet"});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  std::ifstream in(r.out_dir / "summary.json");
  nlohmann::json j;
  REQUIRE_NOTHROW(j = nlohmann::json::parse(in));
  CHECK(j["scene"] == name);
  CHECK(j["steps"] == 20);
  CHECK(j["particles"] == 2);
  // Nothing touched: the contact network bounded no step.
  CHECK(j["dt_bound_min"].is_null());
  // The processes' CPU time, reported (its size depends on the host: not asserted).
  CHECK(j["cpu_seconds"].get<double>() > 0.0);
}

TEST_CASE(
    "history.csv leaves dt_bound empty while nothing touches; breakage.csv leaves eps_a, p, q empty without a box",
    "[outputs]") {
  const auto apart = run_scene("outputs/apart", kApart);
  INFO(apart.err);
  REQUIRE(apart.exit_code == 0);
  const std::string text = read_text(apart.out_dir / "history.csv");
  CHECK(text.find("inf") == std::string::npos);
  CHECK(text.find("nan") == std::string::npos);
  const auto h = Csv::read(apart.out_dir / "history.csv");
  REQUIRE(h.rows() == 3);
  for (std::size_t i = 0; i < h.rows(); ++i) CHECK(std::isnan(h["dt_bound"][i]));

  // A bonded pair pulled apart by a wall-less push: it breaks in tension, with no box.
  const std::string pulled = R"(particles = [
  {id = 1, x = 0.0, y = 0.0, r = 0.005, vx = -1.0},
  {id = 2, x = 0.0099, y = 0.0, r = 0.005, vx = 1.0},
]

[bond]
Rt = 10.0
pairs = [[1, 2]]

[run]
steps = 2000
dt_factor = 0.2
)";
  const auto broke = run_scene("outputs/pulled", pulled);
  INFO(broke.err);
  REQUIRE(broke.exit_code == 0);
  const auto b = Csv::read(broke.out_dir / "breakage.csv");
  REQUIRE(b.rows() == 1);
  CHECK(b["mode"][0] == 1);  // tension
  CHECK(std::isnan(b["eps_a"][0]));
  CHECK(std::isnan(b["p"][0]));
  CHECK(std::isnan(b["q"][0]));
  // And a history row where the bond still holds has its bound.
  const auto hb = Csv::read(broke.out_dir / "history.csv");
  CHECK(std::isfinite(hb["dt_bound"][0]));
}

TEST_CASE("a time step the contact network cannot take is reported before the first step", "[outputs]") {
  // The bonded lattice of tests/scenes/bonded2000.toml at 0.9 of the two-disk critical step: its
  // contact network bounds dt near 0.4 of it (docs/model.md), which the run says at step 0.
  const auto scene = std::string(BDEM_SOURCE_DIR) + "/tests/scenes/bonded2000.toml";
  const auto dir = fresh_dir("outputs/network_bound");
  const Run r = run_bdem(dir, {"run", scene, "--out", "out", "--quiet", "--set", "run.steps=1", "--set",
                               "run.dt_factor=0.9", "--set", "output.every=1000"});
  INFO(r.err);
  CHECK(r.err.find("bdem: warning: step 0: dt = ") != std::string::npos);
  CHECK(r.err.find("stability bound of the contact network") != std::string::npos);
}

TEST_CASE("a specimen refused after its generation leaves no output folder behind", "[outputs]") {
  // 500 disks cannot reach e = 0.12 (denser than any random packing of the grading), whatever the
  // last layer's friction (exit code 2).
  const auto scene = std::string(BDEM_SOURCE_DIR) + "/scenes/default.toml";
  const auto dir = fresh_dir("outputs/jammed");
  const Run r = run_bdem(dir, {"run", scene, "--out", "fresh", "--quiet", "--set", "specimen.count=500", "--set",
                               "specimen.void_ratio=0.12"});
  INFO(r.err);
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("the packing jams even at a last-layer friction of") != std::string::npos);
  CHECK(r.err.find("choose a lower specimen.friction") != std::string::npos);
  CHECK(!std::filesystem::exists(dir / "fresh"));
}

TEST_CASE(
    "the study's preparation reaches its void ratio at every count and seed, its last layer at a lower "
    "friction where the generation's jams",
    "[outputs]") {
  // The study scenes' generation (e = 0.28, friction 0.35) jams for most of these: each then
  // compacts its last layer again at a friction lower by a fifth until it fits, and says so.
  std::string study =
      read_text(std::filesystem::path(BDEM_SOURCE_DIR) / "scenes" / "study" / "biax_e28_rt20_s100.toml");
  study = study.substr(0, study.find("[[stages]]")) + "[[stages]]\nkind = \"run\"\nsteps = 1\n";
  std::vector<std::pair<std::string, std::string>> scenes;
  for (const int count : {500, 1000})
    for (const int seed : {1, 2, 3}) {
      std::string s = study;
      s.replace(s.find("count = 5000"), 12, fmt::format("count = {}", count));
      s.replace(s.find("seed = 1\n"), 8, fmt::format("seed = {}", seed));
      scenes.push_back({fmt::format("outputs/unjammed_{}_{}", count, seed), s});
    }
  const auto runs = bdem::testing::run_scenes(scenes);
  int jammed = 0;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const Run& r = runs[k];
    INFO(scenes[k].first << ": " << r.err);
    REQUIRE(r.exit_code == 0);
    jammed += r.err.find("its last layer was compacted at friction") != std::string::npos ? 1 : 0;
    // The box's void ratio from its layers' (equal heights): n / sum 1/(1 + e_i) - 1.
    const Csv sp = Csv::read(r.out_dir / "specimen.csv");
    double inv = 0;
    for (const double e : sp["e"]) inv += 1.0 / (1.0 + e);
    CHECK(static_cast<double>(sp.rows()) / inv - 1.0 == Approx(0.28).margin(0.002));
  }
  CHECK(jammed >= 3);  // the generation's friction alone would have refused these
}
