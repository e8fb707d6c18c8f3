/// \file test_scene.cpp
/// Bad input is refused before anything runs, through the real command line: every user error
/// exits with code 2 and prints exactly one line on stderr, "bdem: FILE:LINE: KEY: what was
/// expected", and leaves the --out folder as it was (docs/scene-format.md).
///
/// Each case runs `bdem run scene.toml --out out --overwrite` in a fresh folder whose out/ holds
/// a marker history.csv; the cases of one TEST_CASE run concurrently to keep the file fast.
#include <fmt/format.h>
#include <sys/wait.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "io/scene.hpp"

namespace fs = std::filesystem;

namespace {

/// Open MPI's singleton start-up spawns a daemon and takes most of a second; these settings
/// keep one-rank runs under 0.1 s (MPICH ignores them). Isolated singletons all use the same
/// session folder name, so each run gets its own base folder (orte_tmpdir_base) to start in.
constexpr const char* kFastMpi =
    "OMPI_MCA_ess_singleton_isolated=1 OMPI_MCA_btl=self OMPI_MCA_pml=ob1 OMPI_MCA_mtl='^all' OMPI_MCA_osc='^all'";

constexpr const char* kMarker = "marker: output of an earlier run\n";

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void spit(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> v;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) v.push_back(l);
  return v;
}

/// A fresh, empty folder for one case.
fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::path(BDEM_TEST_TMP) / "scene" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string shell_quote(const std::string& s) {
  std::string o = "'";
  for (const char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  o += '\'';
  return o;
}

struct Outcome {
  int code = -1;
  std::string out, err;
  std::vector<std::string> err_lines;
};

/// Runs bdem with `args` in `dir`, stdout and stderr to files there; `env` is prefixed to the
/// command (VAR=value ..., or a shell command ending in ';').
Outcome run_bdem_env(const fs::path& dir, const std::vector<std::string>& args, const std::string& env) {
  std::string cmd = fmt::format("cd {} && {} OMPI_MCA_orte_tmpdir_base={} {} {}", shell_quote(dir.string()), env,
                                shell_quote((dir / "mpi").string()), kFastMpi, shell_quote(BDEM_EXE));
  for (const auto& a : args) cmd += fmt::format(" {}", shell_quote(a));
  cmd += " >stdout.txt 2>stderr.txt";
  const int st = std::system(cmd.c_str());
  Outcome o;
  o.code = (st != -1 && WIFEXITED(st)) ? WEXITSTATUS(st) : -1;
  o.out = slurp(dir / "stdout.txt");
  o.err = slurp(dir / "stderr.txt");
  o.err_lines = lines_of(o.err);
  return o;
}

/// Runs bdem with `args` in `dir`, stdout and stderr to files there.
Outcome run_bdem(const fs::path& dir, const std::vector<std::string>& args) { return run_bdem_env(dir, args, ""); }

/// 1-based number of the first line of `text` that contains `needle`.
int line_of(const std::string& text, const std::string& needle) {
  const auto lines = lines_of(text);
  for (std::size_t k = 0; k < lines.size(); ++k)
    if (lines[k].find(needle) != std::string::npos) return static_cast<int>(k) + 1;
  throw std::invalid_argument(fmt::format("test bug: '{}' is not in the scene", needle));
}

/// "scene.toml:LINE: KEY:" for the line of `text` holding `needle`.
std::string at(const std::string& text, const std::string& needle, const std::string& key) {
  return fmt::format("scene.toml:{}: {}:", line_of(text, needle), key);
}

/// `text` with its one occurrence of `from` replaced by `to`.
std::string edit(const std::string& text, const std::string& from, const std::string& to) {
  const auto p = text.find(from);
  if (p == std::string::npos || text.find(from, p + 1) != std::string::npos)
    throw std::invalid_argument(fmt::format("test bug: '{}' is not in the scene exactly once", from));
  return text.substr(0, p) + to + text.substr(p + from.size());
}

/// Two touching, bonded disks resting on a floor: valid; each case breaks one thing.
const std::string kBase = R"(# two bonded disks on a floor
particles = [
  {id = 1, x = 0.0, y = 0.01, r = 0.005},
  {id = 2, x = 0.01, y = 0.01, r = 0.005},
]

[material]
density = 2650.0
thickness = 1.0

[bond]
Rt = 1e3
pairs = [[1, 2]]

[[walls]]
name = "floor"
point = [-1.0, 0.0]
normal = [0.0, 1.0]

[run]
steps = 10
dt_factor = 0.2
)";

/// kBase with its particles read from pack.csv.
const std::string kPacked = edit(kBase,
                                 R"(particles = [
  {id = 1, x = 0.0, y = 0.01, r = 0.005},
  {id = 2, x = 0.01, y = 0.01, r = 0.005},
]
)",
                                 "[packing]\nfile = \"pack.csv\"\n");

struct Case {
  std::string name;                                             ///< folder under BDEM_TEST_TMP/scene
  std::string scene;                                            ///< scene.toml
  std::vector<std::string> expect;                              ///< substrings of the one stderr line
  std::vector<std::string> extra = {};                          ///< more arguments (--set ...)
  std::vector<std::pair<std::string, std::string>> files = {};  ///< more files next to the scene
  std::string scene_arg = "scene.toml";
  bool cli = true;       ///< through the bdem command line; else load_scene in this process
  std::string env = "";  ///< environment of the command line (VAR=value ...)
};

/// A case checked in this process (load_scene), for the variants of a case the CLI already
/// covers: starting bdem costs ~0.1 s, load_scene microseconds.
Case in_process(Case c) {
  c.cli = false;
  return c;
}

/// Writes the files of a case into a fresh folder, with out/history.csv as a marker.
fs::path prepare(const Case& c) {
  const fs::path dir = fresh_dir(c.name);
  spit(dir / "scene.toml", c.scene);
  for (const auto& [name, text] : c.files) spit(dir / name, text);
  fs::create_directories(dir / "out");
  spit(dir / "out" / "history.csv", kMarker);
  return dir;
}

/// The CLI cases run as `bdem run SCENE --out out --overwrite EXTRA` and must exit with 2, one
/// line on stderr naming what `expect` lists, nothing on stdout and out/ untouched. The other
/// cases must make load_scene throw a one-line SceneError naming the same.
void expect_refused(const std::vector<Case>& cases) {
  std::vector<std::future<Outcome>> runs(cases.size());
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    if (!c.cli) continue;
    std::vector<std::string> args = {"run", c.scene_arg, "--out", "out", "--overwrite"};
    args.insert(args.end(), c.extra.begin(), c.extra.end());
    runs[k] = std::async(std::launch::async, run_bdem_env, prepare(c), args, c.env);
  }
  for (const Case& c : cases) {
    if (c.cli) continue;
    const fs::path dir = prepare(c);
    std::vector<std::string> sets;
    for (std::size_t k = 0; k + 1 < c.extra.size(); ++k)
      if (c.extra[k] == "--set") sets.push_back(c.extra[k + 1]);
    INFO("case " << c.name << " (in process)");
    // Paths in messages as the CLI run gives them (the CLI runs use absolute paths).
    const fs::path cwd = fs::current_path();
    fs::current_path(dir);
    std::string m, other;
    try {
      (void)bdem::load_scene(c.scene_arg, sets);
    } catch (const bdem::SceneError& e) {
      m = e.what();
    } catch (const std::exception& e) {
      other = e.what();
    }
    fs::current_path(cwd);
    INFO("message: " << m << other);
    CHECK(other.empty());  // bad input is a SceneError, nothing else
    CHECK(!m.empty());     // and it is refused
    CHECK(m.find('\n') == std::string::npos);
    for (const auto& x : c.expect) {
      INFO("expected in the message: " << x);
      CHECK(m.find(x) != std::string::npos);
    }
  }
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    if (!c.cli) continue;
    const Outcome o = runs[k].get();
    INFO("case " << c.name << "\nstderr: " << o.err << "stdout: " << o.out);
    CHECK(o.code == 2);
    REQUIRE(o.err_lines.size() == 1);
    const std::string& line = o.err_lines[0];
    CHECK(line.rfind("bdem: ", 0) == 0);
    for (const auto& e : c.expect) {
      INFO("expected in the message: " << e);
      CHECK(line.find(e) != std::string::npos);
    }
    CHECK(o.out.empty());
    const fs::path out = fs::path(BDEM_TEST_TMP) / "scene" / c.name / "out";
    CHECK(slurp(out / "history.csv") == kMarker);
    CHECK(std::distance(fs::directory_iterator(out), fs::directory_iterator()) == 1);
  }
}

}  // namespace

