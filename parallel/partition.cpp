#include "parallel/partition.hpp"

#include <metis.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace bdem {

std::size_t Partition::block_of(double x, double y) const {
  auto bx = static_cast<std::int64_t>(std::floor((x - x0_) / bs_));
  auto by = static_cast<std::int64_t>(std::floor((y - y0_) / bs_));
  bx = std::clamp<std::int64_t>(bx, 0, nbx_ - 1);
  by = std::clamp<std::int64_t>(by, 0, nby_ - 1);
  return static_cast<std::size_t>(by * nbx_ + bx);
}

void Partition::lay(double xmin, double xmax, double ymin, double ymax, double halo, double target_blocks) {
  const double w = std::max(xmax - xmin, halo), h = std::max(ymax - ymin, halo);
  bs_ = std::max(halo, std::sqrt(w * h / target_blocks));
  nbx_ = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(w / bs_)));
  nby_ = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(h / bs_)));
  x0_ = xmin - 0.5 * (static_cast<double>(nbx_) * bs_ - w);
  y0_ = ymin - 0.5 * (static_cast<double>(nby_) * bs_ - h);
  gx1_ = x0_ + static_cast<double>(nbx_) * bs_;
  gy1_ = y0_ + static_cast<double>(nby_) * bs_;
  owner_.assign(static_cast<std::size_t>(nbx_ * nby_), 0);
}

void Partition::assign(const BlockWeights& w, const Comm& comm) {
  const std::size_t nb = owner_.size();
  const int P = comm.size();
  if (P == 1) {
    std::fill(owner_.begin(), owner_.end(), 0);
    return;
  }
  std::vector<int> part(nb, 0);
  if (comm.root()) {
    // CSR graph of the 8-neighbour block adjacency; edge weight 1 + pairs crossing it.
    std::vector<idx_t> xadj(nb + 1, 0), adjncy, adjwgt, vwgt(nb);
    adjncy.reserve(nb * 8);
    adjwgt.reserve(nb * 8);
    for (std::int64_t by = 0; by < nby_; ++by)
      for (std::int64_t bx = 0; bx < nbx_; ++bx) {
        const auto b = static_cast<std::size_t>(by * nbx_ + bx);
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            if (!dx && !dy) continue;
            const std::int64_t ox = bx + dx, oy = by + dy;
            if (!in_grid(ox, oy)) continue;
            const auto o = static_cast<std::size_t>(oy * nbx_ + ox);
            // The crossing count is stored at the block from which the neighbour is "forward".
            std::int64_t c = 0;
            for (int f = 0; f < 4; ++f) {
              if (dx == kForward[f][0] && dy == kForward[f][1]) c = w.crossing[b * 4 + static_cast<std::size_t>(f)];
              if (-dx == kForward[f][0] && -dy == kForward[f][1]) c = w.crossing[o * 4 + static_cast<std::size_t>(f)];
            }
            adjncy.push_back(static_cast<idx_t>(o));
            adjwgt.push_back(static_cast<idx_t>(std::min<std::int64_t>(1 + c, 1 << 20)));
          }
        xadj[b + 1] = static_cast<idx_t>(adjncy.size());
        vwgt[b] = static_cast<idx_t>(std::min<std::int64_t>(w.disks[b], std::numeric_limits<idx_t>::max() / 64));
      }
    idx_t nv = static_cast<idx_t>(nb), ncon = 1, nparts = P, objval = 0;
    idx_t options[METIS_NOPTIONS];
    METIS_SetDefaultOptions(options);
    options[METIS_OPTION_SEED] = 1;
    options[METIS_OPTION_UFACTOR] = 20;  // 2 % imbalance
    std::vector<idx_t> mpart(nb, 0);
    int rc = METIS_ERROR;
    if (static_cast<std::size_t>(P) < nb)
      rc = METIS_PartGraphKway(&nv, &ncon, xadj.data(), adjncy.data(), vwgt.data(), nullptr, adjwgt.data(), &nparts,
                               nullptr, nullptr, options, &objval, mpart.data());
    if (rc == METIS_OK) {
      for (std::size_t b = 0; b < nb; ++b) part[b] = static_cast<int>(mpart[b]);
    } else {
      // Fallback (fewer blocks than ranks, or METIS failure): strips of equal weight.
      std::int64_t total = 0;
      for (auto v : w.disks) total += v;
      std::int64_t acc = 0;
      for (std::size_t b = 0; b < nb; ++b) {
        part[b] = static_cast<int>(std::min<std::int64_t>(P - 1, total > 0 ? acc * P / total : 0));
        acc += w.disks[b];
      }
    }
  }
  comm.broadcast(part);
  owner_ = std::move(part);
}

