#pragma once
/// \file memory.hpp
/// What a run will need of memory, estimated from its scene before anything is allocated, and
/// what the machine (or the batch job's memory limit) can give it. `bdem check` prints the
/// estimate; `bdem check` and `bdem run` refuse a scene whose ranks on one machine would need
/// more than it has available.
#include <cstdint>
#include <optional>
#include <string>

#include "io/scene.hpp"
#include "parallel/comm.hpp"

namespace bdem {

/// Peak resident memory of a run, estimated from the sizes of the engine's stores (particle
/// arrays, pair table, bond registry), the copies of the scene's disks every rank holds while it
/// sets up, a specimen's generation and the buffers of a checkpoint, calibrated against measured
/// runs (docs/scene-format.md, "Memory").
struct MemoryEstimate {
  double per_rank = 0;  ///< bytes at the peak of one rank (every rank gets an equal share of the disks)
  double total = 0;     ///< bytes, all ranks together
  int ranks = 1;
  std::string phase;  ///< when the peak comes: "reading the scene", "the set-up", "the generation", "the run"
};

/// \param ranks the number of ranks of the run (>= 1)
MemoryEstimate estimate_memory(const Scene& scene, int ranks);

/// Memory a run may take on this machine, bytes, and where the figure comes from.
struct MemoryLimit {
  enum class Source : int { Variable, MemAvailable, Cgroup, Sysconf };
  double bytes = 0;
  Source source = Source::MemAvailable;
  /// "BDEM_MEMORY_LIMIT", "MemAvailable in /proc/meminfo", ... for messages.
  [[nodiscard]] const char* source_name() const;
};

/// The memory available on this machine: the smaller of /proc/meminfo's MemAvailable (or
/// sysconf's available pages) and what the process's cgroup (a batch job's allocation) still
/// allows. The environment variable BDEM_MEMORY_LIMIT (bytes, with an optional K, M, G or T
/// suffix of powers of 1024) replaces it; BDEM_MEMORY_LIMIT=none turns the check off (nullopt).
/// \throws SceneError if BDEM_MEMORY_LIMIT is not such a figure
std::optional<MemoryLimit> available_memory();

/// Bytes in a readable form: "646 MiB" (under 10 GiB), "38.2 GiB".
std::string format_bytes(double bytes);

/// Refuses (SceneError, the same one-line message on every rank) a run whose ranks on some
/// machine would need more than it has available: each machine's share is the per-rank
/// estimate times its number of ranks. Collective.
void check_memory(const Scene& scene, const MemoryEstimate& estimate, const Comm& comm);

}  // namespace bdem
