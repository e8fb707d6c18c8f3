#include "core/cell_list.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

namespace bdem {

void CellList::build(const ParticleStore& p, double skin) {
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

  start_.assign(nc + 1, 0);
  for (std::size_t a = 0; a < n; ++a) ++start_[static_cast<std::size_t>(cell_y(p.y[a]) * nx_ + cell_x(p.x[a])) + 1];
  for (std::size_t c = 0; c < nc; ++c) start_[c + 1] += start_[c];
  // Filled from the back, so that start_[c] ends at the first entry of cell c.
  items_.resize(n);
  for (std::size_t a = n; a-- > 0;)
    items_[--start_[static_cast<std::size_t>(cell_y(p.y[a]) * nx_ + cell_x(p.x[a])) + 1]] = static_cast<Index>(a);
  // start_[c + 1] now holds the first entry of cell c: shift back by one.
  for (std::size_t c = 0; c < nc; ++c) start_[c] = start_[c + 1];
  start_[nc] = static_cast<std::uint32_t>(n);

  // Particles by increasing id; the owned ones usually are already, so only ghosts need sorting.
  by_id_.resize(n);
  std::iota(by_id_.begin(), by_id_.end(), Index{0});
  if (!std::is_sorted(p.id.begin(), p.id.end())) {
    std::vector<std::pair<Gid, Index>> order(n);
    for (std::size_t a = 0; a < n; ++a) order[a] = {p.id[a], static_cast<Index>(a)};
    std::sort(order.begin(), order.end());
    for (std::size_t a = 0; a < n; ++a) by_id_[a] = order[a].second;
  }
  for (std::size_t a = 1; a < n; ++a)
    if (p.id[by_id_[a]] == p.id[by_id_[a - 1]])
      throw std::runtime_error("two particles with the same global id " + std::to_string(p.id[by_id_[a]]));
}

}  // namespace bdem
