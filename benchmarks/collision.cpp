/// \file collision.cpp
/// Two-disk collision: error in the restitution coefficient and in the contact duration against
/// the time-step factor, with the cost (benchmarks/README.md, results in RESULTS.md).
///
///   bdem_collision [--work DIR] [--factors F,F,...] [--betas B,B,...] [--phases P] [--min-seconds S]
///
/// Two equal disks (r = 4 mm, the default material: density 2650 kg/m^3, unit thickness,
/// k_n = 2.1e8 N/m) approach head-on at 0.1 m/s each. For every normal damping ratio beta
/// (`[damping] normal`), with `clip_normal` false and true, and every `[run] dt_factor` f, the
/// scene is written to WORK, loaded by bdem's own scene reader (so that dt = f times bdem's critical
/// step, lowered by the dashpot), and run on one engine with the step loop of `bdem run`
/// (kick_drift, rebuild when needed, compute_forces, kick) until the disks have separated.
///
/// Closed forms (docs/physics.md §3, core/engine.cpp): the normal force is
/// F = k u + 2 beta sqrt(k m_eff) u', m_eff = m/2, w0 = sqrt(k/m_eff), s = sqrt(1 - beta^2).
///  - unclipped: the force acts while u > 0, half a damped period, t_c = pi / (w0 s), and
///    e = exp(-pi beta / s) (near the end the dashpot pulls);
///  - clipped (F >= 0): the force ends when k u + c u' = 0, at w0 s t = pi - atan(2 beta s /
///    (1 - 2 beta^2)) =: phi, so t_c = phi / (w0 s) and e = exp(-beta phi / s); the disks then fly
///    apart still overlapping.
/// Measured: e = (v_2 - v_1) after / (v_1 - v_2) before; t_c from the first instant of overlap to
/// the end of the force. Between steps the positions are linear in time (the drift of velocity
/// Verlet), so the start and, unclipped, the end of the overlap are found exactly by linear
/// interpolation of u; clipped, the end is where the unclipped force k u + c u' (with the velocity
/// the dashpot saw) crosses zero, interpolated between the last step with a force and the first
/// without. The phase of the first touch within a step changes the result at large steps, so each
/// case is run with P touch phases (0.5/P, 1.5/P, ... of a step) and the mean and the worst error
/// are reported.
///
/// Cost: the step loop of each collision, timed on its own (no set-up, no output), repeated
/// until it has run for S seconds (default 0.05), the fastest repetition kept; it is reported per
/// collision and per step. Prints a Markdown table on stdout and writes WORK/collision.csv.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/engine.hpp"
#include "io/scene.hpp"

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kPi = 3.14159265358979323846;
constexpr double kR = 0.004, kRho = 2650.0, kKn = 2.1e8, kV0 = 0.1;

std::vector<double> parse_list(const std::string& s) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(std::stod(item));
  return out;
}

struct Exact {
  double tc, e;
};
Exact closed_form(double w0, double beta, bool clip) {
  const double s = std::sqrt(1.0 - beta * beta);
  if (!clip) return {kPi / (w0 * s), std::exp(-kPi * beta / s)};
  const double phi = kPi - std::atan2(2.0 * beta * s, 1.0 - 2.0 * beta * beta);
  return {phi / (w0 * s), std::exp(-beta * phi / s)};
}

struct Measured {
  double tc = 0, e = 0, seconds = 0;
  long steps = 0;  // steps of the run (to separation and a little beyond)
  bool ok = false;
};

