#pragma once
/// \file simulation.hpp
/// The step loop of a run: sets up the engine and the domain decomposition from a scene,
/// steps it, gathers statistics and writes the outputs on rank 0.
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/engine.hpp"
#include "io/output.hpp"
#include "io/scene.hpp"
#include "parallel/comm.hpp"
#include "parallel/domain.hpp"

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

/// Global statistics of one output step (identical on every rank, whatever the rank count).
struct Stats {
  double ke = 0.0;  ///< kinetic energy, translational + rotational, J
  std::int64_t contacts = 0;
  std::int64_t bonds_intact = 0;
  std::int64_t broken[4] = {0, 0, 0, 0};
  double unbalanced = 0.0;   ///< mean |net force| on free disks / mean |contact force|
  double overlap_max = 0.0;  ///< largest overlap, m
};

class Simulation {
 public:
  Simulation(const Scene& scene, const Comm& comm);

  /// Runs the scene to its last step, writing outputs into opt.out_dir. Collective.
  void run(const RunOptions& opt);

  [[nodiscard]] const Engine& engine() const { return engine_; }
  [[nodiscard]] const Domain& domain() const { return domain_; }

 private:
  void setup();
  Stats gather_stats();
  void write_history(std::int64_t step, const Stats& st);
  void write_traces(std::int64_t step);
  void flush_events();
  void write_final_state(const std::string& path);

  const Scene& scene_;
  const Comm& comm_;
  Engine engine_;
  Domain domain_;
  CsvFile history_, particles_, pairs_, breakage_;
  std::vector<Gid> traced_ids_;             ///< particles whose state rank 0 needs for traces
  std::vector<BreakEvent> pending_events_;  ///< this rank's break events not yet written
};

}  // namespace bdem
