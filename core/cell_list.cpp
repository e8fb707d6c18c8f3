#include "core/cell_list.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <string>

namespace bdem {

void CellList::build(const ParticleStore& p, double skin, std::vector<std::uint32_t>& scratch) {
  const std::size_t n = p.size();
  double xmin = p.x[0], xmax = p.x[0], ymin = p.y[0], ymax = p.y[0], rmax = 0.0;
  for (std::size_t a = 0; a < n; ++a) {
    xmin = std::min(xmin, p.x[a]);
    xmax = std::max(xmax, p.x[a]);
    ymin = std::min(ymin, p.y[a]);
    ymax = std::max(ymax, p.y[a]);
    rmax = std::max(rmax, p.r[a]);
  }
  h_ = 2.0 * rmax + skin;
  // Cap the grid at ~4 cells per particle so a few far-flung disks cannot exhaust memory.
  const double cap = 4.0 * static_cast<double>(n) + 16.0;
  while (((xmax - xmin) / h_ + 1.0) * ((ymax - ymin) / h_ + 1.0) > cap) h_ *= 1.5;
  x0_ = xmin;
  y0_ = ymin;
  nx_ = static_cast<std::int64_t>((xmax - xmin) / h_) + 1;
  ny_ = static_cast<std::int64_t>((ymax - ymin) / h_) + 1;
  const std::size_t nc = static_cast<std::size_t>(nx_ * ny_);

  scratch.resize(2 * n + nc + 1);
  Index* const by_id = scratch.data();
  Index* const items = by_id + n;
  std::uint32_t* const start = items + n;
  std::fill(start, start + nc + 1, 0u);
  auto cell_of = [&](std::size_t a) { return static_cast<std::size_t>(cell_y(p.y[a]) * nx_ + cell_x(p.x[a])); };
  for (std::size_t a = 0; a < n; ++a) ++start[cell_of(a) + 1];
  for (std::size_t c = 0; c < nc; ++c) start[c + 1] += start[c];
  // Filled from the back, so that start[c + 1] ends at the first entry of cell c; then shifted.
  for (std::size_t a = n; a-- > 0;) items[--start[cell_of(a) + 1]] = static_cast<Index>(a);
  for (std::size_t c = 0; c < nc; ++c) start[c] = start[c + 1];
  start[nc] = static_cast<std::uint32_t>(n);

  // Particles by increasing id. Storage order is mostly id order already (owned disks in scene
  // order, migrants and ghosts appended): sort what follows the longest sorted prefix and merge.
  std::iota(by_id, by_id + n, Index{0});
  const auto less = [&](Index a, Index b) { return p.id[a] < p.id[b]; };
  const auto sorted = static_cast<std::size_t>(std::is_sorted_until(p.id.begin(), p.id.end()) - p.id.begin());
  if (sorted < n) {
    std::sort(by_id + sorted, by_id + n, less);
    std::inplace_merge(by_id, by_id + sorted, by_id + n, less);
  }
  for (std::size_t a = 1; a < n; ++a)
    if (p.id[by_id[a]] == p.id[by_id[a - 1]])
      throw std::runtime_error("two particles with the same global id " + std::to_string(p.id[by_id[a]]));
}

}  // namespace bdem