/// One collision: the scene at `path` (its disks touch after `gap` of free flight). If
/// `time_it`, the step loop is repeated until it has run `min_seconds`, the fastest kept.
Measured collide(const std::string& path, double beta, bool clip, double gap, bool time_it, double min_seconds) {
  const bdem::Scene scene = bdem::load_scene(path, {});
  const double dt = scene.model.dt;
  const double m_eff = 0.5 * kRho * kPi * kR * kR, c = 2.0 * beta * std::sqrt(kKn * m_eff);
  Measured out;
  double best = 1e300, total = 0;
  for (int rep = 0; rep == 0 || (time_it && total < min_seconds); ++rep) {
    bdem::Engine e;
    e.configure(scene.model);
    auto& p = e.particles;
    const auto& mat = scene.model.material;
    for (const auto& s : scene.particles)
      p.add_owned(s.id, s.x, s.y, s.r, mat.density * kPi * s.r * s.r * mat.thickness, s.motion, s.vx, s.vy, s.w);
    e.rebuild();
    e.compute_forces(0.0, 0);
    // Positions by id: store index 0 and 1 are disks 1 and 2 until a rebuild, which two disks
    // never need here (they move far less than the skin).
    auto un_now = [&] { return 2.0 * kR - (p.x[1] - p.x[0]); };
    const double v_before = p.vx[0] - p.vx[1];
    double t_in = -1, t_out = -1, un_prev = un_now(), f_prev = 0;
    long after = 0;
    std::int64_t step = 0;
    const long max_steps = static_cast<long>(20.0 * (gap / (2 * kV0) + kPi / std::sqrt(kKn / m_eff)) / dt) + 100;
    const auto t0 = Clock::now();
    while (step < max_steps) {
      double un = 0.0;
      // Measured after the force evaluation, with the velocities the dashpot saw.
      e.step_serial(++step, [&](bdem::StepPhase phase) {
        if (phase != bdem::StepPhase::Forces) return;
        un = un_now();
        const double t = static_cast<double>(step) * dt;
        const double f = e.contacts.size() > 0 ? e.contacts.fn[0] : 0.0;
        if (t_in < 0 && un > 0.0) t_in = t - dt * un / (un - un_prev);
        if (t_in >= 0 && t_out < 0) {
          if (!clip && un <= 0.0) {
            t_out = t - dt * un / (un - un_prev);
          } else if (clip && f == 0.0 && f_prev > 0.0) {
            // The unclipped force with the velocities the dashpot saw (those of this force evaluation).
            const double g = kKn * un - c * (p.vx[1] - p.vx[0]);
            t_out = t - dt + dt * f_prev / (f_prev - std::min(g, 0.0));
          }
        }
        f_prev = f;
      });
      un_prev = un;
      if (t_out >= 0 && un <= 0.0 && ++after > 2) break;
    }
    const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
    best = std::min(best, secs);
    total += secs;
    out.steps = step;
    out.ok = t_in >= 0 && t_out > t_in && un_now() <= 0.0;
    out.tc = t_out - t_in;
    out.e = (p.vx[1] - p.vx[0]) / v_before;
  }
  out.seconds = best;
  return out;
}

std::string scene_text(double beta, bool clip, double factor, double gap) {
  return fmt::format(
      "# bdem_collision: two disks head-on, beta = {}, clip_normal = {}, dt_factor = {}\n"
      "particles = [\n"
      "  {{id = 1, x = {:.17g}, y = 0.0, r = {}, vx = {}}},\n"
      "  {{id = 2, x = {:.17g}, y = 0.0, r = {}, vx = {}}},\n"
      "]\n\n[material]\ndensity = {}\nthickness = 1.0\nkn = {}\nks = 6.0e7\nmu = 0.2\n\n"
      "[damping]\nnormal = {}\nclip_normal = {}\n\n[run]\nsteps = 1\ndt_factor = {}\n",
      beta, clip, factor, -(kR + 0.5 * gap), kR, kV0, kR + 0.5 * gap, kR, -kV0, kRho, kKn, beta, clip, factor);
}

