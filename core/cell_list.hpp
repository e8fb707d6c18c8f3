#pragma once
/// \file cell_list.hpp
/// Linked-cell search for polydisperse disks.
///
/// Square cells of side h >= 2 r_max + skin hold particle indices in a compressed (CSR)
/// layout; each pair is visited once through a half stencil (own cell and four neighbours).
#include <cstdint>
#include <vector>

#include "core/particle_store.hpp"

namespace bdem {

/// A candidate pair: local indices, `i` holding the smaller global id.
struct CandidatePair {
  PairKey key;
  Index i;
  Index j;
};

class CellList {
 public:
  /// Finds every pair (a, b) of particles with |x_a - x_b| < r_a + r_b + skin where at least
  /// one of a and b is owned (ghost-ghost pairs are left to their owners). The result is
  /// sorted by PairKey.
  /// \param skin extra range, m (>= 0)
  void find_pairs(const ParticleStore& p, double skin, std::vector<CandidatePair>& out);

  [[nodiscard]] double cell_size() const { return h_; }
  [[nodiscard]] std::int64_t cells() const { return nx_ * ny_; }

 private:
  double h_ = 0.0;
  std::int64_t nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> start_;  // CSR offsets, size cells+1
  std::vector<Index> items_;          // particle indices grouped by cell
  std::vector<std::uint32_t> cell_of_;
};

}  // namespace bdem