TEST_CASE("scene: unknown keys are refused, with a hint", "[scene]") {
  const std::string typo = edit(kBase, "steps = 10", "stpes = 10");
  const std::string top = edit(kBase, "\n[material]", "colour = \"red\"\n\n[material]");
  const std::string inl =
      edit(kBase, "{id = 1, x = 0.0, y = 0.01, r = 0.005}", "{id = 1, x = 0.0, y = 0.01, r = 0.005, m = 1}");
  const std::string table = kBase + "\n[outptu]\nevery = 5\n";
  const std::string wall = edit(kBase, "normal = [0.0, 1.0]", "normall = [0.0, 1.0]");
  const std::string bond = edit(kBase, "Rt = 1e3", "Rt = 1e3\nrs = 1e3");
  // The TOML gotcha: particles written below [run] belong to [run].
  const std::string below = edit(edit(kBase, "\nsteps = 10\ndt_factor = 0.2\n", "\n"), "[run]",
                                 "[run]\nsteps = 10\nparticles = [{id = 3, x = 0.0, y = 0.02, r = 0.004}]");
  const std::string wrong_table = edit(kBase, "dt_factor = 0.2", "dt_factor = 0.2\nevery = 5");
  const std::string top_run = edit(kBase, "\n[material]", "steps = 5\n\n[material]");
  expect_refused({
      {"unknown_typo_run_stpes", typo, {at(typo, "stpes", "run.stpes"), "unknown key", "did you mean 'steps'?"}},
      {"unknown_top_level", top, {at(top, "colour", "colour"), "unknown key"}},
      {"unknown_in_inline_particle", inl, {at(inl, "m = 1", "particles[0].m"), "unknown key"}},
      in_process({"unknown_table", table, {at(table, "[outptu]", "outptu"), "unknown key", "did you mean 'output'?"}}),
      in_process({"unknown_in_wall", wall, {at(wall, "normall", "walls[0].normall"), "did you mean 'normal'?"}}),
      in_process({"unknown_case_of_key", bond, {at(bond, "rs = 1e3", "bond.rs"), "did you mean 'Rs'?"}}),
      {"unknown_top_level_key_below_header",
       below,
       {at(below, "particles = [{id = 3", "run.particles"), "top-level key", "below the [run] header"}},
      in_process(
          {"unknown_key_of_another_table", wrong_table, {at(wrong_table, "every = 5", "run.every"), "[output]"}}),
      in_process({"unknown_table_key_at_top_level", top_run, {at(top_run, "steps = 5", "steps"), "[run]"}}),
  });
}

TEST_CASE("scene: values of the wrong type are refused", "[scene]") {
  const std::string str = edit(kBase, "density = 2650.0", "density = \"2650\"");
  const std::string flt = edit(kBase, "steps = 10", "steps = 10.5");
  const std::string bln = edit(kBase, "Rt = 1e3", "Rt = 1e3\nall_contacts = 1");
  const std::string arr = edit(kBase, "point = [-1.0, 0.0]", "point = [-1.0, 0.0, 0.0]");
  const std::string id = edit(kBase, "{id = 2,", "{id = \"2\",");
  const std::string tab =
      edit(edit(kBase, "[run]\nsteps = 10\ndt_factor = 0.2\n", ""), "\n[material]", "run = 5\n\n[material]");
  const std::string name = edit(kBase, "name = \"floor\"", "name = 3");
  expect_refused({
      {"type_string_for_number", str, {at(str, "density", "material.density"), "expected a number, got a string"}},
      {"type_float_for_integer", flt, {at(flt, "steps", "run.steps"), "expected an integer, got a float"}},
      in_process(
          {"type_integer_for_boolean", bln, {at(bln, "all_contacts", "bond.all_contacts"), "expected true or false"}}),
      in_process({"type_three_numbers_for_a_point", arr, {at(arr, "point", "walls[0].point"), "two numbers"}}),
      in_process(
          {"type_string_for_id", id, {at(id, "{id = \"2\"", "particles[1].id"), "expected an integer particle id"}}),
      in_process({"type_number_for_table", tab, {at(tab, "run = 5", "run"), "expected a table"}}),
      in_process({"type_number_for_string", name, {at(name, "name = 3", "walls[0].name"), "expected a string"}}),
  });
}

TEST_CASE("scene: a stage's damping frame and rotation, and the rebuild frame", "[scene]") {
  const std::string staged = edit(kBase, "[run]\nsteps = 10\ndt_factor = 0.2\n", "[run]\ndt_factor = 0.2\n") +
                             "\n[[stages]]\nkind = \"run\"\nsteps = 5\n";
  const std::string bad = staged + "damping_frame = \"affin\"\n";
  const std::string nobox = staged + "damping_frame = \"affine\"\n";
  const std::string rot = staged + "rotation = 0\n";
  const std::string rebuild = edit(kBase, "steps = 10", "steps = 10\nrebuild_frame = \"rest\"");
  expect_refused({
      in_process({"rebuild_frame_unknown",
                  rebuild,
                  {at(rebuild, "rebuild_frame", "run.rebuild_frame"), "\"box\" or \"absolute\""}}),
      in_process(
          {"frame_unknown", bad, {at(bad, "damping_frame", "stages[0].damping_frame"), "\"affine\" or \"absolute\""}}),
      in_process({"frame_affine_without_box",
                  nobox,
                  {at(nobox, "damping_frame", "stages[0].damping_frame"), "box of four walls"}}),
      in_process({"rotation_not_boolean", rot, {at(rot, "rotation", "stages[0].rotation"), "expected true or false"}}),
  });
}

TEST_CASE("scene: a servo stage needs one wall of each normal +x, -x, +y and -y, not four axis walls", "[scene]") {
  // Four axis-aligned walls (the floor and three more) with two of normal +x: no box of four.
  const std::string walls =
      "\n[[walls]]\nname = \"left\"\npoint = [-0.02, 0.0]\nnormal = [1.0, 0.0]\n"
      "\n[[walls]]\nname = \"left2\"\npoint = [-0.03, 0.0]\nnormal = [1.0, 0.0]\n"
      "\n[[walls]]\nname = \"top\"\npoint = [0.0, 0.05]\nnormal = [0.0, -1.0]\n";
  const std::string text = edit(kBase, "[run]\nsteps = 10\ndt_factor = 0.2\n", "[run]\ndt_factor = 0.2\n") + walls +
                           "\n[[stages]]\nkind = \"consolidate\"\nstress = 1e4\n";
  expect_refused({in_process({"consolidate_without_box",
                              text,
                              {at(text, "[[stages]]", "stages[0].kind"),
                               "a consolidate stage needs a box of four walls with normals +x, -x, +y and -y"}})});
}

