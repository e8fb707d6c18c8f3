/// \file main.cpp
/// bdem command line: `bdem run SCENE`, `bdem check SCENE`, `bdem --version`.
///
/// Exit codes: 0 success; 2 bad input (scene, options, output folder), one line on stderr;
/// 3 the run stopped on a numerical check; 4 a load stage did not converge (state saved);
/// 1 any other failure.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "bdem/version.hpp"
#include "drivers/simulation.hpp"
#include "io/scene.hpp"
#include "parallel/comm.hpp"

namespace {

/// An error every rank meets in the same way (bad input): rank 0 reports it once.
int fail(const bdem::Comm& comm, int code, const std::string& msg) {
  if (comm.root()) std::fprintf(stderr, "bdem: %s\n", msg.c_str());
  return code;
}

/// An error that may have struck one rank only: it reports it and stops every rank, so that
/// the others do not wait for it forever in a collective call.
int fail_alone(const bdem::Comm& comm, int code, const std::string& msg) {
  if (comm.size() == 1) return fail(comm, code, msg);
  std::fprintf(stderr, "bdem: rank %d: %s\n", comm.rank(), msg.c_str());
  std::fflush(stderr);
  MPI_Abort(comm.raw(), code);
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  bdem::MpiSession mpi(&argc, &argv);
  const bdem::Comm comm;

  CLI::App app{"bdem: distinct element simulation of bonded, cemented sands (2D disks)", "bdem"};
  app.set_version_flag("--version", std::string("bdem ") + bdem::kVersion);
  app.require_subcommand(1);

  std::string scene_path, out_dir = "out";
  std::vector<std::string> sets;
  bool overwrite = false, quiet = false, unstable_dt = false;

  auto* run = app.add_subcommand("run", "run a scene");
  run->add_option("scene", scene_path, "scene file (TOML)")->required();
  run->add_option("--out,-o", out_dir, "output folder (created if needed)")->capture_default_str();
  run->add_option("--set", sets, "override a scene key, e.g. --set run.steps=1000 (repeatable)");
  run->add_flag("--overwrite", overwrite, "replace the outputs of an earlier run in the output folder");
  run->add_flag("--quiet,-q", quiet, "no summary line");
  run->add_flag("--allow-unstable-dt", unstable_dt,
                "accept a run.dt above the critical time step (for stability studies; the run may diverge)");

  auto* check = app.add_subcommand("check", "validate a scene and print its resolved parameters");
  check->add_option("scene", scene_path, "scene file (TOML)")->required();
  check->add_option("--set", sets, "override a scene key (repeatable)");
  check->add_flag("--allow-unstable-dt", unstable_dt, "accept a run.dt above the critical time step");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    if (comm.root()) app.exit(e);
    return 0;
  } catch (const CLI::CallForVersion& e) {
    if (comm.root()) app.exit(e);
    return 0;
  } catch (const CLI::ParseError& e) {
    return fail(comm, 2, e.what() + std::string(" (see bdem --help)"));
  }

  try {
    const bdem::Scene scene = bdem::load_scene(scene_path, sets, unstable_dt);
    if (unstable_dt && scene.model.dt > scene.critical.dt && comm.root())
      std::fprintf(stderr, "bdem: warning: dt = %.6g s is %.4g times the critical time step %.6g s (%s)\n",
                   scene.model.dt, scene.model.dt / scene.critical.dt, scene.critical.dt, scene.critical.mode.c_str());
    if (*check) {
      if (comm.root()) std::cout << bdem::describe(scene);
      return 0;
    }
    bdem::Simulation sim(scene, comm);
    sim.run({out_dir, overwrite, quiet});
  } catch (const bdem::SceneError& e) {
    return fail(comm, 2, e.what());
  } catch (const bdem::OutputError& e) {
    return fail(comm, 2, e.what());
  } catch (const bdem::InstabilityError& e) {
    return fail_alone(comm, 3, e.what());
  } catch (const bdem::StageError& e) {
    return fail(comm, 4, e.what());
  } catch (const std::exception& e) {
    return fail_alone(comm, 1, e.what());
  }
  return 0;
}
