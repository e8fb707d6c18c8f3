// Load stages through the command line (docs/physics.md §5-§6): servo walls, equilibrium,
// Love-Weber against wall stress, bond statistics, and the effect of bonding on strength.
#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "support.hpp"

using namespace bdem::testing;

namespace {

// A loose polydisperse packing: a triangular lattice of 8.2 mm pitch with radii 2.9-4.1 mm, in a
// box 2 mm wider than the lattice on every side.
std::string packing_csv(int nx, int ny, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double a = 0.0082, h = a * std::sqrt(3.0) / 2.0;
  std::ostringstream o;
  o << "id,x,y,r\n";
  int id = 1;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      o << id++ << "," << num(0.006 + i * a + (j % 2 ? 0.5 * a : 0.0)) << "," << num(0.006 + j * h) << ","
        << num(0.0029 + 0.0012 * u(rng)) << "\n";
  return o.str();
}

std::string box_scene(int nx, int ny, const std::string& stages, const std::string& extra = "") {
  const double a = 0.0082, h = a * std::sqrt(3.0) / 2.0;
  const double w = 0.012 + (nx - 0.5) * a + a, top = 0.012 + (ny - 1) * h + 0.002;
  std::ostringstream o;
  o << "[packing]\nfile = \"pack.csv\"\n\n[damping]\nlocal = 0.7\n\n[box]\nxmin = 0.0\nxmax = " << num(w)
    << "\nymin = 0.0\nymax = " << num(top) << "\n\n[run]\ndt_factor = 0.25\n\n[output]\nevery = 500\n"
    << extra << "\n"
    << stages;
  return o.str();
}

Run run_box(const std::string& name, const std::string& scene) {
  const auto dir = fresh_dir(name);
  write_file(dir, "pack.csv", packing_csv(16, 16, 4));
  write_file(dir, "scene.toml", scene);
  return run_bdem(dir, {"run", "scene.toml", "--out", "out", "--quiet"});
}

/// A scene of a generated specimen ([specimen] keys in `specimen`) run for one step.
std::string specimen_scene(const std::string& specimen) {
  return "[specimen]\n" + specimen +
         "\n[run]\ndt_factor = 0.25\n\n[output]\nevery = 100\n\n[[stages]]\nkind = \"run\"\nsteps = 1\n";
}

/// A specimen made by radius expansion (generation with free rotation) and consolidated at
/// 12.5 kPa with rotation held, the same friction in both (docs/scene-format.md, [specimen]);
/// `stage_keys` are added to the consolidation stage.
std::string expansion_consolidation(int count, double e, double mu, int seed, int every,
                                    const std::string& stage_keys = "") {
  return fmt::format(R"([specimen]
method = "expansion"
count = {}
void_ratio = {}
seed = {}
friction = {}

[material]
stiffness_set = "rod_per_length"

[run]
dt_factor = 0.25

[output]
every = {}

[[stages]]
kind = "consolidate"
stress = 12.5e3
max_wall_speed = 0.5
friction = {}
rotation = false
{}
)",
                     count, e, seed, mu, every, mu, stage_keys);
}

}  // namespace

TEST_CASE("servo walls consolidate to the target and hold it without growing oscillation", "[stages]") {
  // Consolidate to a steady state (a tight unbalanced-force ratio), then hold the same stress
  // for 6,000 more steps under servo control.
  const auto r = run_box("stages/servo", box_scene(16, 16, R"(
[[stages]]
kind = "consolidate"
stress = 12.5e3
unbalanced_tol = 0.001

[[stages]]
kind = "consolidate"
name = "hold"
stress = 12.5e3
check_every = 6000
)",
                                                   "trace_every = 100\n"));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto st = stages_csv(r);
  REQUIRE(st.rows() == 2);
  const auto h = Csv::read(r.out_dir / "history.csv");
  const double start = st["steps"][0], end = st["steps"][1];
  REQUIRE(end - start >= 6000);
  double worst = 0;
  int rows = 0;
  for (std::size_t k = 0; k < h.rows(); ++k) {
    if (h["step"][k] < start || h["step"][k] > end) continue;
    ++rows;
    for (const char* c : {"wall_sxx", "wall_syy"}) worst = std::max(worst, std::fabs(h[c][k] / 12.5e3 - 1.0));
  }
  CAPTURE(worst, rows);
  CHECK(rows >= 12);
  CHECK(worst <= 0.01);  // held within 1 % over the whole window
}

