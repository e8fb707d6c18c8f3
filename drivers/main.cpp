/// \file main.cpp
/// bdem command line: `bdem run SCENE`, `bdem check SCENE`, `bdem info FILE`, `bdem --version`.
///
/// Exit codes: 0 success (also `--resume-or-start` on a finished run: nothing to do); 2 bad input
/// (scene, options, output folder, checkpoint, a run larger than the memory available), one line
/// on stderr; 3 the run stopped on a numerical check; 4 a load stage did not converge (state
/// saved); 75 stopped by SIGTERM or SIGINT after writing a checkpoint (continue with --resume),
/// or during the specimen generation, before there is anything to save (run the scene again);
/// 1 any other failure.
#include <fmt/format.h>
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <optional>

#include "bdem/version.hpp"
#include "drivers/memory.hpp"
#include "drivers/simulation.hpp"
#include "io/checkpoint.hpp"
#include "io/h5.hpp"
#include "io/scene.hpp"
#include "io/snapshot.hpp"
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
  comm.abort(code);
  return code;
}

/// The checkpoint to continue from: FILE itself, or the newest checkpoint of a run folder.
std::string find_checkpoint(const std::string& path, const std::string& option) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(path, ec)) {
    if (!fs::exists(path, ec)) throw bdem::CheckpointError(fmt::format("{} {}: no such file or folder", option, path));
    if (option != "--restart")
      throw bdem::CheckpointError(
          fmt::format("{} {}: not a folder (--resume continues the run in --out)", option, path));
    return path;
  }
  const fs::path dir =
      fs::is_directory(fs::path(path) / "checkpoints", ec) ? fs::path(path) / "checkpoints" : fs::path(path);
  const auto all = bdem::numbered_files(dir, "ckpt_");
  if (all.empty()) throw bdem::CheckpointError(fmt::format("{}: no checkpoint (ckpt_*.h5) in {}", path, dir.string()));
  return all.back().second.string();
}

/// `bdem info FILE`: what a checkpoint or snapshot holds. A checkpoint is read whole and checked
/// as a restart checks it (every table's checksum and shape), unless `verify` is false.
int info(const bdem::Comm& comm, const std::string& path, bool verify) {
  try {
    const auto i = bdem::read_checkpoint_info(path, comm);
    if (verify) (void)bdem::read_checkpoint(path, comm);
    if (comm.root())
      fmt::print(
          "{}: bdem checkpoint, schema version {}, written by bdem {} on {} rank(s)\n"
          "  step {}, time {:.9g} s, stage {}\n  particles {}, contacts {}, bonds {}, walls {}\n  scene {}\n  {}\n",
          path, i.schema_version, i.bdem_version, i.ranks, i.step, i.time, i.stage.empty() ? "-" : i.stage, i.particles,
          i.contacts, i.bonds, i.walls, i.scene_path,
          verify ? "verified: every table reads whole and passes its checksum, as --restart reads it"
                 : "not verified (--no-verify): only the attributes were read");
    return 0;
  } catch (const bdem::CheckpointError& e) {
    const std::string why = e.what();
    if (why.find("not a bdem checkpoint") == std::string::npos) return fail(comm, 2, why);
  }
  try {
    const auto s = bdem::read_snapshot_entry(path, comm);
    const auto f = bdem::h5::File::open(path, comm);
    const auto sizes = f.attr_ints("sizes");
    if (comm.root())
      fmt::print(
          "{}: bdem snapshot, schema version {}, written by bdem {} on {} rank(s)\n"
          "  step {}, time {:.9g} s, stage {}\n  particles {}, contacts {}, bonds {}, walls {}\n",
          path, f.attr_int("schema_version"), f.attr_string("bdem_version"), f.attr_int("ranks"), s.step, s.time,
          f.attr_string("stage"), s.particles, s.contacts, sizes.size() > 2 ? sizes[2] : 0, s.walls);
    return 0;
  } catch (const bdem::h5::Error& e) {
    return fail(comm, 2, fmt::format("{}: neither a bdem checkpoint nor a snapshot ({})", path, e.what()));
  }
}

