#include "core/cell_list.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace bdem {

void CellList::find_pairs(const ParticleStore& p, double skin, std::vector<CandidatePair>& out) {
  out.clear();
  const std::size_t n = p.size();
  if (n < 2) return;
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
  nx_ = static_cast<std::int64_t>((xmax - xmin) / h_) + 1;
  ny_ = static_cast<std::int64_t>((ymax - ymin) / h_) + 1;
  const std::size_t nc = static_cast<std::size_t>(nx_ * ny_);

  start_.assign(nc + 1, 0);
  cell_of_.resize(n);
  for (std::size_t a = 0; a < n; ++a) {
    const auto cx = std::min<std::int64_t>(static_cast<std::int64_t>((p.x[a] - xmin) / h_), nx_ - 1);
    const auto cy = std::min<std::int64_t>(static_cast<std::int64_t>((p.y[a] - ymin) / h_), ny_ - 1);
    cell_of_[a] = static_cast<std::uint32_t>(cy * nx_ + cx);
    ++start_[cell_of_[a] + 1];
  }
  for (std::size_t c = 0; c < nc; ++c) start_[c + 1] += start_[c];
  items_.resize(n);
  {
    std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t a = 0; a < n; ++a) items_[fill[cell_of_[a]]++] = static_cast<Index>(a);
  }

  const std::size_t n_owned = p.n_owned();
  auto consider = [&](Index a, Index b) {
    if (a >= n_owned && b >= n_owned) return;
    const double dx = p.x[b] - p.x[a];
    const double dy = p.y[b] - p.y[a];
    const double reach = p.r[a] + p.r[b] + skin;
    if (dx * dx + dy * dy >= reach * reach) return;
    if (p.id[a] < p.id[b])
      out.push_back({PairKey{p.id[a], p.id[b]}, a, b});
    else
      out.push_back({PairKey{p.id[b], p.id[a]}, b, a});
  };
  // Half stencil: (0,0) within the cell, then (+1,0), (-1,+1), (0,+1), (+1,+1).
  static constexpr int kStencil[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
  for (std::int64_t cy = 0; cy < ny_; ++cy) {
    for (std::int64_t cx = 0; cx < nx_; ++cx) {
      const std::size_t c = static_cast<std::size_t>(cy * nx_ + cx);
      const std::uint32_t b0 = start_[c], b1 = start_[c + 1];
      for (std::uint32_t s = b0; s < b1; ++s)
        for (std::uint32_t t = s + 1; t < b1; ++t) consider(items_[s], items_[t]);
      for (const auto& d : kStencil) {
        const std::int64_t ox = cx + d[0], oy = cy + d[1];
        if (ox < 0 || ox >= nx_ || oy >= ny_) continue;
        const std::size_t o = static_cast<std::size_t>(oy * nx_ + ox);
        for (std::uint32_t s = b0; s < b1; ++s)
          for (std::uint32_t t = start_[o]; t < start_[o + 1]; ++t) consider(items_[s], items_[t]);
      }
    }
  }
  std::sort(out.begin(), out.end(), [](const CandidatePair& u, const CandidatePair& v) { return u.key < v.key; });
  for (std::size_t k = 1; k < out.size(); ++k)
    if (out[k].key == out[k - 1].key)
      throw std::runtime_error("two particles with the same global id " + std::to_string(out[k].key.lo));
}

}  // namespace bdem