TEST_CASE("scene: a biaxial stage refuses the equilibrium key it would not use, and takes its quasi-static ones",
          "[scene]") {
  const std::string staged =
      edit(kBase, "[run]\nsteps = 10\ndt_factor = 0.2\n", "[run]\ndt_factor = 0.2\n") +
      "\n[[stages]]\nkind = \"biaxial\"\nconfining = 1e5\nstrain_rate = 1.0\naxial_strain = 0.01\n";
  const std::string text = staged + "balance_tol = 1\n";
  expect_refused({in_process({"biaxial_balance_tol",
                              text,
                              {at(text, "balance_tol = 1", "stages[0].balance_tol"), "ends at its axial_strain"}})});
  // stress_tol, unbalanced_tol and check_every say what quasi-static means for the stage.
  auto load = [](const std::string& name, const std::string& scene) {
    const fs::path dir = fresh_dir("scene_quasistatic/" + name);
    spit(dir / "scene.toml", scene);
    return bdem::load_scene((dir / "scene.toml").string());
  };
  // (A box of four walls, which a biaxial stage needs to run.)
  const std::string boxed =
      edit(staged, "[[stages]]", "[box]\nxmin = -0.02\nxmax = 0.03\nymin = 0.0\nymax = 0.03\n\n[[stages]]");
  const bdem::Scene s = load("given", boxed + "stress_tol = 0.05\nunbalanced_tol = 0.01\ncheck_every = 50\n");
  REQUIRE(s.stages.size() == 1);
  CHECK(s.stages[0].stress_tol == 0.05);
  CHECK(s.stages[0].unbalanced_tol == 0.01);
  CHECK(s.stages[0].check_every == 50);
  // Its defaults: the servo at full gain, the side walls as a pair, a ramp over 1 % (at most
  // half the stage), a 2 % rms tolerance on the confining.
  const bdem::Scene d = load("defaults", boxed);
  CHECK(d.stages[0].servo_gain == 1.0);
  CHECK(d.stages[0].paired_walls);
  CHECK(std::get<bdem::stage::Biaxial>(d.stages[0].params).ramp_strain == 0.005);
  CHECK(d.stages[0].stress_tol == 0.02);
}

TEST_CASE("scene: global damping needs c dt < 1, in [damping] and in a stage", "[scene]") {
  const std::string top = kBase + "\n[damping]\nglobal = 1e9\n";
  const std::string staged = edit(kBase, "[run]\nsteps = 10\ndt_factor = 0.2\n", "[run]\ndt_factor = 0.2\n") +
                             "\n[[stages]]\nkind = \"run\"\nsteps = 5\nglobal_damping = 1e9\n";
  const std::string negative = kBase + "\n[damping]\nglobal = -1\n";
  expect_refused(
      {in_process({"global_damping_top", top, {at(top, "global = 1e9", "damping.global"), "c dt < 1"}}),
       in_process(
           {"global_damping_stage", staged, {at(staged, "global_damping", "stages[0].global_damping"), "c dt < 1"}}),
       in_process({"global_damping_negative", negative, {at(negative, "global = -1", "damping.global")}})});
}

TEST_CASE("scene: a specimen's method and the keys of each method", "[scene]") {
  const std::string base =
      "[specimen]\ncount = 50\n\n[run]\ndt_factor = 0.2\n\n[[stages]]\nkind = \"run\"\nsteps = 5\n";
  const std::string bad = edit(base, "count = 50\n", "count = 50\nmethod = \"expand\"\n");
  const std::string ucm_key = edit(base, "count = 50\n", "count = 50\nmethod = \"expansion\"\nundercompaction = 0.1\n");
  const std::string exp_key = edit(base, "count = 50\n", "count = 50\nstart_fraction = 0.3\n");
  const std::string range = edit(base, "count = 50\n", "count = 50\nmethod = \"expansion\"\nstart_fraction = 0.6\n");
  expect_refused({
      {"specimen_method_unknown", bad, {at(bad, "method", "specimen.method"), "\"undercompaction\" or \"expansion\""}},
      in_process({"specimen_undercompaction_in_expansion",
                  ucm_key,
                  {at(ucm_key, "undercompaction =", "specimen.undercompaction"), "method = \"undercompaction\" only"}}),
      in_process({"specimen_start_fraction_in_undercompaction",
                  exp_key,
                  {at(exp_key, "start_fraction", "specimen.start_fraction"), "method = \"expansion\" only"}}),
      in_process({"specimen_start_fraction_range",
                  range,
                  {at(range, "start_fraction", "specimen.start_fraction"), "[0.05, 0.6)"}}),
  });
}

TEST_CASE("scene: radii, masses and finite numbers", "[scene]") {
  const std::string r0 =
      edit(kBase, "{id = 2, x = 0.01, y = 0.01, r = 0.005}", "{id = 2, x = 0.01, y = 0.01, r = 0.0}");
  const std::string rneg =
      edit(kBase, "{id = 1, x = 0.0, y = 0.01, r = 0.005}", "{id = 1, x = 0.0, y = 0.01, r = -0.005}");
  const std::string rmiss = edit(kBase, "{id = 2, x = 0.01, y = 0.01, r = 0.005}", "{id = 2, x = 0.01, y = 0.01}");
  const std::string rho0 = edit(kBase, "density = 2650.0", "density = 0.0");
  const std::string tneg = edit(kBase, "thickness = 1.0", "thickness = -1.0");
  const std::string nan = edit(kBase, "{id = 1, x = 0.0,", "{id = 1, x = nan,");
  const std::string inf = edit(kBase, "density = 2650.0", "density = inf");
  const std::string ninf = edit(kBase, "point = [-1.0, 0.0]", "point = [-inf, 0.0]");
  const std::string rtnan = edit(kBase, "Rt = 1e3", "Rt = nan");
  const std::string tiny =
      edit(kBase, "{id = 2, x = 0.01, y = 0.01, r = 0.005}", "{id = 2, x = 0.01, y = 0.01, r = 1e-200}");
  expect_refused({
      in_process({"radius_without_a_mass", tiny, {at(tiny, "{id = 2", "particles[1].r"), "moment of inertia"}}),
      {"radius_zero", r0, {at(r0, "{id = 2", "particles[1].r"), "expected a positive number, got 0"}},
      in_process(
          {"radius_negative", rneg, {at(rneg, "{id = 1", "particles[0].r"), "expected a positive number, got -0.005"}}),
      in_process({"radius_missing", rmiss, {at(rmiss, "{id = 2", "particles[1].r"), "missing"}}),
      {"density_zero", rho0, {at(rho0, "density", "material.density"), "expected a positive number, got 0"}},
      in_process(
          {"thickness_negative", tneg, {at(tneg, "thickness", "material.thickness"), "expected a positive number"}}),
      {"nan_coordinate", nan, {at(nan, "{id = 1", "particles[0].x"), "expected a finite number, got nan"}},
      in_process({"inf_density", inf, {at(inf, "density", "material.density"), "expected a finite number, got inf"}}),
      in_process({"inf_wall_point", ninf, {at(ninf, "point", "walls[0].point"), "expected a finite number, got -inf"}}),
      in_process({"nan_strength", rtnan, {at(rtnan, "Rt = nan", "bond.Rt"), "expected a finite number, got nan"}}),
  });
}

TEST_CASE("scene: duplicate particle ids, inline and in a packing", "[scene]") {
  const std::string dup = edit(kBase, "{id = 2,", "{id = 1,");
  const std::string csv = "id,x,y,r\n1,0.0,0.01,0.005\n2,0.01,0.01,0.005\n2,0.02,0.01,0.005\n";
  const std::string both =
      edit(kPacked, "[packing]", "particles = [{id = 2, x = 0.0, y = 0.02, r = 0.004}]\n\n[packing]");
  const std::string csv2 = "id,x,y,r\n1,0.0,0.01,0.005\n2,0.01,0.01,0.005\n";
  expect_refused({
      {"duplicate_id_inline",
       dup,
       {at(dup, "{id = 1, x = 0.01", "particles[1].id"), "duplicate particle id 1",
        fmt::format("also at scene.toml:{}", line_of(dup, "{id = 1, x = 0.0,"))}},
      {"duplicate_id_csv",
       kPacked,
       {"pack.csv:4: column id: duplicate particle id 2", "also at pack.csv:3"},
       {},
       {{"pack.csv", csv}}},
      in_process({"duplicate_id_inline_and_csv",
                  both,
                  {"pack.csv:3: column id: duplicate particle id 2",
                   fmt::format("also at scene.toml:{}", line_of(both, "{id = 2"))},
                  {},
                  {{"pack.csv", csv2}}}),
  });
}