[[noreturn]] void usage() {
  std::fprintf(stderr,
               "usage: bdem_collision [--work DIR] [--factors F,F,...] [--betas B,B,...] [--phases P] "
               "[--min-seconds S]\n");
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::string work = "/tmp/bdem-collision";
  std::vector<double> factors = {0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 0.9}, betas = {0.0, 0.1, 0.3};
  int phases = 8;
  double min_seconds = 0.05;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (k + 1 >= argc) usage();
    if (a == "--work") {
      work = argv[++k];
    } else if (a == "--factors") {
      factors = parse_list(argv[++k]);
    } else if (a == "--betas") {
      betas = parse_list(argv[++k]);
    } else if (a == "--phases") {
      phases = std::stoi(argv[++k]);
    } else if (a == "--min-seconds") {
      min_seconds = std::stod(argv[++k]);
    } else {
      usage();
    }
  }
  try {
    std::filesystem::create_directories(work);
    const double m_eff = 0.5 * kRho * kPi * kR * kR, w0 = std::sqrt(kKn / m_eff);
    std::ofstream csv(work + "/collision.csv");
    csv << "beta,clip_normal,dt_factor,dt,w0_dt,phase,steps_per_collision,e,e_exact,tc,tc_exact,steps,loop_seconds\n";
    fmt::print(
        "| beta | clip_normal | dt_factor | w0 dt | steps per collision | rel. error e, mean (worst) | "
        "rel. error t_c, mean (worst) | us per collision | ns per step |\n");
    fmt::print("|---|---|---|---|---|---|---|---|---|\n");
    for (const double beta : betas)
      for (const bool clip : {false, true}) {
        if (beta == 0.0 && clip) continue;  // without a dashpot the force never pulls: the same run
        const Exact x = closed_form(w0, beta, clip);
        for (const double f : factors) {
          double e_sum = 0, e_worst = 0, t_sum = 0, t_worst = 0, spc = 0, dt = 0, secs = 0;
          long steps = 0;
          for (int ph = 0; ph < phases; ++ph) {
            // dt from bdem's reader: write the scene once with any gap, read dt, then set the gap.
            const std::string path = fmt::format("{}/b{}_{}_f{}_p{}.toml", work, beta, clip ? "clip" : "noclip", f, ph);
            { std::ofstream(path) << scene_text(beta, clip, f, 0.0); }
            dt = bdem::load_scene(path, {}).model.dt;
            const double gap = 2.0 * kV0 * dt * (10.0 + (ph + 0.5) / phases);  // first touch in step 11
            { std::ofstream(path) << scene_text(beta, clip, f, gap); }
            const Measured r = collide(path, beta, clip, gap, ph == 0, min_seconds);
            if (!r.ok) throw std::runtime_error("no complete collision in " + path);
            const double de = (r.e - x.e) / x.e, dtc = (r.tc - x.tc) / x.tc;
            e_sum += de / phases;
            t_sum += dtc / phases;
            e_worst = std::max(e_worst, std::fabs(de));
            t_worst = std::max(t_worst, std::fabs(dtc));
            spc += r.tc / dt / phases;
            if (ph == 0) {
              secs = r.seconds;
              steps = r.steps;
            }
            csv << fmt::format("{},{},{},{:.6g},{:.6g},{},{:.6g},{:.10g},{:.10g},{:.10g},{:.10g},{},{:.6g}\n", beta,
                               clip, f, dt, w0 * dt, ph, r.tc / dt, r.e, x.e, r.tc, x.tc, r.steps, r.seconds);
          }
          fmt::print("| {} | {} | {} | {:.3g} | {:.1f} | {:+.2e} ({:.2e}) | {:+.2e} ({:.2e}) | {:.1f} | {:.0f} |\n",
                     beta, beta == 0.0 ? "either" : (clip ? "true" : "false"), f, w0 * dt, spc, e_sum, e_worst, t_sum,
                     t_worst, 1e6 * secs * spc / static_cast<double>(steps), 1e9 * secs / static_cast<double>(steps));
        }
      }
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "bdem_collision: %s\n", ex.what());
    return 1;
  }
  return 0;
}
