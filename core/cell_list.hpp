#pragma once
/// \file cell_list.hpp
/// Linked-cell search for polydisperse disks.
///
/// Square cells of side h >= 2 r_max + skin hold particle indices in a compressed (CSR)
/// layout. Pairs come out already in PairKey order: particles are visited in increasing global
/// id, and each one's partners of larger id (in its own and the eight neighbouring cells) in
/// increasing id, so that no list of pairs has to be stored or sorted.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/particle_store.hpp"

namespace bdem {

class CellList {
 public:
  /// Calls emit(a, b) once for every pair of particles a, b with |x_a - x_b| < r_a + r_b + skin
  /// of which at least one is owned (ghost-ghost pairs are left to their owners), oriented so
  /// that id[a] < id[b], in increasing (id[a], id[b]): PairKey order.
  /// \param skin extra range, m (>= 0)
  /// \param scratch storage for the cells and the id order (about 2.6 entries per particle); its
  ///        contents are overwritten, its capacity reused
  /// \throws std::runtime_error if two particles share a global id
  template <class Emit>
  void for_each_pair(const ParticleStore& p, double skin, std::vector<std::uint32_t>& scratch, Emit&& emit);

 private:
  /// Lays the grid over the particles and fills `scratch` with the particles in increasing id
  /// (n entries), the particles grouped by cell (n entries) and the CSR offsets of the cells.
  void build(const ParticleStore& p, double skin, std::vector<std::uint32_t>& scratch);
  [[nodiscard]] std::int64_t cell_x(double x) const {
    return std::min<std::int64_t>(static_cast<std::int64_t>((x - x0_) / h_), nx_ - 1);
  }
  [[nodiscard]] std::int64_t cell_y(double y) const {
    return std::min<std::int64_t>(static_cast<std::int64_t>((y - y0_) / h_), ny_ - 1);
  }

  double h_ = 0.0, x0_ = 0.0, y0_ = 0.0;
  std::int64_t nx_ = 0, ny_ = 0;
};

template <class Emit>
void CellList::for_each_pair(const ParticleStore& p, double skin, std::vector<std::uint32_t>& scratch, Emit&& emit) {
  const std::size_t n = p.size();
  if (n < 2) return;
  build(p, skin, scratch);
  const Index* const by_id = scratch.data();
  const Index* const items = by_id + n;
  const std::uint32_t* const start = items + n;
  const std::size_t n_owned = p.n_owned();
  std::vector<Index> near(64);
  for (std::size_t q = 0; q < n; ++q) {
    const Index a = by_id[q];
    const Gid ida = p.id[a];
    const double xa = p.x[a], ya = p.y[a], ra = p.r[a];
    const bool a_owned = a < n_owned;
    const std::int64_t cx = cell_x(xa), cy = cell_y(ya);
    const std::int64_t x_lo = std::max<std::int64_t>(cx - 1, 0), x_hi = std::min(cx + 1, nx_ - 1);
    const std::int64_t y_lo = std::max<std::int64_t>(cy - 1, 0), y_hi = std::min(cy + 1, ny_ - 1);
    std::size_t room = 0;
    for (std::int64_t oy = y_lo; oy <= y_hi; ++oy)
      room += start[static_cast<std::size_t>(oy * nx_ + x_hi) + 1] - start[static_cast<std::size_t>(oy * nx_ + x_lo)];
    if (near.size() < room) near.resize(2 * room);
    // Every candidate is written and kept by advancing the count or not: whether a neighbour
    // has the larger id, and whether it is in range, are unpredictable, and branches on them
    // mispredicted about half the time.
    std::size_t found = 0;
    for (std::int64_t oy = y_lo; oy <= y_hi; ++oy) {
      // The cells of a row are consecutive in the grid, so their members are too.
      const std::uint32_t t0 = start[static_cast<std::size_t>(oy * nx_ + x_lo)];
      const std::uint32_t t1 = start[static_cast<std::size_t>(oy * nx_ + x_hi) + 1];
      for (std::uint32_t t = t0; t < t1; ++t) {
        const Index b = items[t];
        // The same expressions whichever of the two is a: |dx| and r_a + r_b are exact either way.
        const double dx = p.x[b] - xa, dy = p.y[b] - ya;
        const double reach = ra + p.r[b] + skin;
        const bool keep = (p.id[b] > ida) & (a_owned | (b < n_owned)) & (dx * dx + dy * dy < reach * reach);
        near[found] = b;
        found += keep ? 1 : 0;
      }
    }
    // Insertion sort by id: a disk has a handful of partners.
    for (std::size_t s = 1; s < found; ++s) {
      const Index b = near[s];
      std::size_t t = s;
      for (; t > 0 && p.id[near[t - 1]] > p.id[b]; --t) near[t] = near[t - 1];
      near[t] = b;
    }
    for (std::size_t s = 0; s < found; ++s) emit(a, near[s]);
  }
}

}  // namespace bdem