TEST_CASE("scene: two disks on one centre, or overlapping by more than half the smaller radius, are refused",
          "[scene]") {
  const std::string third = "  {id = 2, x = 0.01, y = 0.01, r = 0.005},\n";
  const auto with = [&](const std::string& disk) { return edit(kBase, third, third + "  " + disk + ",\n"); };
  const std::string same = with("{id = 3, x = 0.0, y = 0.01, r = 0.004}");
  const std::string deep = with("{id = 3, x = 0.004, y = 0.01, r = 0.004}");
  const std::string two_fixed = with(
      "{id = 3, x = 0.05, y = 0.01, r = 0.004, motion = \"fixed\"},\n"
      "  {id = 4, x = 0.05, y = 0.01, r = 0.004, motion = \"fixed\"}");
  const std::string csv = "id,x,y,r\n1,0.0,0.01,0.005\n2,0.01,0.01,0.005\n3,0.0,0.01,0.005\n";
  const std::string both =
      edit(kPacked, "[packing]", "particles = [{id = 7, x = 0.01, y = 0.01, r = 0.004}]\n\n[packing]");
  // Deep overlaps across the boundaries of the check's cells (side 2 r_max = 0.01 m): along x,
  // along y, and along both diagonals; no other disk is near.
  std::vector<Case> cross;
  const std::vector<std::pair<std::string, std::string>> pairs = {{"x", "0.0995,0.05,0.005\n4,0.1005,0.05"},
                                                                  {"y", "0.05,0.0995,0.005\n4,0.05,0.1005"},
                                                                  {"xy", "0.0995,0.0995,0.005\n4,0.1005,0.1005"},
                                                                  {"anti", "0.1005,0.0995,0.005\n4,0.0995,0.1005"}};
  for (const auto& [name, rows] : pairs)
    cross.push_back(
        in_process({"overlap_across_cells_" + name,
                    kPacked,
                    {"pack.csv:5: column x: particles 4 and 3 (pack.csv:4) overlap by 0.00"},
                    {},
                    {{"pack.csv", "id,x,y,r\n1,0.0,0.01,0.005\n2,0.01,0.01,0.005\n3," + rows + ",0.005\n"}}}));
  std::vector<Case> cases = {
      {"same_centre_inline",
       same,
       {at(same, "{id = 3", "particles[2].x"), "particle 3 has the same centre (0, 0.01) as particle 1",
        fmt::format("(scene.toml:{})", line_of(same, "{id = 1"))}},
      {"same_centre_csv",
       kPacked,
       {"pack.csv:4: column x: particle 3 has the same centre (0, 0.01) as particle 1 (pack.csv:2)"},
       {},
       {{"pack.csv", csv}}},
      in_process({"same_centre_inline_and_csv",
                  both,
                  {"pack.csv:3: column x: particle 2 has the same centre (0.01, 0.01) as particle 7",
                   fmt::format("(scene.toml:{})", line_of(both, "{id = 7"))},
                  {},
                  {{"pack.csv", "id,x,y,r\n1,0.0,0.01,0.005\n2,0.01,0.01,0.005\n"}}}),
      {"overlap_deep",
       deep,
       {at(deep, "{id = 3", "particles[2].x"), "particles 3 and 1", "overlap by 0.005 m",
        "more than half the smaller radius (0.004 m)"}},
      in_process(
          {"same_centre_two_fixed",
           two_fixed,
           {at(two_fixed, "{id = 4", "particles[3].x"), "particle 4 has the same centre (0.05, 0.01) as particle 3"}}),
  };
  cases.insert(cases.end(), cross.begin(), cross.end());
  expect_refused(cases);

  // Accepted: an overlap just under half the smaller radius, and two fixed disks overlapping
  // deeply (a rough wall of fixed disks may overlap as it likes).
  const std::string shallow = with("{id = 3, x = 0.0, y = 0.0171, r = 0.004}");  // overlap 1.9 mm
  const std::string fixed = with(
      "{id = 3, x = 0.05, y = 0.01, r = 0.004, motion = \"fixed\"},\n"
      "  {id = 4, x = 0.052, y = 0.01, r = 0.004, motion = \"fixed\"}");
  for (const auto& [name, text] : {std::pair{"overlap_shallow", shallow}, std::pair{"overlap_fixed", fixed}}) {
    const fs::path dir = fresh_dir(name);
    spit(dir / "scene.toml", text);
    const Outcome o = run_bdem(dir, {"check", "scene.toml"});
    INFO(name << ": " << o.err);
    CHECK(o.code == 0);
  }
}

TEST_CASE("scene: a packing of 90,000 disks with one disk on another's centre names both", "[scene]") {
  // The check sorts the disks into cells: it finds the one pair among 90,000 disks at once.
  std::string csv = "id,x,y,r\n";
  int id = 1;
  for (int j = 0; j < 300; ++j)
    for (int i = 0; i < 300; ++i) csv += fmt::format("{},{},{},0.004\n", id++, 0.01 + 0.0081 * i, 0.01 + 0.0081 * j);
  // Disk 45151 (row 150, column 150) is at line 45152; its twin comes last.
  csv += fmt::format("{},{},{},0.003\n", id, 0.01 + 0.0081 * 150, 0.01 + 0.0081 * 150);
  const std::string twin_line = fmt::format("pack.csv:{}", id + 1);
  expect_refused({{"same_centre_large_packing",
                   kPacked,
                   {twin_line + ": column x: particle 90001 has the same centre", "as particle 45151 (pack.csv:45152)"},
                   {},
                   {{"pack.csv", csv}}}});
}

TEST_CASE("scene: integers outside the 64-bit range are refused with the key's range", "[scene]") {
  const std::string big = edit(kBase, "steps = 10", "steps = 99999999999999999999");
  const std::string hex = edit(kBase, "steps = 10", "steps = 0xffff_ffff_ffff_ffff");
  const std::string max = edit(kBase, "steps = 10", "steps = 9223372036854775807");
  const std::string id = edit(kBase, "{id = 2,", "{id = 99999999999999999999,");
  const std::string number = edit(kBase, "density = 2650.0", "density = 99999999999999999999");
  expect_refused({
      {"integer_beyond_64_bits",
       big,
       {at(big, "steps", "run.steps"), "expected an integer in [0, 9007199254740992], got 99999999999999999999"}},
      in_process({"integer_beyond_64_bits_by_set",
                  kBase,
                  {"--set run.steps=-99999999999999999999: run.steps: expected an integer in [0, 9007199254740992], "
                   "got -99999999999999999999"},
                  {"--set", "run.steps=-99999999999999999999"}}),
      in_process({"integer_beyond_64_bits_hex",
                  hex,
                  {at(hex, "steps", "run.steps"), "[0, 9007199254740992], got 0xffff_ffff_ffff_ffff"}}),
      in_process({"integer_largest_64_bits",
                  max,
                  {at(max, "steps", "run.steps"), "[0, 9007199254740992], got 9223372036854775807"}}),
      in_process({"integer_beyond_64_bits_id",
                  id,
                  {at(id, "{id = 9999", "particles[1].id"),
                   "expected a particle id in [0, 9223372036854775807], got 99999999999999999999"}}),
      in_process(
          {"integer_beyond_64_bits_number",
           number,
           {at(number, "density", "material.density"), "got the integer 99999999999999999999", "write it as a float"}}),
  });
}

TEST_CASE("scene: the skin does not follow the bonds' strength", "[scene]") {
  // Rt/knt = 12,500 m: the old default skin, 1.1 Rt/knt, put every pair in the neighbour list.
  const std::string strong = edit(kBase, "Rt = 1e3", "Rt = 1e12");
  const std::string staged =
      edit(edit(kBase, "[run]\nsteps = 10\ndt_factor = 0.2\n", "[run]\ndt_factor = 0.2\n"), "pairs = [[1, 2]]\n", "") +
      "\n[[stages]]\nkind = \"bond\"\nRt = 1e12\n";
  expect_refused({
      {"skin_strong_bond",
       strong,
       {at(strong, "Rt = 1e12", "bond.Rt"), "opens Rt/knt = 12500 m", "0.2 r_min = 0.001 m", "give run.skin >= 13750 m",
        "raise bond.knt"}},
      in_process({"skin_strong_bond_stage", staged, {at(staged, "Rt = 1e12", "stages[0].Rt"), "run.skin >= 13750 m"}}),
  });
  // The scene may give the skin itself.
  const fs::path dir = fresh_dir("skin_given");
  spit(dir / "scene.toml", edit(strong, "steps = 10", "steps = 10\nskin = 13750.0"));
  const Outcome o = run_bdem(dir, {"check", "scene.toml"});
  INFO(o.err);
  CHECK(o.code == 0);
  CHECK(o.out.find("skin             13750 m") != std::string::npos);
}

