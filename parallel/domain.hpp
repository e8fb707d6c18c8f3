#pragma once
/// \file domain.hpp
/// Domain decomposition: a grid of square blocks assigned to ranks by METIS, particle migration
/// with the contact and bond history the particles own, and ghost exchange.
///
/// Communication plans, stated once:
///  - Migration (at a rebuild): a disk whose block belongs to another rank moves there with every
///    pair-history row it takes part in and every registry bond that names it. Rows and bonds of
///    a pair shared by two ranks exist on both and are identical, so the receiver keeps one.
///  - Ghosts (at a rebuild): a disk is copied to every other rank owning a block within the halo
///    h = 2 r_max + skin of it; the copy carries shape and kinematics.
///  - Forward (every step): the ghosts' positions, velocities and spins are refreshed from their
///    owners along the same lists.
/// Boundary pairs are evaluated on both ranks from byte-identical inputs, so their forces and
/// history agree without reverse communication. On one rank none of this communicates.
#include <cstdint>
#include <vector>

#include "core/engine.hpp"
#include "parallel/comm.hpp"
#include "parallel/domain_options.hpp"

namespace bdem {

class Domain {
 public:
  Domain(const Comm& comm, DomainOptions opt) : comm_(comm), opt_(opt) {}

  /// Lays the block grid over the given points (every rank passes the same set) and partitions
  /// it by the count of the first n_counted points (the particles; the rest only widen the grid).
  /// \param halo interaction range h, m. Collective.
  void initial_partition(const std::vector<double>& x, const std::vector<double>& y, double halo,
                         std::size_t n_counted = static_cast<std::size_t>(-1));

  /// Rank owning the block that contains (x, y); positions outside the grid fall in edge blocks.
  [[nodiscard]] int owner(double x, double y) const { return owner_[block_of(x, y)]; }

  /// Migrates, re-partitions if needed, rebuilds the ghost layer and the engine's pair table.
  /// \pre every rank calls it at the same step. \post ghosts are current; engine.rebuild() done.
  void rebuild(Engine& e);

  /// Refreshes the ghosts' kinematics from their owners. \pre rebuild() was called since the
  /// last change of ownership; collective.
  void update_ghosts(Engine& e);

  [[nodiscard]] std::int64_t repartitions() const { return repartitions_; }
  [[nodiscard]] std::int64_t blocks() const { return static_cast<std::int64_t>(owner_.size()); }
  /// max/mean of owned particles over ranks at the last rebuild.
  [[nodiscard]] double last_imbalance() const { return imbalance_; }

 private:
  [[nodiscard]] std::size_t block_of(double x, double y) const;
  void lay_grid(double xmin, double xmax, double ymin, double ymax);
  void partition(const std::vector<std::int64_t>& vwgt, const std::vector<std::int64_t>& ewgt);
  /// \param box specimen bounding box {xmin, ymin, xmax, ymax}, m
  void repartition_now(const Engine& e, const double* box);
  /// True if the specimen has spilled out of the grid or shrunk well inside it.
  [[nodiscard]] bool grid_misfit(const double* box) const;
  void migrate(Engine& e);
  void build_ghosts(Engine& e);
  void prune_bonds(Engine& e);

  const Comm& comm_;
  DomainOptions opt_;
  double halo_ = 0.0;
  double x0_ = 0, y0_ = 0, bs_ = 1;
  std::int64_t nbx_ = 1, nby_ = 1;
  std::vector<int> owner_ = {0};  // block -> rank
  double gx1_ = 0, gy1_ = 0;      // grid extent (x0_ + nbx_ bs_, ...)
  // Ghost plan.
  std::vector<std::vector<Index>> send_;  // per rank: owned indices to copy there
  std::vector<int> send_count_, recv_count_;
  std::vector<GhostKinematics> out_buf_, in_buf_;
  std::int64_t repartitions_ = 0;
  double imbalance_ = 1.0;
  std::int64_t total_ = -1;
};

}  // namespace bdem
