#pragma once
/// \file checkpoint.hpp
/// Checkpoints: the complete state of a run in one HDF5 file, written collectively by all ranks
/// and readable on any number of ranks (layout in docs/snapshots.md, restart in docs/restart.md).
///
/// The engine's state is written here (particles with forces, pair history, bond registry,
/// walls, breakage counters); what the driver adds (protocol position, servo state, output file
/// lengths) travels as named arrays in DriverState, which this layer stores without knowing
/// their meaning. Every table has a checksum; a file is written under a temporary name and
/// renamed once closed, so that a crash at any moment leaves the earlier checkpoints intact.
#include <cstdint>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/engine.hpp"
#include "parallel/comm.hpp"
#include "parallel/redistribute.hpp"

namespace bdem {

/// A checkpoint that cannot be used: unreadable, damaged, of another schema or another scene.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Named arrays of the driver's state (identical on every rank).
struct DriverState {
  std::map<std::string, std::vector<double>> reals;
  std::map<std::string, std::vector<std::int64_t>> ints;
  std::map<std::string, std::string> strings;
};

/// What a checkpoint says about itself (root attributes and table sizes).
struct CheckpointInfo {
  static constexpr std::int64_t kSchemaVersion = 5;
  std::int64_t schema_version = kSchemaVersion;
  std::string bdem_version;
  std::int64_t step = 0;
  double time = 0;         ///< s
  std::int64_t ranks = 0;  ///< ranks that wrote the file
  std::string stage;       ///< the stage running when it was written ("" without stages)
  std::string scene_path;  ///< the scene file of the run
  std::string scene;       ///< the resolved scene (TOML), to check a restart against
  std::uint64_t particles = 0, contacts = 0, bonds = 0, walls = 0;
};

/// The state of one wall, with the results of its last force evaluation summed over ranks.
struct WallRecord {
  double px, py, vx, vy;
  double min_gap;  ///< m, smallest over ranks
  std::int64_t contacts;
  std::int64_t force_x[ExactSum::kWords], force_y[ExactSum::kWords];
};

/// Everything a checkpoint holds, read whole on every rank.
struct Checkpoint {
  CheckpointInfo info;
  std::vector<ParticleRecord> particles;          ///< in id order
  std::vector<ContactStore::HistoryRow> history;  ///< in key order
  std::vector<double> fn, fs;                     ///< forces of the history rows, N
  std::vector<PairKey> bond_keys;                 ///< in key order
  std::vector<BreakMode> bond_states;
  std::vector<WallRecord> walls;  ///< in the engine's wall order
  LocalCounts counts;             ///< totals over ranks
  DriverState driver;
};

/// The bond registry in global key order, each entry taken from the owner of its lower id (an
/// entry shared by two ranks is on both). Collective.
GlobalBlock<BondEntry> bonds_in_global_order(const Engine& e, const Comm& comm);

/// Writes a checkpoint of `e` to `path` (through `path`.tmp and a rename). Collective.
/// \pre info.step, time, stage, scene_path and scene are set; the rest is filled in here.
/// \post on return the file at `path` is complete on disk on every rank.
void write_checkpoint(const std::string& path, const Engine& e, const Comm& comm, CheckpointInfo info,
                      const DriverState& driver);

/// Reads and verifies a checkpoint. Collective. Throws CheckpointError with one line naming the
/// file and what is wrong (not HDF5, truncated, failed checksum, other schema version).
Checkpoint read_checkpoint(const std::string& path, const Comm& comm);

/// Reads only the attributes and table sizes (for `bdem info`). Collective.
CheckpointInfo read_checkpoint_info(const std::string& path, const Comm& comm);

/// Restores a checkpoint into `e` in three steps, around the driver's partition and rebuild:
///  1. restore_particles: the disks this rank owns (`owns(x, y)` says whether a position falls in
///     its domain), the walls (in the order of `e.walls`, which must already hold the scene's
///     walls) and the breakage counters (on rank 0: they are only ever summed);
///  2. (the driver rebuilds the domain: migration, ghosts, an empty pair table);
///  3. restore_pairs: the pair history and bond registry of the owned disks, merged into a
///     rebuilt pair table, with the forces of the last evaluation (for outputs written before
///     the next step).
/// \post after restore_pairs the engine is ready for the next step.
void restore_particles(const Checkpoint& c, Engine& e, const Comm& comm,
                       const std::function<bool(double, double)>& owns);
void restore_pairs(const Checkpoint& c, Engine& e);

}  // namespace bdem