TEST_CASE("scene: the command line names an unknown command", "[scene]") {
  const fs::path dir = fresh_dir("unknown_command");
  const Outcome a = run_bdem(dir, {"frobnicate"}), b = run_bdem(dir, {});
  INFO(a.err << b.err);
  CHECK(a.code == 2);
  CHECK(a.err == "bdem: unknown command 'frobnicate' (commands: run, check, info; see bdem --help)\n");
  CHECK(b.code == 2);
  CHECK(b.err == "bdem: no command given (commands: run, check, info; see bdem --help)\n");
}

TEST_CASE("scene: a run larger than the memory available is refused before it allocates anything", "[scene]") {
  const std::string huge =
      "[specimen]\ncount = 100000000\n\n[run]\ndt_factor = 0.2\n\n[[stages]]\nkind = \"run\"\nsteps = 5\n";
  const std::string line = at(huge, "count", "specimen.count");
  expect_refused({
      {"memory_beyond_the_limit",
       huge,
       {line + " the run needs an estimated", "100000000 disks",
        "more than the 16.0 GiB available (BDEM_MEMORY_LIMIT)"},
       {},
       {},
       "scene.toml",
       true,
       "BDEM_MEMORY_LIMIT=16G"},
      {"memory_limit_not_a_figure",
       kBase,
       {"BDEM_MEMORY_LIMIT=lots: expected a number of bytes"},
       {},
       {},
       "scene.toml",
       true,
       "BDEM_MEMORY_LIMIT=lots"},
  });
  // bdem check prints the estimate, then refuses; without the limit it holds 10^8 disks'
  // estimate within a 2 GB address space (it allocates no disk).
  const fs::path dir = fresh_dir("memory_check");
  spit(dir / "scene.toml", huge);
  const Outcome refused = run_bdem_env(dir, {"check", "scene.toml"}, "BDEM_MEMORY_LIMIT=16G");
  INFO(refused.out << refused.err);
  CHECK(refused.code == 2);
  REQUIRE(refused.err_lines.size() == 1);
  CHECK(refused.err_lines[0].find(line + " the run needs an estimated") != std::string::npos);
  CHECK(refused.out.find("particles        100000000\n") != std::string::npos);
  CHECK(refused.out.find("memory           an estimated ") != std::string::npos);
  const Outcome unlimited = run_bdem_env(dir, {"check", "scene.toml"}, "ulimit -v 2000000; BDEM_MEMORY_LIMIT=none");
  INFO(unlimited.err);
  CHECK(unlimited.code == 0);
  CHECK(unlimited.out.find("not checked (BDEM_MEMORY_LIMIT=none)") != std::string::npos);
}

TEST_CASE("scene: time step, steps and duration", "[scene]") {
  // The critical step of the base scene, as bdem check prints it.
  const fs::path dir = fresh_dir("critical");
  spit(dir / "scene.toml", kBase);
  const Outcome ok = run_bdem(dir, {"check", "scene.toml"});
  REQUIRE(ok.code == 0);
  std::string critical;
  for (const auto& l : lines_of(ok.out))
    if (l.rfind("critical dt", 0) == 0) {
      std::istringstream in(l.substr(11));
      in >> critical;
    }
  REQUIRE(!critical.empty());

  const std::string big = edit(kBase, "dt_factor = 0.2", "dt = 1.0");
  const std::string both = edit(kBase, "dt_factor = 0.2", "dt_factor = 0.2\ndt = 1e-9");
  const std::string none = edit(kBase, "steps = 10\n", "");
  const std::string two = edit(kBase, "steps = 10", "steps = 10\nduration = 1.0");
  const std::string factor = edit(kBase, "dt_factor = 0.2", "dt_factor = 1.5");
  const std::string neg = edit(kBase, "dt_factor = 0.2", "dt = -1e-6");
  const std::string steps = edit(kBase, "steps = 10", "steps = -3");
  expect_refused({
      {"dt_above_critical",
       big,
       {at(big, "dt = 1.0", "run.dt"), "dt = 1 s", fmt::format("critical time step {} s", critical)}},
      in_process({"dt_above_critical_by_set",
                  kBase,
                  {"--set run.dt=1: run.dt: dt = 1 s", fmt::format("critical time step {} s", critical)},
                  {"--set", "run.dt=1"}}),
      {"dt_and_dt_factor", both, {at(both, "dt = 1e-9", "run.dt"), "either dt or dt_factor"}},
      {"neither_steps_nor_duration", none, {at(none, "[run]", "run.steps"), "missing", "duration"}},
      in_process({"steps_and_duration", two, {at(two, "duration", "run.duration"), "either steps or duration"}}),
      in_process({"dt_factor_above_one", factor, {at(factor, "dt_factor", "run.dt_factor"), "(0, 1]"}}),
      in_process({"dt_negative", neg, {at(neg, "dt = -1e-6", "run.dt"), "expected a positive number"}}),
      in_process({"steps_negative", steps, {at(steps, "steps", "run.steps"), "got -3"}}),
  });
}

TEST_CASE("scene: walls must enclose the particles", "[scene]") {
  const std::string side = edit(kBase, "point = [-1.0, 0.0]", "point = [-1.0, 0.02]");
  const std::string zero = edit(kBase, "normal = [0.0, 1.0]", "normal = [0.0, 0.0]");
  const std::string box = edit(kBase, "[run]", "[box]\nxmin = 0.0\nxmax = 1.0\nymin = -1.0\nymax = 1.0\n\n[run]");
  const std::string boxmiss = edit(kBase, "[run]", "[box]\nxmin = -1.0\nxmax = 1.0\nymin = -1.0\n\n[run]");
  const std::string twice =
      edit(kBase, "[run]", "[[walls]]\nname = \"floor\"\npoint = [0.0, -1.0]\nnormal = [0.0, 1.0]\n\n[run]");
  expect_refused({
      {"wall_particle_on_wrong_side",
       side,
       {at(side, "normal = [0.0, 1.0]", "walls[0].normal"), "\"floor\"", "particle 1", "encloses = false"}},
      in_process({"wall_zero_normal", zero, {at(zero, "normal", "walls[0].normal"), "non-zero"}}),
      {"box_particle_outside", box, {at(box, "xmin", "box.xmin"), "particle 1", "outside the box"}},
      in_process({"box_missing_side", boxmiss, {at(boxmiss, "[box]", "box.ymax"), "missing"}}),
      in_process({"wall_duplicate_name",
                  twice,
                  {fmt::format("scene.toml:{}: walls[1].name:", line_of(kBase, "[run]") + 1),
                   "duplicate wall name \"floor\""}}),
  });
}

