#pragma once
/// \file snapshot.hpp
/// HDF5 snapshots of particle, contact and wall fields, with XDMF indexes that ParaView opens as
/// time series, one for each grid (layout: docs/snapshots.md). Written collectively by all ranks,
/// tables in global order, so that the file does not depend on the number of ranks.
#include <cstdint>
#include <string>
#include <vector>

#include "core/engine.hpp"
#include "parallel/comm.hpp"

namespace bdem {

/// The macroscopic state stamped on a snapshot.
struct SnapshotMeta {
  std::int64_t step = 0;
  double time = 0;    ///< s
  std::string stage;  ///< the stage running, or "run"
  bool has_box = false;
  double eps_a = 0, eps_v = 0, e = 0, p = 0, q = 0;  ///< as in history.csv (Pa)
  double box[4] = {0, 0, 0, 0};                      ///< xmin, ymin, xmax, ymax of the walls, m
};

/// Version of the snapshot layout written (root attribute `schema_version`).
inline constexpr std::int64_t kSnapshotSchemaVersion = 2;

/// One snapshot as the XDMF indexes list it.
struct SnapshotEntry {
  std::string file;  ///< file name, relative to the XDMF files (they share its folder)
  std::int64_t step = 0;
  double time = 0;  ///< s
  /// Rows of its particle and contact tables, and walls (0 in a file of layout version 1).
  std::uint64_t particles = 0, contacts = 0, walls = 0;
  std::int64_t schema_version = kSnapshotSchemaVersion;  ///< layout version of the file
};

/// Writes a snapshot of `e` (via a temporary name). Collective. \return its index entry, with
/// `file` set to the file name alone.
SnapshotEntry write_snapshot(const std::string& path, const Engine& e, const Comm& comm, const SnapshotMeta& m);

/// Reads a snapshot's index entry (step, time, table sizes, layout version). Collective; throws
/// h5::Error.
SnapshotEntry read_snapshot_entry(const std::string& path, const Comm& comm);

/// The grids of a snapshot, each indexed by an XDMF file of its own: `particles` (a vertex cell
/// per disk), `contacts` (a line cell per pair, between the centres) and `walls` (a line cell
/// per wall, its segment across the specimen).
enum class SnapshotGrid { particles, contacts, walls };

/// Name of a grid, and of its XDMF file without the extension.
const char* snapshot_grid_name(SnapshotGrid g);

/// The XDMF 3 text of the time series of one grid over `entries` (files in the XDMF file's
/// folder). Entries of an older layout version, which lack the tables it names, are left out.
std::string snapshots_xdmf(const std::vector<SnapshotEntry>& entries, SnapshotGrid g);

/// Writes, atomically, the XDMF index of every grid, `dir/particles.xdmf`, `dir/contacts.xdmf`
/// and `dir/walls.xdmf`, for the snapshots `entries` in `dir`. Not collective (rank 0's task).
void write_snapshot_index(const std::string& dir, const std::vector<SnapshotEntry>& entries);

}  // namespace bdem
