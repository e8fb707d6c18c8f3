#pragma once
/// \file snapshot.hpp
/// HDF5 snapshots of particle and contact fields, with an XDMF index that ParaView opens as a
/// time series (layout: docs/snapshots.md). Written collectively by all ranks, tables in global
/// order, so that the file does not depend on the number of ranks.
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

/// One snapshot as the XDMF index lists it.
struct SnapshotEntry {
  std::string file;  ///< path relative to the XDMF file
  std::int64_t step = 0;
  double time = 0;
  std::uint64_t particles = 0, contacts = 0;
};

/// Writes a snapshot of `e` (via a temporary name). Collective. \return its index entry, with
/// `file` set to the file name alone.
SnapshotEntry write_snapshot(const std::string& path, const Engine& e, const Comm& comm, const SnapshotMeta& m);

/// Reads a snapshot's index entry (step, time, table sizes). Collective; throws h5::Error.
SnapshotEntry read_snapshot_entry(const std::string& path, const Comm& comm);

/// The XDMF 3 text of a time series of snapshots in `dir` (relative to the XDMF file).
std::string snapshots_xdmf(const std::vector<SnapshotEntry>& entries, const std::string& dir);

}  // namespace bdem