TEST_CASE(
    "scene: a wall's ks needs its friction, rolling_stiffness needs rolling resistance; a specimen's rough platens",
    "[scene]") {
  const std::string wall_ks = edit(kBase, "normal = [0.0, 1.0]", "normal = [0.0, 1.0]\nks = 1e7");
  const std::string box_ks =
      edit(kBase, "[run]", "[box]\nxmin = -1.0\nxmax = 1.0\nymin = -0.5\nymax = 1.0\nks = 1e7\n\n[run]");
  const std::string stiff = edit(kBase, "thickness = 1.0", "thickness = 1.0\nrolling_stiffness = 2.0");
  const std::string many = [] {
    std::string w;
    for (int k = 0; k < 255; ++k)
      w += fmt::format("[[walls]]\nname = \"w{}\"\npoint = [-1.0, {}]\nnormal = [0.0, 1.0]\n\n", k, -1.0 - k);
    return edit(kBase, "[run]", w + "[run]");
  }();
  expect_refused({
      in_process({"wall_ks_without_friction", wall_ks, {at(wall_ks, "ks = 1e7", "walls[0].ks"), "give friction > 0"}}),
      in_process({"box_ks_without_friction", box_ks, {at(box_ks, "ks = 1e7", "box.ks"), "give friction > 0"}}),
      in_process({"rolling_stiffness_without_rolling",
                  stiff,
                  {at(stiff, "rolling_stiffness", "material.rolling_stiffness"), "rolling_friction > 0"}}),
      in_process({"too_many_walls", many, {"walls[254].name", "at most 254 walls"}}),
  });
  // With friction, and with rolling resistance in a stage only, both are taken.
  const std::string rough = edit(wall_ks, "ks = 1e7", "friction = 0.4\nks = 1e7");
  const std::string staged =
      edit(stiff, "[run]\nsteps = 10\ndt_factor = 0.2\n",
           "[run]\ndt_factor = 0.2\n\n[[stages]]\nkind = \"run\"\nsteps = 10\nrolling_friction = 0.1\n");
  // A generated specimen's box: rough platens, smooth sides; its wall_ks only with a friction.
  const std::string spec = "[specimen]\ncount = 50\nvoid_ratio = 0.3\nplaten_friction = 0.4\n\n[run]\nsteps = 10\n";
  const std::string spec_ks = "[specimen]\ncount = 50\nvoid_ratio = 0.3\nwall_ks = 1e7\n\n[run]\nsteps = 10\n";
  expect_refused({in_process({"specimen_wall_ks_without_friction",
                              spec_ks,
                              {at(spec_ks, "wall_ks", "specimen.wall_ks"), "platen_friction or side_friction"}})});
  {
    const fs::path dir = fresh_dir("specimen_platen_friction");
    spit(dir / "scene.toml", spec);
    const Outcome o = run_bdem(dir, {"check", "scene.toml"});
    INFO(o.err);
    CHECK(o.code == 0);
    CHECK(
        o.out.find("bottom with friction 0.4 and ks 6e+07 N/m, top with friction 0.4 and ks 6e+07 N/m, left, right") !=
        std::string::npos);
  }
  {  // bdem check names the rolling resistance of [material]
    const fs::path dir = fresh_dir("rolling_listed");
    const Outcome o =
        run_bdem(dir, {"check", (fs::path(BDEM_SOURCE_DIR) / "tests" / "scenes" / "rolling_heap.toml").string()});
    CHECK(o.code == 0);
    CHECK(o.out.find("mu 0.3, rolling resistance mu_r 0.15 with k_r = 0.5 k_s R_r^2") != std::string::npos);
  }
  int n = 0;
  for (const auto* text : {&rough, &staged}) {
    const fs::path dir = fresh_dir(fmt::format("rough_or_rolling_{}", n++));
    spit(dir / "scene.toml", *text);
    const Outcome o = run_bdem(dir, {"check", "scene.toml"});
    INFO(o.err);
    CHECK(o.code == 0);
  }
}

TEST_CASE("scene: bonds need existing particles and a strength", "[scene]") {
  const std::string missing = edit(kBase, "pairs = [[1, 2]]", "pairs = [[1, 7]]");
  const std::string self = edit(kBase, "pairs = [[1, 2]]", "pairs = [[1, 2],\n         [2, 2]]");
  const std::string rt0 = edit(kBase, "Rt = 1e3", "Rt = 0");
  const std::string rtmiss = edit(kBase, "Rt = 1e3\n", "");
  const std::string far = edit(kBase, "{id = 2, x = 0.01,", "{id = 2, x = 0.02,");
  const std::string twice = edit(kBase, "pairs = [[1, 2]]", "pairs = [[1, 2], [2, 1]]");
  expect_refused({
      {"bond_missing_id", missing, {at(missing, "pairs", "bond.pairs[0]"), "no particle with id 7"}},
      {"bond_self_pair", self, {at(self, "[2, 2]", "bond.pairs[1]"), "two different particle ids"}},
      {"bond_rt_zero", rt0, {at(rt0, "Rt = 0", "bond.Rt"), "Rt > 0"}},
      in_process({"bond_rt_absent", rtmiss, {at(rtmiss, "[bond]", "bond.Rt"), "missing", "Rt > 0"}}),
      in_process({"bond_pair_too_far", far, {at(far, "pairs", "bond.pairs[0]"), "apart"}}),
      in_process({"bond_pair_twice", twice, {at(twice, "pairs", "bond.pairs[1]"), "listed twice"}}),
  });
}

TEST_CASE("scene: TOML syntax errors and unreadable scene files", "[scene]") {
  const std::string header = edit(kBase, "[run]", "[run");
  const std::string dup = edit(kBase, "steps = 10", "steps = 10\nsteps = 20");
  const std::string str = edit(kBase, "name = \"floor\"", "name = \"floor");
  const std::string two = edit(kBase, "steps = 10", "steps = 10 dt = 3");
  const std::string table = edit(kBase, "[material]", "[run]\nsteps = 10\n\n[material]");
  expect_refused({
      {"syntax_unclosed_header", header, {at(header, "[run", "TOML syntax")}},
      {"syntax_duplicate_key", dup, {at(dup, "steps = 20", "TOML syntax"), "defined twice", "first at line"}},
      in_process({"syntax_unterminated_string", str, {at(str, "name = ", "TOML syntax")}}),
      in_process({"syntax_two_keys_on_a_line", two, {at(two, "steps = 10 dt", "TOML syntax")}}),
      in_process({"syntax_table_defined_twice",
                  table,
                  {fmt::format("scene.toml:{}: TOML syntax", line_of(kBase, "[run]") + 3), "defined twice"}}),
      {"missing_scene_file", kBase, {"nothing.toml: cannot open the scene file"}, {}, {}, "nothing.toml"},
      in_process({"scene_is_a_folder", kBase, {"out: cannot open the scene file: it is a folder"}, {}, {}, "out"}),
  });
}

TEST_CASE("scene: bad --set assignments", "[scene]") {
  expect_refused({
      {"set_without_equals", kBase, {"--set run.steps: expected key=value"}, {"--set", "run.steps"}},
      {"set_unknown_key",
       kBase,
       {"--set run.stpes=5: run.stpes: unknown key", "did you mean 'steps'?"},
       {"--set", "run.stpes=5"}},
      {"set_wrong_type",
       kBase,
       {"--set run.steps=abc: run.steps: expected an integer, got a string"},
       {"--set", "run.steps=abc"}},
      in_process(
          {"set_empty_value", kBase, {"--set run.steps=: run.steps: expected a value"}, {"--set", "run.steps="}}),
      in_process({"set_into_a_number",
                  kBase,
                  {"--set run.steps.x=1: run.steps.x:", "not a table"},
                  {"--set", "run.steps.x=1"}}),
      in_process(
          {"set_bad_key", kBase, {"--set run steps=1: run steps: expected a dotted key"}, {"--set", "run steps=1"}}),
      in_process({"set_quote_in_value",
                  kBase,
                  {"--set run.steps=1\"2: run.steps: expected an integer, got a string"},
                  {"--set", "run.steps=1\"2"}}),
      in_process({"set_twice", kBase, {"run.steps: given twice"}, {"--set", "run.steps=1", "--set", "run.steps=2"}}),
  });
}

