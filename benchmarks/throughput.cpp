/// \file throughput.cpp
/// Single-rank throughput of the engine, phase by phase (benchmarks/README.md).
///
///   bdem_throughput SCENE [--set key=value]... [--steps N] [--warmup W] [--chunk C]
///
/// Loads the scene as `bdem run` does, sets up one engine holding every particle (the same
/// steps as the driver's setup: particles, walls, neighbour list, bonds of the initial
/// contacts, first force evaluation), then runs W untimed warm-up steps and N timed steps of
/// Engine::step_serial (kick_drift, rebuild when needed, compute_forces, kick: the phases of the
/// driver's step) with a clock at the end of each phase. There is no MPI, no output and no
/// statistics gathering in the loop: this is the cost of the core alone.
///
/// The timed steps are split into chunks of C steps (default N/20). Besides the totals, the
/// fastest chunk, with the time of its rebuilds taken out, gives the stepping rate least
/// disturbed by other processes on the machine; the cheapest rebuild gives the cost of one
/// neighbour-list rebuild. Prints one JSON object on stdout.
#include <fmt/format.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include "core/engine.hpp"
#include "io/scene.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
double secs(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

template <class V>
double bytes(const V& v) {
  return static_cast<double>(v.capacity() * sizeof(typename V::value_type));
}

[[noreturn]] void usage() {
  std::fprintf(stderr, "usage: bdem_throughput SCENE [--set key=value]... [--steps N] [--warmup W] [--chunk C]\n");
  std::exit(2);
}

struct Chunk {
  long long steps = 0;
  double wall = 0, rebuild = 0;
  int rebuilds = 0;
};

}  // namespace

