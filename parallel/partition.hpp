#pragma once
/// \file partition.hpp
/// The block grid of a decomposed run and the rank that owns each block.
///
/// The region of the specimen is cut into square blocks at least one interaction range h wide;
/// rank 0 partitions the graph of the blocks (8-neighbour adjacency) with METIS and every rank
/// receives the block-to-rank map. A position outside the grid belongs to the nearest edge block.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/engine.hpp"
#include "parallel/comm.hpp"

namespace bdem {

/// Block neighbours in the "forward" half, as (dx, dy): E, NE, N, NW (each unordered block pair
/// once). A count per forward neighbour is stored at the block it is forward of.
inline constexpr int kForward[4][2] = {{1, 0}, {1, 1}, {0, 1}, {-1, 1}};

/// What a partition balances: disks per block, and pairs crossing between a block and each of
/// its forward neighbours (block b's count for kForward[f] at b * 4 + f).
struct BlockWeights {
  std::vector<std::int64_t> disks;
  std::vector<std::int64_t> crossing;
};

class Partition {
 public:
  /// Lays a grid of about `target_blocks` square blocks, each at least `halo` wide, centred
  /// over [xmin, xmax] x [ymin, ymax] (m); every block goes to rank 0.
  void lay(double xmin, double xmax, double ymin, double ymax, double halo, double target_blocks);

  /// Assigns the blocks to ranks from their weights: METIS k-way on rank 0 (edge weight 1 +
  /// crossing pairs), or strips of equal weight where METIS cannot (fewer blocks than ranks).
  /// \pre collective; `w` the same on every rank. \post every rank holds the same map.
  void assign(const BlockWeights& w, const Comm& comm);

  /// The weights of the grid's blocks: the owned disks, and the pairs with a force or a bond
  /// that cross between blocks, counted by the owner of the lower id and summed over ranks.
  /// \pre collective.
  [[nodiscard]] BlockWeights weights(const Engine& e, const Comm& comm) const;

  /// Zero weights, one per block.
  [[nodiscard]] BlockWeights empty_weights() const;

  [[nodiscard]] std::size_t block_of(double x, double y) const;
  /// Rank owning the block that contains (x, y), m.
  [[nodiscard]] int owner(double x, double y) const { return owner_[block_of(x, y)]; }
  /// Rank owning block (bx, by). \pre the block is in the grid.
  [[nodiscard]] int owner_of(std::int64_t bx, std::int64_t by) const {
    return owner_[static_cast<std::size_t>(by * nbx_ + bx)];
  }
  [[nodiscard]] bool in_grid(std::int64_t bx, std::int64_t by) const {
    return bx >= 0 && by >= 0 && bx < nbx_ && by < nby_;
  }
  /// Squared distance (m^2) from (x, y) to block (bx, by); edge blocks reach to infinity, since
  /// positions outside the grid belong to them.
  [[nodiscard]] double distance2(double x, double y, std::int64_t bx, std::int64_t by) const;

  /// True if a specimen with bounding box {xmin, ymin, xmax, ymax} (m) has spilled out of the
  /// grid by more than a block, or shrunk to under two thirds of its area.
  [[nodiscard]] bool misfit(const double* box, double halo) const;

  [[nodiscard]] std::int64_t nbx() const { return nbx_; }
  [[nodiscard]] std::int64_t nby() const { return nby_; }
  [[nodiscard]] std::size_t blocks() const { return owner_.size(); }

 private:
  double x0_ = 0, y0_ = 0, bs_ = 1;  // origin and block side, m
  std::int64_t nbx_ = 1, nby_ = 1;
  double gx1_ = 0, gy1_ = 0;      // grid extent (x0_ + nbx_ bs_, ...), m
  std::vector<int> owner_ = {0};  // block -> rank
};

}  // namespace bdem