TEST_CASE("scene: bad CSV packings", "[scene]") {
  const std::string good = "id,x,y,r\n1,0.0,0.01,0.005\n2,0.01,0.01,0.005\n";
  const std::string gone = edit(kPacked, "pack.csv", "gone.csv");
  expect_refused({
      {"csv_missing_column",
       kPacked,
       {"pack.csv:1: header: missing column 'r'"},
       {},
       {{"pack.csv", "id,x,y\n1,0,0.01\n"}}},
      in_process({"csv_unknown_column",
                  kPacked,
                  {"pack.csv:1: header: unknown column \"mass\""},
                  {},
                  {{"pack.csv", "id,x,y,r,mass\n1,0,0.01,0.005,1\n"}}}),
      {"csv_not_a_number",
       kPacked,
       {"pack.csv:4: column x: expected a finite number, got \"abc\""},
       {},
       {{"pack.csv", "# a comment line\nid,x,y,r\n1,0.0,0.01,0.005\n2,abc,0.01,0.005\n"}}},
      in_process({"csv_nan",
                  kPacked,
                  {"pack.csv:2: column y: expected a finite number, got \"nan\""},
                  {},
                  {{"pack.csv", "id,x,y,r\n1,0.0,nan,0.005\n"}}}),
      in_process({"csv_negative_radius",
                  kPacked,
                  {"pack.csv:3: column r: expected a positive radius"},
                  {},
                  {{"pack.csv", "id,x,y,r\n1,0.0,0.01,0.005\n2,0.01,0.01,-0.005\n"}}}),
      in_process(
          {"csv_short_row", kPacked, {"pack.csv:2: expected 4 fields"}, {}, {{"pack.csv", "id,x,y,r\n1,0.0,0.01\n"}}}),
      in_process({"csv_bad_id",
                  kPacked,
                  {"pack.csv:2: column id: expected an integer"},
                  {},
                  {{"pack.csv", "id,x,y,r\n1.5,0,0.01,0.005\n"}}}),
      {"csv_missing_file",
       gone,
       {at(gone, "gone.csv", "packing.file"), "cannot open 'gone.csv'"},
       {},
       {{"pack.csv", good}}},
  });
}

TEST_CASE("scene: a run into a folder that holds an earlier run is refused without --overwrite", "[scene]") {
  const fs::path dir = fresh_dir("existing_output");
  spit(dir / "scene.toml", kBase);
  fs::create_directories(dir / "out");
  spit(dir / "out" / "history.csv", kMarker);
  const Outcome o = run_bdem(dir, {"run", "scene.toml", "--out", "out"});
  INFO(o.err);
  CHECK(o.code == 2);
  REQUIRE(o.err_lines.size() == 1);
  CHECK(o.err_lines[0].rfind("bdem: --out out: ", 0) == 0);
  CHECK(o.err_lines[0].find("history.csv") != std::string::npos);
  CHECK(o.err_lines[0].find("--overwrite") != std::string::npos);
  CHECK(slurp(dir / "out" / "history.csv") == kMarker);
  CHECK(std::distance(fs::directory_iterator(dir / "out"), fs::directory_iterator()) == 1);
}

TEST_CASE("scene: bdem check prints the resolved parameters and --set overrides them", "[scene]") {
  const fs::path d1 = fresh_dir("check_ok"), d2 = fresh_dir("check_set"), d3 = fresh_dir("check_set_alternatives");
  spit(d1 / "scene.toml", kBase);
  spit(d2 / "scene.toml", kBase);
  spit(d3 / "scene.toml", edit(kBase, "steps = 10", "duration = 1e-3"));
  auto plain = std::async(std::launch::async, run_bdem, d1, std::vector<std::string>{"check", "scene.toml"});
  auto set = std::async(std::launch::async, run_bdem, d2,
                        std::vector<std::string>{"check", "scene.toml", "--set", "run.steps=5"});
  // A --set of steps replaces the duration the scene gives (and dt its dt_factor).
  auto alt =
      std::async(std::launch::async, run_bdem, d3,
                 std::vector<std::string>{"check", "scene.toml", "--set", "run.steps=7", "--set", "run.dt=1e-6"});

  const Outcome a = plain.get(), b = set.get(), c = alt.get();
  for (const auto* o : {&a, &b, &c}) {
    INFO(o->err);
    CHECK(o->code == 0);
    CHECK(o->err.empty());
  }
  const auto has_line = [](const Outcome& o, const std::string& start) {
    for (const auto& l : lines_of(o.out))
      if (l.rfind(start, 0) == 0) return true;
    return false;
  };
  INFO(a.out);
  CHECK(has_line(a, "skin             0.001 m"));  // 0.2 r_min: the bonds (Rt/knt = 12.5 um) do not set it
  CHECK(has_line(a, "memory           an estimated "));
  CHECK(has_line(a, "critical dt      "));
  CHECK(has_line(a, "dt               "));
  CHECK(has_line(a, "steps            10 ("));
  CHECK(has_line(a, "particles        2"));
  CHECK(has_line(a, "walls            1 (floor)"));
  INFO(b.out);
  CHECK(has_line(b, "steps            5 ("));
  INFO(c.out);
  CHECK(has_line(c, "steps            7 ("));
  CHECK(has_line(c, "dt               1e-06 s (given"));
}

namespace {

/// The text of the first ```LANG block after `after` in `doc`.
std::string code_block(const std::string& doc, const std::string& after, const std::string& lang) {
  const auto from = doc.find(after);
  REQUIRE(from != std::string::npos);
  const std::string open = "```" + lang + "\n";
  const auto b = doc.find(open, from);
  REQUIRE(b != std::string::npos);
  const auto e = doc.find("\n```", b + open.size());
  REQUIRE(e != std::string::npos);
  return doc.substr(b + open.size(), e + 1 - b - open.size());
}

/// The lines of `doc` from the heading line `heading` to the next heading.
std::string section(const std::string& doc, const std::string& heading) {
  const auto b = doc.find("\n" + heading + "\n");
  if (b == std::string::npos) return "";
  const auto e = doc.find("\n#", b + heading.size() + 2);
  return doc.substr(b, e == std::string::npos ? std::string::npos : e - b);
}

/// The docs' heading of a table of the key table ("" the top level, "run" [run]).
std::string heading_of(const std::string& table) {
  return table.empty()            ? "## Top level"
         : table == "particles[]" ? "### particles"
         : table == "packing"     ? "### [packing]"
         : table.ends_with("[]")  ? fmt::format("## [[{}]]", table.substr(0, table.size() - 2))
                                  : fmt::format("## [{}]", table);
}

/// The cells of a Markdown table row "| a | b | c |", trimmed.
std::vector<std::string> cells_of(const std::string& row) {
  std::vector<std::string> out;
  std::size_t at = row.find('|');
  while (at != std::string::npos) {
    const std::size_t next = row.find('|', at + 1);
    if (next == std::string::npos) break;
    std::string c = row.substr(at + 1, next - at - 1);
    const auto b = c.find_first_not_of(' '), e = c.find_last_not_of(' ');
    out.push_back(b == std::string::npos ? "" : c.substr(b, e - b + 1));
    at = next;
  }
  return out;
}

/// The rows of the key tables (those whose header starts "| key |") of a section: the key, in
/// file order, and the row's cells.
std::vector<std::pair<std::string, std::vector<std::string>>> key_rows(const std::string& text) {
  std::vector<std::pair<std::string, std::vector<std::string>>> rows;
  bool in_table = false;
  for (const auto& l : lines_of(text)) {
    if (l.rfind("| key |", 0) == 0) {
      in_table = true;
      continue;
    }
    if (l.rfind("|", 0) != 0) {
      in_table = false;
      continue;
    }
    const auto c = cells_of(l);
    if (!in_table || c.empty() || c[0].size() < 3 || c[0].front() != '`' || c[0].back() != '`') continue;
    rows.emplace_back(c[0].substr(1, c[0].size() - 2), c);
  }
  return rows;
}

/// A default as the docs and the key table write it, made comparable: without backticks or
/// bold, "–" for none, and a number as its value ("2.1e8", "210000000" and "5,000,000" as
/// numbers).
std::string normal_default(std::string d) {
  std::string o;
  for (const char c : d)
    if (c != '`' && c != '*') o += c;
  std::string digits;
  for (std::size_t k = 0; k < o.size(); ++k)
    if (!(o[k] == ',' && k > 0 && k + 1 < o.size() && std::isdigit(static_cast<unsigned char>(o[k - 1])) &&
          std::isdigit(static_cast<unsigned char>(o[k + 1]))))
      digits += o[k];
  char* end = nullptr;
  const double v = std::strtod(digits.c_str(), &end);
  if (!digits.empty() && end == digits.c_str() + digits.size()) return fmt::format("{}", v);
  return o;
}

}  // namespace