BlockWeights Partition::empty_weights() const {
  return {std::vector<std::int64_t>(owner_.size(), 0), std::vector<std::int64_t>(owner_.size() * 4, 0)};
}

BlockWeights Partition::weights(const Engine& e, const Comm& comm) const {
  const auto& p = e.particles;
  const std::size_t n = p.n_owned();
  BlockWeights w = empty_weights();
  std::vector<std::uint32_t> blk(p.size());  // block counts are far below 2^32
  for (std::size_t k = 0; k < p.size(); ++k) blk[k] = static_cast<std::uint32_t>(block_of(p.x[k], p.y[k]));
  for (std::size_t k = 0; k < n; ++k) ++w.disks[blk[k]];
  const auto& c = e.contacts;
  for (std::size_t r = 0; r < c.size(); ++r) {
    if (c.i[r] >= n) continue;  // counted by the owner of the lower id
    if (c.fn[r] == 0.0 && c.fs[r] == 0.0 && !(c.flags[r] & ContactStore::kBonded)) continue;
    const std::size_t a = blk[c.i[r]], b = blk[c.j[r]];
    if (a == b) continue;
    const auto ax = static_cast<std::int64_t>(a) % nbx_, ay = static_cast<std::int64_t>(a) / nbx_;
    const auto bx = static_cast<std::int64_t>(b) % nbx_, by = static_cast<std::int64_t>(b) / nbx_;
    for (int f = 0; f < 4; ++f) {
      if (bx - ax == kForward[f][0] && by - ay == kForward[f][1]) ++w.crossing[a * 4 + static_cast<std::size_t>(f)];
      if (ax - bx == kForward[f][0] && ay - by == kForward[f][1]) ++w.crossing[b * 4 + static_cast<std::size_t>(f)];
    }
  }
  comm.sum(w.disks.data(), static_cast<int>(w.disks.size()));
  comm.sum(w.crossing.data(), static_cast<int>(w.crossing.size()));
  return w;
}

double Partition::distance2(double x, double y, std::int64_t bx, std::int64_t by) const {
  constexpr double inf = std::numeric_limits<double>::infinity();
  const double rx0 = bx == 0 ? -inf : x0_ + static_cast<double>(bx) * bs_;
  const double ry0 = by == 0 ? -inf : y0_ + static_cast<double>(by) * bs_;
  const double rx1 = bx == nbx_ - 1 ? inf : x0_ + static_cast<double>(bx + 1) * bs_;
  const double ry1 = by == nby_ - 1 ? inf : y0_ + static_cast<double>(by + 1) * bs_;
  const double ddx = std::max({rx0 - x, 0.0, x - rx1});
  const double ddy = std::max({ry0 - y, 0.0, y - ry1});
  return ddx * ddx + ddy * ddy;
}

bool Partition::misfit(const double* box, double halo) const {
  const double grid_area = (gx1_ - x0_) * (gy1_ - y0_);
  const double box_area = std::max(box[2] - box[0], halo) * std::max(box[3] - box[1], halo);
  const bool outside = box[0] < x0_ - bs_ || box[1] < y0_ - bs_ || box[2] > gx1_ + bs_ || box[3] > gy1_ + bs_;
  return outside || grid_area > 1.5 * box_area;
}

}  // namespace bdem
