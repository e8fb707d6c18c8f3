// Checkpoints, restart, snapshots and stop signals of a run (docs/restart.md, docs/snapshots.md).
#include <fmt/format.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <regex>

#include "drivers/run_state.hpp"
#include "drivers/simulation.hpp"
#include "io/snapshot.hpp"

namespace bdem {

namespace {

volatile std::sig_atomic_t g_stop_signal = 0;

extern "C" void on_stop_signal(int sig) { g_stop_signal = sig; }

namespace fs = std::filesystem;

}  // namespace

std::vector<std::pair<std::int64_t, fs::path>> numbered_files(const fs::path& dir, const std::string& prefix) {
  std::vector<std::pair<std::int64_t, fs::path>> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  const std::regex re(prefix + "([0-9]{10})\\.h5");
  for (const auto& f : fs::directory_iterator(dir, ec)) {
    std::smatch m;
    const std::string name = f.path().filename().string();
    if (std::regex_match(name, m, re)) out.emplace_back(std::stoll(m[1].str()), f.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

void Simulation::on_root(const std::function<void()>& f) const {
  int kind = 0;  // 0 ok, 1 OutputError, 2 CheckpointError, 3 other
  std::string msg;
  if (comm_.root()) try {
      f();
    } catch (const OutputError& e) {
      kind = 1;
      msg = e.what();
    } catch (const CheckpointError& e) {
      kind = 2;
      msg = e.what();
    } catch (const std::exception& e) {
      kind = 3;
      msg = e.what();
    }
  kind = comm_.broadcast(kind);
  if (kind == 0) return;
  std::vector<char> text(msg.begin(), msg.end());
  comm_.broadcast(text);
  msg.assign(text.begin(), text.end());
  if (kind == 1) throw OutputError(msg);
  if (kind == 2) throw CheckpointError(msg);
  throw std::runtime_error(msg);
}

void Simulation::check_run_folder(const Checkpoint& ck, const RunOptions& opt) const {
  // The folder must hold the run the checkpoint belongs to (or its continuation with --force).
  const fs::path d(opt.out_dir);
  std::ifstream in(d / "scene.resolved.toml");
  const std::string here((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && here.empty())
    throw CheckpointError(fmt::format("--out {}: no scene.resolved.toml: not the folder of the run {} belongs to",
                                      opt.out_dir, opt.restart));
  if (here != ck.info.scene && !(opt.force && here == scene_.resolved))
    throw CheckpointError(
        fmt::format("--out {}: holds the outputs of another run (its scene.resolved.toml is not "
                    "the scene of {})",
                    opt.out_dir, opt.restart));
  // Every output the checkpoint records must be there, at least as long as it was, before any
  // file is cut back.
  for (const auto& [key, v] : ck.driver.ints) {
    if (key.rfind("len_", 0) != 0 || v.empty() || v[0] < 0) continue;
    const fs::path f = d / key.substr(4);
    std::error_code ec;
    const auto size = fs::file_size(f, ec);
    if (ec)
      throw CheckpointError(fmt::format("cannot continue in {}: {} is missing", opt.out_dir, f.filename().string()));
    if (static_cast<std::int64_t>(size) < v[0])
      throw CheckpointError(
          fmt::format("cannot continue in {}: {} holds {} bytes, fewer than the {} it had at the "
                      "checkpoint",
                      opt.out_dir, f.filename().string(), size, v[0]));
  }
}

void Simulation::install_stop_handlers() {
  g_stop_signal = 0;
  std::signal(SIGTERM, on_stop_signal);
  std::signal(SIGINT, on_stop_signal);
}

int Simulation::stop_signal() { return g_stop_signal; }

void Simulation::poll() {
  const bool periodic = scene_.checkpoint.every > 0 && step_ % scene_.checkpoint.every == 0;
  if (periodic || checkpoint_due_ || stop_requested_) checkpoint();
  if (stop_requested_)
    throw Interrupted(
        fmt::format("stopped by a signal at step {}; checkpoint written in {}/checkpoints; continue "
                    "with: bdem run {} --out {} --resume",
                    step_, out_dir_, scene_.path, out_dir_));
}

void Simulation::checkpoint() {
  const auto t0 = std::chrono::steady_clock::now();
  checkpoint_due_ = false;
  last_checkpoint_time_ = std::chrono::steady_clock::now();
  flush_events();
  // Output files as they stand now: a continued run cuts them back to these lengths.
  std::map<std::string, CsvFile*> files = {{"history.csv", &history_},
                                           {"particles.csv", &particles_},
                                           {"pairs.csv", &pairs_},
                                           {"breakage.csv", &breakage_},
                                           {"stages.csv", &stages_}};
  std::vector<std::int64_t> len;
  for (auto& [name, f] : files) {
    if (f->open()) f->sync();
    len.push_back(f->open() ? f->tell() : -1);
  }
  comm_.broadcast(len);
  DriverState d;
  std::size_t k = 0;
  for (auto& [name, f] : files) d.ints["len_" + name] = {len[k++]};
  StateArchive a = StateArchive::writer(d);
  archive(a);
  CheckpointInfo info;
  info.step = step_;
  info.time = static_cast<double>(step_) * scene_.model.dt;
  info.stage = cursor_.stage < static_cast<std::int64_t>(scene_.stages.size())
                   ? scene_.stages[static_cast<std::size_t>(cursor_.stage)].name
                   : (scene_.stages.empty() ? "" : "end");
  info.scene_path = scene_.path;
  info.scene = scene_.resolved;
  const fs::path dir = fs::path(out_dir_) / "checkpoints";
  on_root([&] { fs::create_directories(dir); });
  const fs::path file = dir / fmt::format("ckpt_{:010d}.h5", step_);
  write_checkpoint(file.string(), engine_, comm_, info, d);
  // Keep the newest `keep` checkpoints.
  on_root([&] {
    auto all = numbered_files(dir, "ckpt_");
    const auto keep = static_cast<std::size_t>(scene_.checkpoint.keep);
    for (std::size_t i = 0; i + keep < all.size(); ++i) {
      std::error_code ec;
      fs::remove(all[i].second, ec);
    }
  });
  checkpoint_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ++checkpoints_written_;
}

void Simulation::snapshot(std::int64_t stage) {
  const auto t0 = std::chrono::steady_clock::now();
  SnapshotMeta m;
  m.step = step_;
  m.time = static_cast<double>(step_) * scene_.model.dt;
  if (stage < 0) stage = cursor_.stage;
  m.stage = scene_.stages.empty() || stage >= static_cast<std::int64_t>(scene_.stages.size())
                ? "run"
                : scene_.stages[static_cast<std::size_t>(stage)].name;
  if (boundary_) {
    if (!box_every_step_) boundary_->measure();
    const Macroscopic s = macroscopic();
    m.has_box = true;
    m.eps_a = s.eps_a;
    m.eps_v = s.eps_v;
    m.e = s.e;
    m.p = s.p;
    m.q = s.q;
    const auto extent = boundary_->extent();
    std::copy(extent.begin(), extent.end(), m.box);
  }
  const fs::path dir = fs::path(out_dir_) / "snapshots";
  on_root([&] { fs::create_directories(dir); });
  const auto entry = write_snapshot((dir / fmt::format("snap_{:010d}.h5", step_)).string(), engine_, comm_, m);
  if (!snapshots_.empty() && snapshots_.back().step == entry.step) snapshots_.pop_back();  // rewritten
  snapshots_.push_back(entry);
  on_root([&] { write_snapshot_index(dir.string(), snapshots_); });
  snapshot_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void Simulation::snapshots_resume() {
  // Rank 0 tidies the folder: files an interrupted write left under their temporary names, and
  // the checkpoints and snapshots after this one (the continued run writes them again), go.
  std::vector<std::int64_t> kept;  // steps of the snapshots that stay
  on_root([&] {
    for (const char* sub : {"checkpoints", "snapshots"}) {
      std::error_code ec;
      const fs::path d = fs::path(out_dir_) / sub;
      if (!fs::is_directory(d, ec)) continue;
      for (const auto& f : fs::directory_iterator(d, ec))
        if (f.path().extension() == ".tmp") fs::remove(f.path(), ec);
    }
    for (const auto& [step, path] : numbered_files(fs::path(out_dir_) / "checkpoints", "ckpt_"))
      if (step > step_) fs::remove(path);
    for (const auto& [step, path] : numbered_files(fs::path(out_dir_) / "snapshots", "snap_")) {
      if (step > step_)
        fs::remove(path);
      else
        kept.push_back(step);
    }
  });
  comm_.broadcast(kept);
  snapshots_.clear();
  for (const auto step : kept) {
    const auto path = fs::path(out_dir_) / "snapshots" / fmt::format("snap_{:010d}.h5", step);
    try {
      snapshots_.push_back(read_snapshot_entry(path.string(), comm_));
    } catch (const std::exception&) {
      // A snapshot the interrupted run did not finish is rewritten when the run passes it again.
    }
  }
  on_root([&] {
    const auto dir = fs::path(out_dir_) / "snapshots";
    if (!snapshots_.empty() || fs::exists(dir / "particles.xdmf")) write_snapshot_index(dir.string(), snapshots_);
  });
}

Checkpoint Simulation::start_from(const StartSpec& start, const RunOptions& opt) {
  const StageSpec& after = scene_.stages[start.after];
  const std::string next = scene_.stages[start.after + 1].name;
  const std::string where = fmt::format("{}: [start]", scene_.path);
  std::error_code ec;
  if (!fs::is_directory(start.from, ec))
    throw CheckpointError(fmt::format("{}: from = {}: no such run folder", where, start.from));
  // The newest checkpoint written at the end of that stage: it resumes at the top of the next one.
  const auto all = numbered_files(fs::path(start.from) / "checkpoints", "ckpt_");
  std::vector<std::int64_t> steps;
  for (auto it = all.rbegin(); it != all.rend(); ++it) {
    steps.push_back(it->first);
    // (A preparation that ends with that stage names the next stage "end".)
    if (const std::string at = read_checkpoint_info(it->second.string(), comm_).stage; at != next && at != "end")
      continue;
    Checkpoint ck = read_checkpoint(it->second.string(), comm_);
    StageCursor at;
    StateArchive saved = StateArchive::reader(ck.driver);
    at.archive(saved);
    if (at.stage != static_cast<std::int64_t>(start.after) + 1 || at.pressure != 0 || at.steps != 0 || at.started)
      continue;
    if (const std::string d = prefix_difference(ck.info.scene, scene_.resolved, start.after + 1); !d.empty())
      throw CheckpointError(fmt::format(
          "{}: from = {} is a run of another preparation: '{}' differs from {} (in the scene up to the end of stage "
          "'{}', which the two runs must share)",
          where, start.from, d, scene_.path, after.name));
    // The same scene up to the stage may still run at another time step: dt follows from every
    // stage (a bond stage's stiffnesses, a stage's rolling resistance).
    double dt_from = 0;
    saved.field("model.dt", dt_from);
    if (dt_from != scene_.model.dt)
      throw CheckpointError(fmt::format(
          "{}: from = {} ran at dt = {} s and {} at {} s (the critical step counts every stage of a scene: a bond "
          "stage's stiffnesses, a stage's rolling resistance); give both the same run.dt",
          where, start.from, dt_from, scene_.path, scene_.model.dt));
    // Its outputs up to the checkpoint, as this run would have written them.
    on_root([&] {
      const fs::path src(start.from), dst(opt.out_dir);
      for (const auto& [key, v] : ck.driver.ints) {
        if (key.rfind("len_", 0) != 0 || v.empty() || v[0] < 0) continue;
        const std::string name = key.substr(4);
        std::ifstream in(src / name, std::ios::binary);
        std::string bytes(static_cast<std::size_t>(v[0]), '\0');
        if (!in.read(bytes.data(), v[0]))
          throw CheckpointError(fmt::format("{}: {} in {} is shorter than at its checkpoint {}", where, name,
                                            start.from, it->second.string()));
        write_file_atomic((dst / name).string(), bytes);
      }
      if (fs::exists(src / "specimen.csv", ec))
        fs::copy_file(src / "specimen.csv", dst / "specimen.csv", fs::copy_options::overwrite_existing);
      for (const auto& [step, path] : numbered_files(src / "snapshots", "snap_"))
        if (step <= ck.info.step) {
          fs::create_directories(dst / "snapshots");
          fs::copy_file(path, dst / "snapshots" / path.filename(), fs::copy_options::overwrite_existing);
        }
    });
    release_scene_disks();
    restore(ck);
    return ck;
  }
  std::string listed;
  for (std::size_t k = 0; k < std::min<std::size_t>(steps.size(), 5); ++k) listed += fmt::format(" {}", steps[k]);
  throw CheckpointError(fmt::format(
      "{}: from = {} holds no checkpoint written at the end of stage '{}' ({}); run its preparation with "
      "checkpoint.stage_end = true (the default) and keep that checkpoint (checkpoint.keep), for example with a "
      "scene that ends with that stage",
      where, start.from, after.name,
      steps.empty() ? std::string("it has no checkpoints") : "its checkpoints are at steps" + listed));
}

void Simulation::check_restart_scene(const CheckpointInfo& info, const RunOptions& opt) const {
  if (info.scene == scene_.resolved) return;
  SceneChange c;
  try {
    c = compare_scenes(info.scene, scene_.resolved);
  } catch (const std::exception&) {
    throw CheckpointError(fmt::format("{}: its scene attribute cannot be read: the file is damaged", opt.restart));
  }
  if (!c.unsafe.empty())
    throw CheckpointError(
        fmt::format("{}: written for another scene: '{}' differs from {} (the checkpoint's scene was "
                    "{}); a restart must use the scene the checkpoint was written for",
                    opt.restart, c.unsafe, scene_.path, info.scene_path));
  if (!opt.force)
    throw CheckpointError(
        fmt::format("{}: the scene changed in '{}' since the checkpoint; this change leaves the "
                    "results alone, give --force to continue with it",
                    opt.restart, c.safe));
}

void Simulation::restore(const Checkpoint& ck) {
  const auto& d = ck.driver;
  // The model of the stage under way (its friction, damping, strengths and rotation), then the
  // rest of the driver's state once the engine holds the disks.
  StateArchive a = StateArchive::reader(d);
  ModelParams model = scene_.model;
  archive_model(a, model);
  engine_.configure(model);
  for (const auto& w : scene_.walls) engine_.walls.push_back(to_wall(w));
  if (ck.walls.size() != engine_.walls.size())
    throw CheckpointError(
        fmt::format("the checkpoint has {} walls, the scene {}", ck.walls.size(), engine_.walls.size()));
  const DiskSums sums = partition_disks(ck.particles, ck.walls);
  restore_particles(ck, engine_, comm_, [&](double x, double y) { return domain_.owner(x, y) == comm_.rank(); });
  domain_.rebuild(engine_);  // migration and ghosts, on an empty pair table
  restore_pairs(ck, engine_);
  derive_run_constants(sums);
  std::vector<double> strains = scene_.snapshot_strains;
  archive(a, &strains);
  if (step_ != ck.info.step) throw CheckpointError("the checkpoint's step and driver state disagree");
  resumed_stage_ = cursor_.stage;
  resumed_started_ = cursor_.started;
  if (strains != scene_.snapshot_strains) {
    // The list changed (--force): the strains the current stage has passed are done.
    const double eps_a = boundary_ && boundary_->reference_height() > 0 ? boundary_->eps_a() : 0.0;
    next_snapshot_strain_ = 0;
    while (next_snapshot_strain_ < scene_.snapshot_strains.size() &&
           eps_a >= scene_.snapshot_strains[next_snapshot_strain_])
      ++next_snapshot_strain_;
  }
}

void Simulation::archive_model(StateArchive& a, ModelParams& m) {
  a.field("model.dt", m.dt);
  a.field("model.friction", m.material.mu);
  a.field("model.rolling_friction", m.material.mu_roll);
  a.field("model.local_damping", m.damping.local_alpha);
  a.field("model.Rt", m.bond.Rt);
  a.field("model.Rs", m.bond.Rs);
  a.field("model.rotation", m.rotation);
}

void Simulation::archive(StateArchive& a, std::vector<double>* snapshot_strains) {
  a.field("step", step_);
  a.field("last_history_step", last_history_step_);
  a.field("bonds_formed", bonds_formed_);
  cursor_.archive(a);
  std::int64_t next = static_cast<std::int64_t>(next_snapshot_strain_);
  a.field("next_snapshot_strain", next);
  next_snapshot_strain_ = static_cast<std::size_t>(next);
  std::vector<double> strains = scene_.snapshot_strains;
  a.field("snapshot_strains", strains);
  if (snapshot_strains) *snapshot_strains = strains;
  // The boundary's strain reference, measured state and servo. A run without a box keeps the
  // box's fields (at rest), so that every checkpoint has the same fields.
  if (boundary_)
    boundary_->archive(a);
  else
    WallBoundary::archive_at_rest(a);
  a.field("strain_rate", strain_rate_);
  a.field("dt_bound_min", dt_bound_min_);
  shear_.archive(a, "shear.");
  if (!a.reading()) {
    ModelParams m = engine_.model;
    archive_model(a, m);
  }
}

void ServoPair::archive(StateArchive& a, const std::string& prefix) {
  a.field(prefix + "integral", integral);
  a.field(prefix + "proportional", proportional);
}

void ShearStats::archive(StateArchive& a, const std::string& prefix) {
  a.field(prefix + "steps", steps);
  a.field(prefix + "samples", samples);
  a.field(prefix + "windows", windows);
  a.field(prefix + "servo_sq", servo_sq);
  a.field(prefix + "servo_max", servo_max);
  a.field(prefix + "unbalanced", unbalanced);
  a.field(prefix + "ke_ratio", ke_ratio);
  a.field(prefix + "drift_sq", drift_sq);
  a.field(prefix + "drift_max", drift_max);
  a.field(prefix + "centre_max", centre_max);
  a.field(prefix + "cm_max", cm_max);
  a.field(prefix + "x0", x0);
  a.field(prefix + "y0", y0);
  a.field(prefix + "cm0", cm0);
  a.field(prefix + "cm_last", cm_last);
  a.field(prefix + "eps_last", eps_last);
}

}  // namespace bdem
