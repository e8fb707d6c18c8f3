#pragma once
/// \file simulation.hpp
/// The step loop of a run: sets up the engine from a scene, steps it, gathers statistics and
/// writes the outputs on rank 0.
#include <cstdint>
#include <string>
#include <unordered_map>

#include "core/engine.hpp"
#include "io/output.hpp"
#include "io/scene.hpp"
#include "parallel/comm.hpp"

namespace bdem {

struct RunOptions {
  std::string out_dir = "out";
  bool overwrite = false;
  bool quiet = false;
};

/// A numerical check failed during the run (NaN, runaway energy): the run stops.
class InstabilityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Global statistics of one output step (identical on every rank).
struct Stats {
  double ke = 0.0;  ///< kinetic energy, translational + rotational, J
  std::int64_t contacts = 0;
  std::int64_t bonds_intact = 0;
  std::int64_t broken[4] = {0, 0, 0, 0};
  double unbalanced = 0.0;   ///< mean |net force| / mean |contact force|
  double overlap_max = 0.0;  ///< largest overlap, m
};

class Simulation {
 public:
  Simulation(const Scene& scene, const Comm& comm);

  /// Runs the scene to its last step, writing outputs into opt.out_dir.
  void run(const RunOptions& opt);

  [[nodiscard]] const Engine& engine() const { return engine_; }

 private:
  void setup();
  Stats gather_stats();
  void write_history(std::int64_t step, const Stats& st);
  void write_traces(std::int64_t step);

  const Scene& scene_;
  const Comm& comm_;
  Engine engine_;
  CsvFile history_, particles_, pairs_, breakage_;
  std::unordered_map<Gid, std::size_t> trace_index_;  ///< local index of each traced particle
};

}  // namespace bdem