/// What `bdem run --resume-or-start` does with its --out folder.
enum class Batch { Start, StartOver, Resume, Finished };

/// The resolved scene of the run in a folder (its scene.resolved.toml), or nullopt.
std::optional<std::string> folder_scene(const std::filesystem::path& dir) {
  std::ifstream in(dir / "scene.resolved.toml", std::ios::binary);
  if (!in) return std::nullopt;
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// Refuses (OutputError) a folder whose run, `what` ("a finished run", ...), is not of `scene`:
/// its scene.resolved.toml is missing, unreadable, or differs outside [output], [checkpoint] and
/// [parallel].
void require_run_of(const std::string& out, const std::optional<std::string>& here, const bdem::Scene& scene,
                    const std::string& what) {
  const auto refuse = [&](const std::string& why) {
    throw bdem::OutputError(fmt::format(
        "--out {}: holds {} {}; choose another folder, or replace it with --overwrite instead of --resume-or-start",
        out, what, why));
  };
  if (!here) refuse("but not its scene.resolved.toml");
  std::string key;
  try {
    key = bdem::compare_scenes(*here, scene.resolved).unsafe;
  } catch (const std::exception&) {
    refuse("whose scene.resolved.toml cannot be read");
  }
  if (!key.empty()) refuse(fmt::format("of another scene ('{}' differs from {})", key, scene.path));
}

/// `--resume-or-start`: a folder holding a finished run of the scene is left alone (summary.json
/// is written last, and removed when a run starts or continues in the folder); one with a
/// checkpoint is continued from its newest (which the restart checks against the scene); one
/// with the outputs of this scene's run but no checkpoint (stopped before its first one) is
/// started over; an empty or absent folder gets a new run. A folder holding another scene's run
/// is refused. Rank 0 decides; the checkpoint's path is set in `checkpoint`.
Batch resume_or_start(const std::string& out, const bdem::Scene& scene, std::string& checkpoint) {
  namespace fs = std::filesystem;
  const fs::path d(out);
  std::error_code ec;
  if (!fs::is_directory(d, ec)) return Batch::Start;  // a new folder (or not a folder: refused later)
  const auto here = folder_scene(d);
  if (fs::exists(d / "summary.json", ec)) {
    require_run_of(out, here, scene, "a finished run");
    return Batch::Finished;
  }
  if (const auto all = bdem::numbered_files(d / "checkpoints", "ckpt_"); !all.empty()) {
    checkpoint = all.back().second.string();
    return Batch::Resume;
  }
  if (!fs::exists(d / "history.csv", ec)) return Batch::Start;
  require_run_of(out, here, scene, "an unfinished run, without a checkpoint,");
  return Batch::StartOver;
}

/// resume_or_start on rank 0, its answer (or its error) on every rank. Collective.
Batch resume_or_start(const bdem::Comm& comm, const std::string& out, const bdem::Scene& scene,
                      std::string& checkpoint) {
  std::vector<char> text;
  std::vector<int> code = {0};
  if (comm.root()) try {
      code[0] = static_cast<int>(resume_or_start(out, scene, checkpoint));
      text.assign(checkpoint.begin(), checkpoint.end());
    } catch (const bdem::OutputError& e) {
      code[0] = -1;
      const std::string w = e.what();
      text.assign(w.begin(), w.end());
    }
  comm.broadcast(code);
  comm.broadcast(text);
  if (code[0] < 0) throw bdem::OutputError(std::string(text.begin(), text.end()));
  checkpoint.assign(text.begin(), text.end());
  return static_cast<Batch>(code[0]);
}

/// The commands, for messages.
constexpr const char* kCommands = "commands: run, check, info";

/// The first word of the command line that is not an option (what CLI11 took as a command), or "".
std::string first_word(int argc, char** argv) {
  for (int k = 1; k < argc; ++k)
    if (argv[k][0] != '-') return argv[k];
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  // Every block of 1 MiB or more (particle arrays, the pair table, rebuild scratch) is mapped on
  // its own and goes back to the system when freed. glibc would otherwise raise this threshold
  // after the first such free and serve later blocks from its heap, where freed memory stays
  // resident: the pair table's history, which lives only during a rebuild, and the scene's list
  // of disks, freed once the engine holds them, would then still count in the footprint.
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
  bdem::MpiSession mpi(&argc, &argv);
  const bdem::Comm comm;

  CLI::App app{"bdem: distinct element simulation of bonded, cemented sands (2D disks)", "bdem"};
  app.set_version_flag("--version", std::string("bdem ") + bdem::kVersion);
  app.require_subcommand(1);

  std::string scene_path, out_dir = "out";
  std::vector<std::string> sets;
  bool overwrite = false, quiet = false, unstable_dt = false, force = false, resume = false, progress = false;
  bool resume_or_start_flag = false, no_verify = false;
  std::string restart, info_path;

  auto* run = app.add_subcommand("run", "run a scene");
  run->add_option("scene", scene_path, "scene file (TOML)")->required();
  run->add_option("--out,-o", out_dir, "output folder (created if needed)")->capture_default_str();
  run->add_option("--set", sets, "override a scene key, e.g. --set run.steps=1000 (repeatable)");
  auto* overwrite_opt =
      run->add_flag("--overwrite", overwrite, "replace the outputs of an earlier run in the output folder");
  run->add_flag("--quiet,-q", quiet, "no summary line and no progress line");
  run->add_flag("--progress", progress,
                "show the progress line on rank 0 although stdout is not a terminal of known width (under "
                "mpirun, whose ranks always see one of width 0); without it the line shows only on a terminal")
      ->excludes("--quiet");
  run->add_flag("--allow-unstable-dt", unstable_dt,
                "accept a run.dt above the critical time step (for stability studies; the run may diverge)");
  auto* restart_opt = run->add_option(
      "--restart", restart,
      "continue from a checkpoint: a file, or a run folder (its newest checkpoint); outputs go to that run's "
      "folder unless --out is given");
  auto* resume_opt =
      run->add_flag("--resume", resume, "continue the run in the --out folder from its newest checkpoint")
          ->excludes(restart_opt);
  run->add_flag("--resume-or-start", resume_or_start_flag,
                "for batch jobs: continue the run in --out from its newest checkpoint if it has one, leave a finished "
                "run alone (exit 0), start over a run of this scene stopped before its first checkpoint, start a new "
                "run in an empty folder; a folder holding another scene's run is refused")
      ->excludes(restart_opt)
      ->excludes(resume_opt)
      ->excludes(overwrite_opt);
  run->add_flag("--force", force,
                "continue although the scene changed since the checkpoint, where the change leaves the results alone "
                "([output], [checkpoint], [parallel])");

  auto* check = app.add_subcommand("check", "validate a scene and print its resolved parameters");
  check->add_option("scene", scene_path, "scene file (TOML)")->required();
  check->add_option("--set", sets, "override a scene key (repeatable)");
  check->add_flag("--allow-unstable-dt", unstable_dt, "accept a run.dt above the critical time step");

  auto* info_cmd = app.add_subcommand("info", "print what a checkpoint or snapshot file holds");
  info_cmd->add_option("file", info_path, "checkpoint or snapshot (HDF5)")->required();
  info_cmd->add_flag("--no-verify", no_verify,
                     "read a checkpoint's attributes only, without reading its tables and checking their checksums");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    if (comm.root()) app.exit(e);
    return 0;
  } catch (const CLI::CallForVersion& e) {
    if (comm.root()) app.exit(e);
    return 0;
  } catch (const CLI::ParseError& e) {
    if (app.get_subcommands().empty()) {
      // No command was recognised: name the word that was taken for one.
      const std::string word = first_word(argc, argv);
      if (!word.empty())
        return fail(
            comm, 2,
            fmt::format("unknown command '{}' ({}; see bdem --help)", bdem::SceneError::one_line(word), kCommands));
      return fail(comm, 2, fmt::format("no command given ({}; see bdem --help)", kCommands));
    }
    return fail(comm, 2, e.what() + std::string(" (see bdem --help)"));
  }

  if (*info_cmd) return info(comm, info_path, !no_verify);

  try {
    bdem::Scene scene = bdem::load_scene(scene_path, sets, unstable_dt);
    if (unstable_dt && scene.model.dt > scene.critical.dt && comm.root())
      std::fprintf(stderr, "bdem: warning: dt = %.6g s is %.4g times the critical time step %.6g s (%s)\n",
                   scene.model.dt, scene.model.dt / scene.critical.dt, scene.critical.dt, scene.critical.mode.c_str());
    const bdem::MemoryEstimate memory = bdem::estimate_memory(scene, comm.size());
    if (*check) {
      if (comm.root()) {
        std::cout << bdem::describe(scene);
        std::string available = "not checked (BDEM_MEMORY_LIMIT=none)";
        try {
          if (const auto limit = bdem::available_memory())
            available = fmt::format("{} ({})", bdem::format_bytes(limit->bytes), limit->source_name());
        } catch (const bdem::SceneError&) {
          available = "unknown (BDEM_MEMORY_LIMIT is not a figure)";  // check_memory refuses it on every rank
        }
        std::cout << fmt::format(
            "memory           an estimated {} on {} rank(s) ({} a rank, at its peak in {}); "
            "available here {}\n",
            bdem::format_bytes(memory.total), memory.ranks, bdem::format_bytes(memory.per_rank), memory.phase,
            available);
        std::cout.flush();
      }
      bdem::check_memory(scene, memory, comm);
      return 0;
    }
    std::string from;
    if (resume_or_start_flag) {
      switch (resume_or_start(comm, out_dir, scene, from)) {
        case Batch::Finished:
          if (comm.root() && !quiet)
            fmt::print("bdem: --out {} holds the finished run of this scene (summary.json): nothing to do\n", out_dir);
          return 0;
        case Batch::StartOver:
          if (comm.root() && !quiet)
            fmt::print("bdem: --out {} holds a run of this scene stopped before its first checkpoint: starting over\n",
                       out_dir);
          overwrite = true;
          break;
        case Batch::Resume:
        case Batch::Start:
          break;
      }
    }
    bdem::check_memory(scene, memory, comm);
    if (resume) from = find_checkpoint(out_dir, "--out");
    if (!restart.empty()) {
      from = find_checkpoint(restart, "--restart");
      // Outputs continue in the run folder the checkpoint belongs to, unless --out says where.
      if (run->count("--out") == 0) {
        const auto dir = std::filesystem::path(from).parent_path();
        out_dir = (dir.filename() == "checkpoints" ? dir.parent_path() : dir).string();
        if (out_dir.empty()) out_dir = ".";
      }
    }
    bdem::Simulation sim(std::move(scene), comm);
    sim.run({out_dir, overwrite, quiet, progress ? bdem::Progress::On : bdem::Progress::Auto, from, force});
  } catch (const bdem::SceneError& e) {
    return fail(comm, 2, e.what());
  } catch (const bdem::OutputError& e) {
    return fail(comm, 2, e.what());
  } catch (const bdem::DivergedError& e) {
    return fail(comm, 3, e.what());  // every rank stopped together
  } catch (const bdem::InstabilityError& e) {
    return fail_alone(comm, 3, e.what());
  } catch (const bdem::StageError& e) {
    return fail(comm, 4, e.what());
  } catch (const bdem::InterruptedAlone& e) {
    return fail_alone(comm, 75, e.what());
  } catch (const bdem::Interrupted& e) {
    return fail(comm, 75, e.what());
  } catch (const bdem::CheckpointError& e) {
    return fail(comm, 2, e.what());
  } catch (const std::exception& e) {
    return fail_alone(comm, 1, e.what());
  }
  return 0;
}