int main(int argc, char** argv) {
  std::string scene_path;
  std::vector<std::string> sets;
  long long steps = -1, warmup = 0, chunk = 0;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--set" && k + 1 < argc) {
      sets.emplace_back(argv[++k]);
    } else if (a == "--steps" && k + 1 < argc) {
      steps = std::stoll(argv[++k]);
    } else if (a == "--warmup" && k + 1 < argc) {
      warmup = std::stoll(argv[++k]);
    } else if (a == "--chunk" && k + 1 < argc) {
      chunk = std::stoll(argv[++k]);
    } else if (scene_path.empty() && a[0] != '-') {
      scene_path = a;
    } else {
      usage();
    }
  }
  if (scene_path.empty()) usage();
  try {
    auto t = Clock::now();
    const bdem::Scene scene = bdem::load_scene(scene_path, sets);
    const double t_load = since(t);
    if (steps < 0) steps = scene.steps;
    if (chunk <= 0) chunk = std::max<long long>(1, steps / 20);

    t = Clock::now();
    bdem::Engine e;
    e.configure(scene.model);
    e.simd = scene.parallel.simd;
    auto& p = e.particles;
    const auto& mat = scene.model.material;
    p.reserve(scene.particles.size());
    for (const auto& s : scene.particles)
      p.add_owned(s.id, s.x, s.y, s.r, mat.density * M_PI * s.r * s.r * mat.thickness, s.motion, s.vx, s.vy, s.w);
    for (const auto& w : scene.walls) e.walls.push_back(bdem::to_wall(w));
    auto t1 = Clock::now();
    e.rebuild();
    const double t_first_rebuild = since(t1);
    t1 = Clock::now();
    if (!scene.bond_pairs.empty()) e.form_bonds(scene.bond_pairs);
    if (scene.bond_all_contacts) e.form_touching_bonds();
    const double t_bonding = since(t1);
    e.compute_forces(0.0, 0);
    const double t_setup = since(t);

    std::int64_t step = 0;
    for (long long s = 0; s < warmup; ++s) e.step_serial(++step);

    const std::int64_t rebuilds0 = e.rebuilds();
    double t_drift = 0, t_rebuild = 0, t_forces = 0, t_kick = 0, cheapest_rebuild = 0;
    std::vector<Chunk> chunks;
    const auto t_loop = Clock::now();
    const double cpu0 = cpu_seconds();
    for (long long s = 0; s < steps; ++s) {
      if (s % chunk == 0) chunks.emplace_back();
      Chunk& ch = chunks.back();
      const auto a = Clock::now();
      auto last = a;
      // Each phase's time, from the end of the one before.
      e.step_serial(++step, [&](bdem::StepPhase phase) {
        const auto now = Clock::now();
        const double t = secs(last, now);
        last = now;
        switch (phase) {
          case bdem::StepPhase::Drifted:
            t_drift += t;
            break;
          case bdem::StepPhase::Rebuilt:
            t_rebuild += t;
            ch.rebuild += t;
            ++ch.rebuilds;
            cheapest_rebuild = cheapest_rebuild == 0 ? t : std::min(cheapest_rebuild, t);
            break;
          case bdem::StepPhase::Forces:
            t_forces += t;
            break;
          case bdem::StepPhase::Kicked:
            t_kick += t;
            break;
        }
      });
      ch.wall += secs(a, last);
      ++ch.steps;
    }
    const double t_steps = since(t_loop);
    const double cpu_steps = cpu_seconds() - cpu0;

    // Per-step cost of the chunks without their rebuilds: fastest and median.
    std::vector<double> per_step;
    for (const auto& ch : chunks) per_step.push_back((ch.wall - ch.rebuild) / static_cast<double>(ch.steps));
    std::sort(per_step.begin(), per_step.end());
    const double best_step = per_step.empty() ? 0.0 : per_step.front();
    const double median_step = per_step.empty() ? 0.0 : per_step[per_step.size() / 2];

    // Final state: pairs in the table, touching pairs, intact bonds.
    const auto& c = e.contacts;
    std::int64_t touching = 0, bonded = 0;
    for (std::size_t k = 0; k < c.size(); ++k) {
      const double dx = p.x[c.j[k]] - p.x[c.i[k]], dy = p.y[c.j[k]] - p.y[c.i[k]];
      const double rs = p.r[c.i[k]] + p.r[c.j[k]];
      touching += dx * dx + dy * dy < rs * rs;
      bonded += (c.flags[k] & bdem::ContactStore::kBonded) != 0;
    }
    const double n = static_cast<double>(p.size());
    // Bytes held by the main per-particle and per-pair arrays (capacity; the pair history and the
    // cell list exist only during a rebuild).
    double b_particles = 0;
    bdem::for_each_field([&](auto f) { b_particles += bytes(p.*f.column); });
    double b_pairs = 0;
    for (const auto& v : c.history) b_pairs += bytes(v);
    b_pairs += bytes(c.flags) + bytes(c.i) + bytes(c.j) + bytes(c.fn) + bytes(c.fs) + bytes(c.fxj) + bytes(c.fyj) +
               bytes(c.adj) + bytes(c.adj_start);
    const auto rate = [&](double seconds_per_step) { return seconds_per_step > 0 ? n / seconds_per_step : 0.0; };
    const double st = steps > 0 ? t_steps / static_cast<double>(steps) : 0.0;
    const std::int64_t rebuilds = e.rebuilds() - rebuilds0;
    fmt::print(
        "{{\"scene\": \"{}\", \"particles\": {}, \"bonds_formed\": {}, \"steps\": {}, \"warmup\": {}, \"chunk\": {},\n"
        " \"load_seconds\": {:.4f}, \"setup_seconds\": {:.4f}, \"first_rebuild_seconds\": {:.4f}, "
        "\"bonding_seconds\": {:.4f},\n"
        " \"step_seconds\": {:.4f}, \"particle_steps_per_second\": {:.6g}, \"us_per_step\": {:.3f},\n"
        " \"step_cpu_seconds\": {:.4f}, \"particle_steps_per_cpu_second\": {:.6g},\n"
        " \"particle_steps_per_second_without_rebuilds\": {:.6g},\n"
        " \"best_chunk_particle_steps_per_second\": {:.6g}, \"median_chunk_particle_steps_per_second\": {:.6g},\n"
        " \"rebuilds\": {}, \"seconds_per_rebuild\": {:.4f}, \"cheapest_rebuild_seconds\": {:.4f},\n"
        " \"phase_seconds\": {{\"kick_drift\": {:.4f}, \"rebuild\": {:.4f}, \"compute_forces\": {:.4f}, "
        "\"kick\": {:.4f}}},\n"
        " \"pairs\": {}, \"touching\": {}, \"coordination\": {:.3f}, \"bonds_intact\": {},\n"
        " \"bytes_per_particle_particles\": {:.1f}, \"bytes_per_particle_pairs\": {:.1f}, \"peak_rss_mib\": {:.1f}}}\n",
        scene_path, p.size(), e.counts.bonds_formed, steps, warmup, chunk, t_load, t_setup, t_first_rebuild, t_bonding,
        t_steps, rate(st), 1e6 * st, cpu_steps, cpu_steps > 0 ? n * static_cast<double>(steps) / cpu_steps : 0.0,
        t_steps > t_rebuild ? n * static_cast<double>(steps) / (t_steps - t_rebuild) : 0.0, rate(best_step),
        rate(median_step), rebuilds, rebuilds > 0 ? t_rebuild / static_cast<double>(rebuilds) : 0.0, cheapest_rebuild,
        t_drift, t_rebuild, t_forces, t_kick, c.size(), touching, 2.0 * static_cast<double>(touching) / n, bonded,
        b_particles / n, b_pairs / n, peak_rss_mib());
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "bdem_throughput: %s\n", ex.what());
    return 1;
  }
  return 0;
}