TEST_CASE("at equilibrium the Love-Weber stress with wall contacts equals the wall stress", "[stages]") {
  const auto r = run_box("stages/love_weber", box_scene(16, 16, R"(
[[stages]]
kind = "isotropic"
pressures = [12.5e3, 100e3]
unbalanced_tol = 0.002
stress_tol = 0.005
)"));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto st = stages_csv(r);
  const auto h = Csv::read(r.out_dir / "history.csv");
  REQUIRE(st.rows() == 2);
  for (std::size_t s = 0; s < st.rows(); ++s) {
    const auto row = h.where("step", st["steps"][s]);
    REQUIRE(row.rows() == 1);
    const double p = st["target"][s];
    CAPTURE(p, row["sxx"][0], row["wall_sxx"][0], row["syy"][0], row["wall_syy"][0], row["sxy"][0]);
    CHECK(std::fabs(row["sxx"][0] - row["wall_sxx"][0]) <= 0.01 * p);
    CHECK(std::fabs(row["syy"][0] - row["wall_syy"][0]) <= 0.01 * p);
    // and the void ratio is the area inside the walls over the disks' area, minus one
    CHECK(row["e"][0] > 0.1);
  }
}

TEST_CASE("a consolidation ends only when the contacts carry the walls' stress (balance_tol)", "[stages]") {
  // A freshly expanded specimen touches almost nowhere; the walls' stress reaches its inside
  // through the consolidation. The mean unbalanced-force ratio falls under 0.02 before the
  // contacts' stress has caught up with the walls': with the balance condition effectively off
  // (1.0) the stage ends with the two further apart than 0.02, with it at 0.02 it ends later, with
  // them within 0.02.
  auto scene = [](double balance) {
    return expansion_consolidation(2000, 0.28, 0.35, 1, 100,
                                   fmt::format("unbalanced_tol = 0.02\nbalance_tol = {}", balance));
  };
  const auto runs = run_scenes({{"stages/balance_off", scene(1.0)}, {"stages/balance_002", scene(0.02)}});
  double mismatch[2], steps[2];
  for (int k = 0; k < 2; ++k) {
    const auto& run = runs[static_cast<std::size_t>(k)];
    INFO(run.err);
    REQUIRE(run.exit_code == 0);
    const auto st = stages_csv(run);
    REQUIRE(st.rows() == 1);
    const auto row = Csv::read(run.out_dir / "history.csv").where("step", st["steps"][0]);
    REQUIRE(row.rows() == 1);
    CHECK(row["unbalanced"][0] <= 0.02);
    CHECK(std::fabs(row["wall_syy"][0] - 12.5e3) <= 0.01 * 12.5e3);
    mismatch[k] = std::max(std::fabs(row["sxx"][0] / row["wall_sxx"][0] - 1.0),
                           std::fabs(row["syy"][0] / row["wall_syy"][0] - 1.0));
    steps[k] = st["steps"][0];
  }
  CAPTURE(mismatch[0], mismatch[1], steps[0], steps[1]);
  CHECK(mismatch[0] > 0.02);
  CHECK(mismatch[1] <= 0.02);
  CHECK(steps[1] > steps[0]);
}

TEST_CASE("bond statistics: m never decreases, Cb <= C, no bond re-forms", "[stages]") {
  const auto r = run_box("stages/bond_stats", box_scene(16, 16, R"(
[[stages]]
kind = "consolidate"
stress = 12.5e3

[[stages]]
kind = "bond"
Rt = 2e3

[[stages]]
kind = "isotropic"
pressures = [400e3, 1.6e6, 400e3, 1.6e6]
unbalanced_tol = 0.01

[[stages]]
kind = "bond"
)"));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto h = Csv::read(r.out_dir / "history.csv");
  const auto st = stages_csv(r);
  REQUIRE(st.rows() == 7);
  const double bonded_at = st["steps"][1];
  const double rebonded_at = st["steps"][6];
  double m_prev = 0;
  bool monotone = true, cb_le_c = true;
  for (std::size_t k = 0; k < h.rows(); ++k) {
    if (h["step"][k] < bonded_at || h["step"][k] >= rebonded_at) continue;
    monotone = monotone && h["m"][k] >= m_prev;
    cb_le_c = cb_le_c && h["Cb"][k] <= h["C"][k];
    m_prev = h["m"][k];
  }
  CHECK(monotone);
  CHECK(cb_le_c);
  CHECK(m_prev > 0.02);  // bonds did break under 1.6 MPa
  // The second bond stage bonds every contact except those whose bond broke before: the pairs
  // that carry force but are not bonded are exactly the broken pairs still touching.
  const auto fin = Csv::read(r.out_dir / "final.csv");
  const auto brk = Csv::read(r.out_dir / "breakage.csv");
  int touching_broken = 0;
  for (std::size_t k = 0; k < brk.rows(); ++k) {
    const auto a = fin.where("id", brk["id1"][k]), b = fin.where("id", brk["id2"][k]);
    REQUIRE(a.rows() == 1);
    REQUIRE(b.rows() == 1);
    const double d = std::hypot(b["x"][0] - a["x"][0], b["y"][0] - a["y"][0]);
    if (d < a["r"][0] + b["r"][0]) ++touching_broken;
  }
  // stages.csv row of the second bond stage: C = 2 N_c / N, C_b = 2 N_b / N with N = 256 disks.
  const double unbonded_contacts = (st["C"][6] - st["Cb"][6]) * 256 / 2;
  CAPTURE(touching_broken, st["C"][6], st["Cb"][6]);
  CHECK(touching_broken > 0);
  CHECK(std::fabs(unbonded_contacts - touching_broken) < 1e-9);
  // Breakage counts by mode add up to the bonds lost.
  const auto last = h.rows() - 1;
  CHECK(h["bonds_broken"][last] ==
        h["broken_tension"][last] + h["broken_tension_shear"][last] + h["broken_compression_shear"][last]);
  const auto b = Csv::read(r.out_dir / "breakage.csv");
  CHECK(static_cast<double>(b.rows()) == h["bonds_broken"][last]);
}

TEST_CASE("a bonded specimen has a higher peak deviator stress in biaxial compression", "[stages]") {
  const std::string consolidate = R"(
[[stages]]
kind = "consolidate"
stress = 50e3
)";
  const std::string shear = R"(
[[stages]]
kind = "biaxial"
confining = 50e3
strain_rate = 1.0
axial_strain = 0.04
)";
  const auto scenes = std::vector<std::pair<std::string, std::string>>{
      {"stages/biaxial_unbonded", box_scene(16, 16, consolidate + shear)},
      {"stages/biaxial_bonded", box_scene(16, 16, consolidate + "\n[[stages]]\nkind = \"bond\"\nRt = 20e3\n" + shear)}};
  double peak[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    const auto r = run_box(scenes[static_cast<std::size_t>(k)].first, scenes[static_cast<std::size_t>(k)].second);
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const auto h = Csv::read(r.out_dir / "history.csv");
    for (std::size_t i = 0; i < h.rows(); ++i) peak[k] = std::max(peak[k], h["q"][i]);
  }
  CAPTURE(peak[0], peak[1]);
  CHECK(peak[1] > 1.2 * peak[0]);
}

