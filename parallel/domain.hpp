#pragma once
/// \file domain.hpp
/// Domain decomposition: the block grid and its partition (parallel/partition.hpp), migration
/// (parallel/migration.hpp) and the ghost layer (parallel/ghosts.hpp), composed at each
/// neighbour-list rebuild as [re-partition] -> migrate -> prune bonds -> ghosts -> pair table.
///
/// Boundary pairs are evaluated on both ranks from byte-identical inputs, so their forces and
/// history agree without reverse communication. On one rank none of this communicates.
#include <cstdint>
#include <vector>

#include "core/engine.hpp"
#include "parallel/comm.hpp"
#include "parallel/domain_options.hpp"
#include "parallel/ghosts.hpp"
#include "parallel/partition.hpp"

namespace bdem {

class Domain {
 public:
  Domain(const Comm& comm, DomainOptions opt) : comm_(comm), opt_(opt) {}

  /// Lays the block grid over the given points (every rank passes the same set) and partitions
  /// it by the count of the first n_counted points (the particles; the rest only widen the grid).
  /// \param halo interaction range h, m.
  /// \pre collective; the same points on every rank. \post every rank holds the same partition.
  void initial_partition(const std::vector<double>& x, const std::vector<double>& y, double halo,
                         std::size_t n_counted = static_cast<std::size_t>(-1));

  /// Rank owning the block that contains (x, y); positions outside the grid fall in edge blocks.
  [[nodiscard]] int owner(double x, double y) const { return part_.owner(x, y); }

  /// Re-partitions if needed, migrates, rebuilds the ghost layer and the engine's pair table.
  /// \pre collective: every rank calls it at the same step.
  /// \post every owned disk lies in a block of this rank; ghosts are current; engine.rebuild() done.
  void rebuild(Engine& e);

  /// Refreshes the ghosts' kinematics from their owners.
  /// \pre collective; rebuild() was called since the last change of ownership.
  /// \post every ghost's position, velocity and spin equal its owner's.
  void update_ghosts(Engine& e) { ghosts_.forward(e, comm_); }

  [[nodiscard]] std::int64_t repartitions() const { return repartitions_; }
  [[nodiscard]] std::int64_t blocks() const { return static_cast<std::int64_t>(part_.blocks()); }
  /// max/mean of owned particles over ranks at the last rebuild.
  [[nodiscard]] double last_imbalance() const { return imbalance_; }

 private:
  /// The target number of blocks of a grid.
  [[nodiscard]] double target_blocks() const { return static_cast<double>(opt_.blocks_per_rank) * comm_.size(); }

  const Comm& comm_;
  DomainOptions opt_;
  double halo_ = 0.0;  // m
  Partition part_;
  GhostExchange ghosts_;
  std::int64_t repartitions_ = 0;
  double imbalance_ = 1.0;
  std::int64_t total_ = -1;
};

}  // namespace bdem
