#include "parallel/domain.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "parallel/migration.hpp"

namespace bdem {

void Domain::initial_partition(const std::vector<double>& x, const std::vector<double>& y, double halo,
                               std::size_t n_counted) {
  halo_ = halo;
  if (x.empty()) throw std::invalid_argument("Domain: no particles");
  const auto [xmin, xmax] = std::minmax_element(x.begin(), x.end());
  const auto [ymin, ymax] = std::minmax_element(y.begin(), y.end());
  part_.lay(*xmin, *xmax, *ymin, *ymax, halo_, target_blocks());
  if (comm_.size() == 1) return;
  BlockWeights w = part_.empty_weights();
  for (std::size_t k = 0; k < std::min(n_counted, x.size()); ++k) ++w.disks[part_.block_of(x[k], y[k])];
  part_.assign(w, comm_);  // the initial partition is not a re-partition
}

void Domain::rebuild(Engine& e) {
  if (comm_.size() == 1) {
    e.rebuild();
    return;
  }
  // One reduction for the imbalance and the specimen's bounding box: the maxima of n, -xmin,
  // -ymin, xmax and ymax.
  const auto& p = e.particles;
  const std::size_t n = p.n_owned();
  constexpr double inf = std::numeric_limits<double>::infinity();
  double v[5] = {static_cast<double>(n), inf, inf, -inf, -inf};  // n, xmin, ymin, xmax, ymax
  for (std::size_t k = 0; k < n; ++k) {
    v[1] = std::min(v[1], p.x[k]);
    v[2] = std::min(v[2], p.y[k]);
    v[3] = std::max(v[3], p.x[k]);
    v[4] = std::max(v[4], p.y[k]);
  }
  // Wall anchors widen the box (the same on every rank), so that a box of walls is covered.
  for (const auto& w : e.walls) {
    v[1] = std::min(v[1], w.px);
    v[2] = std::min(v[2], w.py);
    v[3] = std::max(v[3], w.px);
    v[4] = std::max(v[4], w.py);
  }
  v[1] = -v[1];
  v[2] = -v[2];
  comm_.max(v, 5);
  if (total_ < 0) {
    std::int64_t t = static_cast<std::int64_t>(n);
    comm_.sum(&t, 1);
    total_ = t;  // disks are never created or deleted during a run
  }
  imbalance_ = total_ > 0 ? v[0] * comm_.size() / static_cast<double>(total_) : 1.0;
  const double box[4] = {-v[1], -v[2], v[3], v[4]};
  if (opt_.repartition && (imbalance_ > opt_.imbalance || part_.misfit(box, halo_))) {
    if (part_.misfit(box, halo_)) part_.lay(box[0], box[2], box[1], box[3], halo_, target_blocks());
    part_.assign(part_.weights(e, comm_), comm_);
    ++repartitions_;
  }
  migrate(e, part_, comm_);  // drops the ghosts; the pair table is history until e.rebuild()
  prune_bonds(e);
  ghosts_.build(e, part_, halo_, comm_);
  e.rebuild();
}

}  // namespace bdem