TEST_CASE("in biaxial shear with local damping from the affine field, the contact stress equals the wall stress",
          "[stages]") {
  // The miniature study programme (tests/scenes/ucm_biaxial.toml), sheared at 2/s with the
  // default alpha = 0.7. Without body forces the mean contact (Love-Weber) stress equals the wall
  // traction. Local damping measured from rest is a body force against the steady affine motion:
  // the side walls then feel less than the contacts carry. Measured from the affine field
  // (the biaxial default) it damps only the fluctuations and the two agree.
  const std::string scene = R"(
[specimen]
count = 300
void_ratio = 0.30
layers = 3
seed = 11
friction = 0.3
rotation = false

[run]
dt_factor = 0.25

[output]
every = 100

[[stages]]
kind = "consolidate"
stress = 12.5e3
max_wall_speed = 0.5
friction = 0.3
rotation = false

[[stages]]
kind = "bond"
Rt = 5e3

[[stages]]
kind = "isotropic"
pressures = [100e3]
max_wall_speed = 0.5

[[stages]]
kind = "biaxial"
confining = 100e3
strain_rate = 2.0
axial_strain = 0.03
)";
  const auto runs = bdem::testing::run_scenes(
      {{"stages/biaxial_affine", scene}, {"stages/biaxial_absolute", scene + "damping_frame = \"absolute\"\n"}});
  double rel[2][2];  // [run][xx, yy]: |mean contact stress / mean wall stress - 1| over the shear
  for (int k = 0; k < 2; ++k) {
    INFO(runs[static_cast<std::size_t>(k)].err);
    REQUIRE(runs[static_cast<std::size_t>(k)].exit_code == 0);
    const auto st = stages_csv(runs[static_cast<std::size_t>(k)]);
    const auto h = Csv::read(runs[static_cast<std::size_t>(k)].out_dir / "history.csv");
    REQUIRE(st.rows() == 4);
    const double start = st["steps"][2], end = st["steps"][3];
    double sums[4] = {0, 0, 0, 0};
    int n = 0;
    for (std::size_t i = 0; i < h.rows(); ++i) {
      // The last three quarters of the shear: past the start-up transient of the walls.
      if (h["step"][i] <= start + 0.25 * (end - start) || h["step"][i] > end) continue;
      sums[0] += h["sxx"][i];
      sums[1] += h["wall_sxx"][i];
      sums[2] += h["syy"][i];
      sums[3] += h["wall_syy"][i];
      ++n;
    }
    REQUIRE(n >= 10);
    rel[k][0] = std::fabs(sums[0] / sums[1] - 1.0);
    rel[k][1] = std::fabs(sums[2] / sums[3] - 1.0);
  }
  CAPTURE(rel[0][0], rel[0][1], rel[1][0], rel[1][1]);
  CHECK(rel[0][0] < 0.03);
  CHECK(rel[0][1] < 0.03);
  CHECK(rel[1][0] > 0.15);  // from rest: the drag shows
}