// The key table (io/scene/keys.hpp) is where parsing, the defaults and `bdem check` come from;
// the docs must say the same, key by key.
TEST_CASE("scene: the key table and docs/scene-format.md agree: the same keys, units, defaults and summaries",
          "[scene]") {
  const std::string doc = slurp(fs::path(BDEM_SOURCE_DIR) / "docs" / "scene-format.md");
  REQUIRE(!doc.empty());
  for (const auto& [table, keys] : bdem::scene_key_docs()) {
    const std::string heading = heading_of(table);
    INFO("table '" << table << "', heading " << heading);
    const auto rows = key_rows(section(doc, heading));
    std::vector<std::string> documented, declared;
    for (const auto& r : rows) documented.push_back(r.first);
    for (const auto& k : keys) declared.push_back(k.key);
    std::sort(documented.begin(), documented.end());
    std::sort(declared.begin(), declared.end());
    CHECK(documented == declared);  // every key once (the docs' order is theirs: they group keys)
    for (const auto& k : keys) {
      INFO("key " << k.key);
      const auto row = std::find_if(rows.begin(), rows.end(), [&](const auto& r) { return r.first == k.key; });
      if (row == rows.end()) continue;
      const auto& c = row->second;
      if (table.empty()) {  // | key | type | what |
        REQUIRE(c.size() == 3);
        CHECK(c[1] == k.type);
        CHECK(c[2].rfind(k.summary, 0) == 0);
        continue;
      }
      REQUIRE(c.size() == 5);  // | key | unit | default | valid | what |
      CHECK(c[1] == (k.unit.empty() ? "–" : k.unit));
      CHECK(normal_default(c[2]) == normal_default(k.default_text));
      CHECK(c[4].rfind(k.summary, 0) == 0);
      // A key of words (a stage's kind, a frame) names every word it takes in its "valid" column.
      for (const auto& w : k.words) {
        INFO("word " << w);
        CHECK(c[3].find(fmt::format("`\"{}\"`", w)) != std::string::npos);
      }
    }
  }
}

TEST_CASE("scene: docs/scene-format.md lists every key, and its complete example passes check", "[scene]") {
  const std::string doc = slurp(fs::path(BDEM_SOURCE_DIR) / "docs" / "scene-format.md");
  REQUIRE(!doc.empty());
  const std::string scene = code_block(doc, "## Complete example", "toml");
  const std::string csv = code_block(doc, "## Complete example", "csv");
  const std::string stages_example = code_block(doc, "## [[stages]]", "toml");
  REQUIRE(!stages_example.empty());
  const std::string specimen_example = code_block(doc, "## [specimen]", "toml");
  const fs::path dir = fresh_dir("doc_example");
  spit(dir / "scene.toml", scene);
  spit(dir / "pack.csv", csv);
  auto run = std::async(std::launch::async, run_bdem, dir, std::vector<std::string>{"check", "scene.toml"});
  // The stage keys' example on the specimen example: every key it shows must be accepted.
  const fs::path dir2 = fresh_dir("doc_example_stages");
  spit(dir2 / "scene.toml", "[run]\n" + specimen_example + "\n" + stages_example);
  const Outcome staged_check = run_bdem(dir2, {"check", "scene.toml"});
  INFO(staged_check.err);
  CHECK(staged_check.code == 0);

  for (const auto& [table, keys] : bdem::scene_keys()) {
    const std::string heading = heading_of(table);
    const std::string text = section(doc, heading);
    INFO("table '" << table << "', heading " << heading);
    REQUIRE(!text.empty());
    for (const auto& k : keys) {
      INFO("key " << k);
      CHECK(text.find(fmt::format("| `{}` |", k)) != std::string::npos);
      // A scene with stages runs no fixed number of steps, so the stage keys have an example of
      // their own in their section.
      const bool staged = table == "stages[]" || table == "start" || (table.empty() && (k == "stages" || k == "start"));
      const bool generated = table == "specimen" || (table.empty() && k == "specimen");
      const std::string& ex = staged ? stages_example : generated ? specimen_example : scene;
      const bool used = table.empty() ? (ex.find(fmt::format("[{}]", k)) != std::string::npos ||
                                         ex.find(fmt::format("[[{}]]", k)) != std::string::npos ||
                                         ex.find(fmt::format("{} = ", k)) != std::string::npos)
                                      : ex.find(fmt::format("{} = ", k)) != std::string::npos;
      CHECK(used);
    }
  }
  const Outcome o = run.get();
  INFO(o.err);
  CHECK(o.code == 0);
  CHECK(o.err.empty());
  CHECK(o.out.find("particles        6") != std::string::npos);
}

TEST_CASE("scene: a particle, a packing or a pair naming an unknown type is refused", "[scene]") {
  const std::string typed = edit(
      kBase, "\n[material]", "\n[[types]]\nname = \"sand\"\n\n[[types]]\nname = \"cement\"\nkn = 4e8\n\n[material]");
  const std::string particle = edit(typed, "{id = 2, x = 0.01, y = 0.01, r = 0.005}",
                                    "{id = 2, x = 0.01, y = 0.01, r = 0.005, type = \"clay\"}");
  const std::string untyped = edit(kBase, "{id = 2, x = 0.01, y = 0.01, r = 0.005}",
                                   "{id = 2, x = 0.01, y = 0.01, r = 0.005, type = \"sand\"}");
  const std::string pair = typed + "\n[[type_pairs]]\na = \"sand\"\nb = \"grit\"\n";
  const std::string twice = edit(typed, "name = \"cement\"", "name = \"sand\"  # again");
  const std::string packed = edit(kPacked, "file = \"pack.csv\"", "file = \"pack.csv\"\ntype = \"clay\"");
  const std::pair<std::string, std::string> pack{"pack.csv", "id,x,y,r\n1,0.0,0.01,0.005\n2,0.01,0.01,0.005\n"};
  // With several types each pair keeps its own mu: a stage's one friction for all is refused.
  const std::string friction = edit(typed, "[run]\nsteps = 10\ndt_factor = 0.2\n", "[run]\ndt_factor = 0.2\n") +
                               "\n[[stages]]\nkind = \"run\"\nsteps = 5\nfriction = 0.0\n";
  // A radius whose mass is finite for the first type's density but not for its own type's.
  const std::string heavy =
      edit(edit(typed, "kn = 4e8\n", "kn = 4e8\ndensity = 1e300\n"), "{id = 2, x = 0.01, y = 0.01, r = 0.005}",
           "{id = 2, x = 0.01, y = 0.01, r = 1e10, type = \"cement\"}");
  expect_refused({
      in_process({"type_mass_own_density",
                  heavy,
                  {at(heavy, "r = 1e10", "particles[1].r"), "density 1e+300 kg/m^3", "positive and finite"}}),
      {"type_unknown_particle",
       particle,
       {at(particle, "type = \"clay\"", "particles[1].type"), "no type named", "clay", "sand", "cement"}},
      in_process(
          {"type_without_types",
           untyped,
           {at(untyped, "type = \"sand\"", "particles[1].type"), "no type named", "the scene has no [[types]]"}}),
      in_process({"type_unknown_pair", pair, {at(pair, "b = \"grit\"", "type_pairs[0].b"), "no type named", "grit"}}),
      in_process({"type_stage_friction",
                  friction,
                  {at(friction, "friction = 0.0", "stages[0].friction"), "each pair of types keeps its own mu"}}),
      in_process({"type_twice", twice, {at(twice, "# again", "types[1].name"), "duplicate type name"}}),
      in_process({"type_unknown_packing",
                  packed,
                  {at(packed, "type = \"clay\"", "packing.type"), "no type named"},
                  {},
                  {pack}}),
  });
}