TEST_CASE("a biaxial stage's ramp_strain raises the axial wall speed linearly from zero", "[stages]") {
  // With zero_strain the axial strain is the walls' travel over the stage's start height h0:
  // step k moves each wall by v_k dt, v_k = (rate h0 / 2) min(k / R, 1), so after n steps
  // eps_a = rate dt sum_{k <= n} min(k / R, 1), R = 2 ramp_strain / (rate dt): n (n + 1) / (2 R)
  // rate dt on the ramp, rate dt n without one.
  const std::string head = R"(
[[stages]]
kind = "consolidate"
stress = 50e3

[[stages]]
kind = "biaxial"
confining = 50e3
strain_rate = 1.0
axial_strain = 0.004
zero_strain = true
)";
  // k = 0: no ramp; 1: a ramp over 0.002; 2: the default, 0.01 but at most half the stage (0.002).
  for (int k = 0; k < 3; ++k) {
    std::string scene = box_scene(16, 16,
                                  head + (k == 0   ? "ramp_strain = 0\n"
                                          : k == 1 ? "ramp_strain = 0.002\n"
                                                   : ""));
    scene.replace(scene.find("every = 500"), 11, "every = 25");
    const auto r = run_box(k == 0 ? "stages/ramp_none" : k == 1 ? "stages/ramp" : "stages/ramp_default", scene);
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const std::string summary = read_text(r.out_dir / "summary.json");
    const auto at = summary.find("\"dt\": ");
    REQUIRE(at != std::string::npos);
    const double dt = std::stod(summary.substr(at + 6));
    const double R = k == 0 ? 0.0 : 2.0 * 0.002 / (1.0 * dt);
    const auto st = stages_csv(r);
    REQUIRE(st.rows() == 2);
    const double start = st["steps"][0], end = st["steps"][1];
    const auto h = Csv::read(r.out_dir / "history.csv");
    int checked = 0, on_ramp = 0;
    for (std::size_t i = 0; i < h.rows(); ++i) {
      const double n = h["step"][i] - start;
      if (n <= 0 || h["step"][i] > end) continue;
      const double m = std::ceil(R) - 1;  // steps on the ramp (k < R)
      const double sum = R == 0 ? n : n < R ? n * (n + 1) / (2.0 * R) : m * (m + 1) / (2.0 * R) + (n - m);
      const double expect = 1.0 * dt * sum;
      CAPTURE(k, n, R, h["eps_a"][i], expect);
      CHECK(h["eps_a"][i] == Approx(expect).epsilon(1e-9));
      ++checked;
      if (n < R) ++on_ramp;
    }
    CHECK(checked >= 5);
    if (k > 0) CHECK(on_ramp >= 3);
    // At 1/s the box of 16 x 16 disks (sides under 0.15 m) is far from the specimen-scale
    // inertial number that warns (1 x 0.15 x sqrt(2650 / 5e4) = 0.035 < 0.2).
    CHECK(r.err.find("not quasi-static at the specimen's scale") == std::string::npos);
  }
}

TEST_CASE("a biaxial stage warns when its rate is not quasi-static at the specimen's scale", "[stages]") {
  // strain_rate L sqrt(rho / confining) with L the larger side: at 40/1 and a side of 0.12-0.15
  // m (the 16 x 16 packing of box_scene, consolidated) that is 1.1-1.4, beyond the 0.2 that warns.
  const auto r = run_box("stages/box_inertial", box_scene(16, 16, R"(
[[stages]]
kind = "consolidate"
stress = 50e3

[[stages]]
kind = "biaxial"
name = "fast"
confining = 50e3
strain_rate = 40.0
axial_strain = 0.002
)"));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const std::string phrase = "stage 'fast': the shear is not quasi-static at the specimen's scale";
  const auto at = r.err.find(phrase);
  REQUIRE(at != std::string::npos);
  CHECK(r.err.find(phrase, at + 1) == std::string::npos);  // once
  // The number it prints is the definition's, for the side it prints.
  const auto eq = r.err.find("confining) = ", at), with = r.err.find("with L = ", at);
  REQUIRE(eq != std::string::npos);
  REQUIRE(with != std::string::npos);
  const double box_inertial = std::stod(r.err.substr(eq + 13)), side = std::stod(r.err.substr(with + 9));
  CAPTURE(box_inertial, side);
  CHECK(side > 0.10);
  CHECK(side < 0.15);
  CHECK(box_inertial == Approx(40.0 * side * std::sqrt(2650.0 / 50e3)).epsilon(6e-3));  // printed to 3 digits
}

TEST_CASE("undercompaction reaches its target void ratio, by the walls and by the disks' areas", "[stages]") {
  const auto r = run_scene("stages/ucm", specimen_scene("count = 600\nvoid_ratio = 0.30\nlayers = 3\nseed = 5\n"));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  // The box: e = A / A_s - 1 with the walls' area.
  const auto h = Csv::read(r.out_dir / "history.csv");
  CHECK(std::fabs(h["e"][0] - 0.30) <= 0.005);
  // The layers: solid area by circle segments between horizontal lines, band by band; their sum
  // must give the same void ratio (disks cut by the box walls make the only difference).
  const auto s = Csv::read(r.out_dir / "specimen.csv");
  REQUIRE(s.rows() == 3);
  const auto fin = Csv::read(r.out_dir / "final.csv");
  double solid = 0;
  for (std::size_t k = 0; k < fin.rows(); ++k) solid += kPi * fin["r"][k] * fin["r"][k];
  const double box = (1.0 + h["e"][0]) * solid;  // W H
  const double height = s["y_top"][2], w = box / height;
  double solid_bands = 0;
  for (std::size_t b = 0; b < 3; ++b) {
    const double band = w * (s["y_top"][b] - s["y_bottom"][b]);
    solid_bands += band / (1.0 + s["e"][b]);
    CHECK(std::fabs(s["e"][b] - 0.30) < 0.1);  // a loose bound: 200 disks a layer
  }
  CHECK(std::fabs(box / solid_bands - 1.0 - 0.30) <= 0.005);
  // The interior bands (the box shrunk by two largest diameters on every side) against a brute
  // force count: the points of a 0.05 mm grid that fall in a disk, band by band.
  const double trim = s["y_bottom_interior"][0];
  CHECK(trim == Approx(2.0 * 0.009));  // two of the default grading's largest diameters
  CHECK(s["y_top_interior"][2] == Approx(height - trim));
  const double step = 5e-5;
  for (std::size_t b = 0; b < 3; ++b) {
    const double y0 = s["y_bottom_interior"][b], y1 = s["y_top_interior"][b], x0 = trim, x1 = w - trim;
    std::int64_t inside = 0;
    for (std::size_t k = 0; k < fin.rows(); ++k) {
      const double xc = fin["x"][k], yc = fin["y"][k], rr = fin["r"][k];
      const auto first = [&](double lo, double c) { return std::ceil((std::max(lo, c - rr) - lo) / step - 0.5); };
      for (double i = first(x0, xc); x0 + (i + 0.5) * step < std::min(x1, xc + rr); ++i)
        for (double j = first(y0, yc); y0 + (j + 0.5) * step < std::min(y1, yc + rr); ++j) {
          const double dx = x0 + (i + 0.5) * step - xc, dy = y0 + (j + 0.5) * step - yc;
          inside += dx * dx + dy * dy < rr * rr ? 1 : 0;
        }
    }
    const double solid_b = static_cast<double>(inside) * step * step;
    CHECK(s["e_interior"][b] == Approx((x1 - x0) * (y1 - y0) / solid_b - 1.0).margin(0.003));
  }
}

TEST_CASE("a specimen box too small for an interior leaves specimen.csv's interior columns empty", "[stages]") {
  // Six disks of the default grading: the box is narrower than four largest diameters.
  const auto r =
      run_scene("stages/ucm_tiny", "[specimen]\ncount = 6\nvoid_ratio = 0.4\nlayers = 2\n\n[run]\nsteps = 1\n");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto s = Csv::read(r.out_dir / "specimen.csv");
  REQUIRE(s.rows() == 2);
  for (std::size_t b = 0; b < 2; ++b) {
    CHECK(std::isfinite(s["e"][b]));
    CHECK(std::isnan(s["e_interior"][b]));
    CHECK(std::isnan(s["y_bottom_interior"][b]));
  }
}

TEST_CASE(
    "a bonded specimen yields in isotropic compression later than the unbonded one, the later the stronger its bonds",
    "[stages]") {
  // One loose packing (e = 0.29 after consolidation, held by a preparation friction of 5), bonded
  // with R_t = 0, 5 and 20 kN/m, compressed isotropically with friction 0.2 (docs/results.md).
  // Yield: the first pressure at which the void ratio falls 0.01 below its value at bonding.
  const std::string pressures = "[25e3, 50e3, 100e3, 200e3, 400e3, 800e3, 1.6e6, 3.2e6, 6.4e6]";
  const double rts[3] = {0.0, 5e3, 20e3};
  std::vector<std::vector<double>> e(3), m(3);
  for (int k = 0; k < 3; ++k) {
    std::ostringstream scene;
    scene << "[specimen]\ncount = 300\nvoid_ratio = 0.30\nseed = 3\n\n[material]\nstiffness_set = "
             "\"rod_per_length\"\n\n[run]\ndt_factor = 0.25\n\n[output]\nevery = 5000\n\n[[stages]]\nkind = "
             "\"consolidate\"\nstress = 12.5e3\nfriction = 5\n";
    if (rts[k] > 0) scene << "\n[[stages]]\nkind = \"bond\"\nRt = " << num(rts[k]) << "\n";
    scene << "\n[[stages]]\nkind = \"isotropic\"\npressures = " << pressures << "\n";
    const auto r = run_scene("stages/yield_" + std::to_string(k), scene.str());
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const auto s = stages_csv(r);
    for (std::size_t i = 0; i < s.rows(); ++i)
      if (s["stage"][i] == s["stage"][s.rows() - 1]) {  // the isotropic stage's rows
        e[static_cast<std::size_t>(k)].push_back(s["e"][i]);
        m[static_cast<std::size_t>(k)].push_back(s["m"][i]);
      }
    REQUIRE(e[static_cast<std::size_t>(k)].size() == 9);
    e[static_cast<std::size_t>(k)].insert(e[static_cast<std::size_t>(k)].begin(), s["e"][0]);  // at bonding
    m[static_cast<std::size_t>(k)].insert(m[static_cast<std::size_t>(k)].begin(), 0.0);
  }
  std::size_t yield[3];
  for (std::size_t k = 0; k < 3; ++k) {
    yield[k] = e[k].size();
    for (std::size_t i = 1; i < e[k].size(); ++i)
      if (e[k][i] < e[k][0] - 0.01) {
        yield[k] = i;
        break;
      }
  }
  CAPTURE(yield[0], yield[1], yield[2]);
  REQUIRE(yield[2] < e[2].size());  // every specimen yields by 6.4 MPa
  CHECK(yield[0] < yield[1]);
  CHECK(yield[1] < yield[2]);
  for (std::size_t k = 1; k < 3; ++k) {
    CAPTURE(k, m[k][yield[k] - 1], m[k][yield[k]]);
    CHECK(m[k][yield[k] - 1] < 0.01);  // bonds hold before yield
    CHECK(m[k][yield[k]] > 0.05);      // and break at it
  }
  // After yield the weaker bonded specimen's curve converges on the unbonded one.
  const std::size_t before = yield[1] - 1, last = e[0].size() - 1;
  CAPTURE(e[1][before] - e[0][before], e[1][last] - e[0][last]);
  CHECK(e[1][before] - e[0][before] > 0.02);
  CHECK(std::fabs(e[1][last] - e[0][last]) < 0.3 * (e[1][before] - e[0][before]));
}

TEST_CASE("radius expansion fills the box at the target void ratio, at full radii, in uniform bands, ids in space",
          "[stages]") {
  const auto r = run_scene("stages/expansion", specimen_scene("method = \"expansion\"\ncount = 800\nvoid_ratio = "
                                                              "0.30\nlayers = 4\nseed = 3\nfriction = 0.35\n"));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto h = Csv::read(r.out_dir / "history.csv");
  const auto fin = Csv::read(r.out_dir / "final.csv");
  const auto s = Csv::read(r.out_dir / "specimen.csv");
  REQUIRE(fin.rows() == 800);
  REQUIRE(s.rows() == 4);
  // Every disk at its full size: the grading's range, and the box the walls enclose equals
  // (1 + e) times the disks' area (it would be 2 % too large with every radius 1 % short).
  double solid = 0, dmax_seen = 0;
  for (std::size_t k = 0; k < fin.rows(); ++k) {
    const double rk = fin["r"][k];
    CHECK(rk >= 0.003);
    CHECK(rk <= 0.0045);
    dmax_seen = std::max(dmax_seen, 2 * rk);
    solid += kPi * rk * rk;
  }
  const double height = s["y_top"][3], width = height;  // a square box (no width given)
  CHECK(std::fabs(width * height / solid - 1.30) <= 1e-9);
  CHECK(std::fabs(h["e"][0] - 0.30) <= 1e-9);
  double solid_bands = 0;
  for (std::size_t b = 0; b < 4; ++b) {
    const double band = width * (s["y_top"][b] - s["y_bottom"][b]);
    solid_bands += band / (1.0 + s["e"][b]);
    CHECK(std::fabs(s["e"][b] - 0.30) < 0.03);  // no wall moved: no band is compacted more
  }
  CHECK(std::fabs(solid_bands / solid - 1.0) < 1e-9);
  // The disks grew into each other without a large overlap, and at rest.
  CHECK(h["overlap_max"][0] < 0.01 * 0.006);
  // Ids follow space: consecutive ids lie in the same band of one largest diameter or the next
  // (their mean vertical distance is a fraction of a diameter; in random order it is H / 3).
  double dy = 0;
  for (std::size_t k = 1; k < fin.rows(); ++k) dy += std::fabs(fin["y"][k] - fin["y"][k - 1]);
  CHECK(dy / static_cast<double>(fin.rows() - 1) < 0.5 * dmax_seen);
}

TEST_CASE("an expanded specimen consolidated at its generation friction keeps its target void ratio (0.28 to 0.34)",
          "[stages]") {
  auto scene = [](double e, double mu, int seed) { return expansion_consolidation(1000, e, mu, seed, 1000); };
  const double e[3] = {0.28, 0.32, 0.34};
  const auto runs = run_scenes({{"stages/expansion_e28", scene(0.28, 0.35, 2)},
                                {"stages/expansion_e32", scene(0.32, 0.5, 1)},
                                {"stages/expansion_e34", scene(0.34, 0.8, 2)}});
  for (int k = 0; k < 3; ++k) {
    const auto& run = runs[static_cast<std::size_t>(k)];
    INFO("target e = " << e[k] << ": " << run.err);
    REQUIRE(run.exit_code == 0);
    const auto st = stages_csv(run);
    REQUIRE(st.rows() == 1);
    CHECK(std::fabs(st["p"][0] - 12.5e3) <= 0.01 * 12.5e3);
    CHECK(std::fabs(st["e"][0] - e[k]) <= 0.005);
    CHECK(st["e"][0] <= e[k]);  // a consolidation compacts, never loosens
  }
}

TEST_CASE("radius expansion refuses a start fraction random addition cannot place", "[stages]") {
  const auto r = run_scene("stages/expansion_too_dense",
                           specimen_scene("method = \"expansion\"\ncount = 400\nstart_fraction = 0.59\n"));
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("cannot be placed without overlap at an area fraction of 0.59") != std::string::npos);
  CHECK(r.err.find("lower start_fraction") != std::string::npos);
}

TEST_CASE("a stage's global_damping reaches the disks, and the next stage goes back to [damping]'s", "[stages]") {
  // A lone disk: 400 steps under global damping c slow it by (1 - c dt / 2)^(2 x 400), then 300
  // steps of a stage without the key (the scene's global = 0) leave its velocity alone.
  const double c = 300.0, dt = 1e-5, v0 = 0.5;
  const std::string scene = fmt::format(
      "particles = [{{id = 1, x = 0.0, y = 0.0, r = 0.004, vx = {}}}]\n[run]\ndt = {}\n"
      "[[stages]]\nkind = \"run\"\nsteps = 400\nglobal_damping = {}\n[[stages]]\nkind = \"run\"\nsteps = 300\n",
      v0, dt, c);
  const auto r = run_scene("stages/global_damping", scene);
  REQUIRE(r.exit_code == 0);
  const auto fin = Csv::read(r.out_dir / "final.csv");
  REQUIRE(fin.rows() == 1);
  CHECK(fin["vx"][0] == Approx(v0 * std::pow(1.0 - 0.5 * c * dt, 800)).epsilon(1e-12));
  CHECK(fin["vy"][0] == 0.0);
}
