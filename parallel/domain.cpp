#include "parallel/domain.hpp"

#include <metis.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace bdem {

namespace {
// Block neighbours in the "forward" half: E, NE, N, NW (each unordered block pair once).
constexpr int kFwd[4][2] = {{1, 0}, {1, 1}, {0, 1}, {-1, 1}};
}  // namespace

std::size_t Domain::block_of(double x, double y) const {
  auto bx = static_cast<std::int64_t>(std::floor((x - x0_) / bs_));
  auto by = static_cast<std::int64_t>(std::floor((y - y0_) / bs_));
  bx = std::clamp<std::int64_t>(bx, 0, nbx_ - 1);
  by = std::clamp<std::int64_t>(by, 0, nby_ - 1);
  return static_cast<std::size_t>(by * nbx_ + bx);
}

void Domain::lay_grid(double xmin, double xmax, double ymin, double ymax) {
  const double w = std::max(xmax - xmin, halo_), h = std::max(ymax - ymin, halo_);
  const double target = static_cast<double>(opt_.blocks_per_rank) * comm_.size();
  bs_ = std::max(halo_, std::sqrt(w * h / target));
  nbx_ = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(w / bs_)));
  nby_ = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(h / bs_)));
  x0_ = xmin - 0.5 * (static_cast<double>(nbx_) * bs_ - w);
  y0_ = ymin - 0.5 * (static_cast<double>(nby_) * bs_ - h);
  gx1_ = x0_ + static_cast<double>(nbx_) * bs_;
  gy1_ = y0_ + static_cast<double>(nby_) * bs_;
  owner_.assign(static_cast<std::size_t>(nbx_ * nby_), 0);
}

void Domain::partition(const std::vector<std::int64_t>& vwgt_in, const std::vector<std::int64_t>& ewgt) {
  const std::size_t nb = owner_.size();
  const int P = comm_.size();
  if (P == 1) {
    std::fill(owner_.begin(), owner_.end(), 0);
    return;
  }
  std::vector<int> part(nb, 0);
  if (comm_.root()) {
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
            if (ox < 0 || oy < 0 || ox >= nbx_ || oy >= nby_) continue;
            const auto o = static_cast<std::size_t>(oy * nbx_ + ox);
            // The crossing count is stored at the block from which the neighbour is "forward".
            std::int64_t w = 0;
            for (int f = 0; f < 4; ++f) {
              if (dx == kFwd[f][0] && dy == kFwd[f][1]) w = ewgt[b * 4 + static_cast<std::size_t>(f)];
              if (-dx == kFwd[f][0] && -dy == kFwd[f][1]) w = ewgt[o * 4 + static_cast<std::size_t>(f)];
            }
            adjncy.push_back(static_cast<idx_t>(o));
            adjwgt.push_back(static_cast<idx_t>(std::min<std::int64_t>(1 + w, 1 << 20)));
          }
        xadj[b + 1] = static_cast<idx_t>(adjncy.size());
        vwgt[b] = static_cast<idx_t>(std::min<std::int64_t>(vwgt_in[b], std::numeric_limits<idx_t>::max() / 64));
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
      for (auto v : vwgt_in) total += v;
      std::int64_t acc = 0;
      for (std::size_t b = 0; b < nb; ++b) {
        part[b] = static_cast<int>(std::min<std::int64_t>(P - 1, total > 0 ? acc * P / total : 0));
        acc += vwgt_in[b];
      }
    }
  }
  comm_.broadcast(part);
  owner_ = std::move(part);
  ++repartitions_;
}

void Domain::initial_partition(const std::vector<double>& x, const std::vector<double>& y, double halo,
                               std::size_t n_counted) {
  halo_ = halo;
  if (x.empty()) throw std::invalid_argument("Domain: no particles");
  const auto [xmin, xmax] = std::minmax_element(x.begin(), x.end());
  const auto [ymin, ymax] = std::minmax_element(y.begin(), y.end());
  lay_grid(*xmin, *xmax, *ymin, *ymax);
  if (comm_.size() == 1) return;
  std::vector<std::int64_t> vwgt(owner_.size(), 0), ewgt(owner_.size() * 4, 0);
  for (std::size_t k = 0; k < std::min(n_counted, x.size()); ++k) ++vwgt[block_of(x[k], y[k])];
  partition(vwgt, ewgt);
  repartitions_ = 0;  // the initial partition is not a re-partition
}

void Domain::repartition_now(const Engine& e, const double* box) {
  const auto& p = e.particles;
  const std::size_t n = p.n_owned();
  if (grid_misfit(box)) lay_grid(box[0], box[2], box[1], box[3]);

  std::vector<std::int64_t> vwgt(owner_.size(), 0), ewgt(owner_.size() * 4, 0);
  std::vector<std::uint32_t> blk(p.size());  // block counts are far below 2^32
  for (std::size_t k = 0; k < p.size(); ++k) blk[k] = static_cast<std::uint32_t>(block_of(p.x[k], p.y[k]));
  for (std::size_t k = 0; k < n; ++k) ++vwgt[blk[k]];
  const auto& c = e.contacts;
  for (std::size_t r = 0; r < c.size(); ++r) {
    if (c.i[r] >= n) continue;  // counted by the owner of the lower id
    if (c.fn[r] == 0.0 && c.fs[r] == 0.0 && !(c.flags[r] & ContactStore::kBonded)) continue;
    const std::size_t a = blk[c.i[r]], b = blk[c.j[r]];
    if (a == b) continue;
    const auto ax = static_cast<std::int64_t>(a) % nbx_, ay = static_cast<std::int64_t>(a) / nbx_;
    const auto bx = static_cast<std::int64_t>(b) % nbx_, by = static_cast<std::int64_t>(b) / nbx_;
    for (int f = 0; f < 4; ++f) {
      if (bx - ax == kFwd[f][0] && by - ay == kFwd[f][1]) ++ewgt[a * 4 + static_cast<std::size_t>(f)];
      if (ax - bx == kFwd[f][0] && ay - by == kFwd[f][1]) ++ewgt[b * 4 + static_cast<std::size_t>(f)];
    }
  }
  comm_.sum(vwgt.data(), static_cast<int>(vwgt.size()));
  comm_.sum(ewgt.data(), static_cast<int>(ewgt.size()));
  partition(vwgt, ewgt);
}

void Domain::migrate(Engine& e) {
  auto& p = e.particles;
  const int me = comm_.rank(), P = comm_.size();
  const std::size_t n = p.n_owned();
  std::vector<std::vector<ParticleRecord>> send_p(P);
  std::vector<std::vector<ContactStore::HistoryRow>> send_c(P);
  std::vector<std::vector<BondEntry>> send_b(P);
  std::vector<std::uint8_t> keep(n, 1);
  std::unordered_map<Gid, int> leaving;
  auto& c = e.contacts;
  const bool adj_valid = c.adj_start.size() == n + 1;
  for (std::size_t k = 0; k < n; ++k) {
    const int d = owner(p.x[k], p.y[k]);
    if (d == me) continue;
    keep[k] = 0;
    send_p[d].push_back(p.record(k));
    leaving[p.id[k]] = d;
    // The rows with history (a row without any starts afresh wherever it is rebuilt).
    if (adj_valid)
      for (std::uint32_t a = c.adj_start[k]; a < c.adj_start[k + 1]; ++a) {
        const std::uint32_t row = c.adj[a] >> 1;
        if (c.flags[row] != 0 || c.us[row] != 0.0 || std::signbit(c.us[row]))
          send_c[d].push_back({c.key(p, row), c.us[row], c.flags[row]});
      }
  }
  // The table becomes its history while its local indices (ghosts included) are still valid.
  c.to_history(p);
  p.drop_ghosts();
  if (!leaving.empty() && e.bonds.size() > 0)
    for (std::size_t b = 0; b < e.bonds.size(); ++b) {
      const auto& key = e.bonds.key[b];
      auto lo = leaving.find(key.lo), hi = leaving.find(key.hi);
      if (lo != leaving.end()) send_b[lo->second].push_back({key, e.bonds.state[b]});
      if (hi != leaving.end() && (lo == leaving.end() || hi->second != lo->second))
        send_b[hi->second].push_back({key, e.bonds.state[b]});
    }
  auto got_p = comm_.alltoallv(send_p);
  auto got_c = comm_.alltoallv(send_c);
  auto got_b = comm_.alltoallv(send_b);
  if (!leaving.empty()) p.compact_owned(keep);
  for (const auto& q : got_p) p.add_owned(q);
  e.contacts.import_history(std::move(got_c));
  if (!got_b.empty()) {
    std::vector<PairKey> keys;
    std::vector<BreakMode> states;
    for (const auto& b : got_b) {
      keys.push_back(b.key);
      states.push_back(b.state);
    }
    e.bonds.import(keys, states);
  }
}

void Domain::build_ghosts(Engine& e) {
  auto& p = e.particles;
  const int me = comm_.rank(), P = comm_.size();
  const std::size_t n = p.n_owned();
  send_.assign(P, {});
  std::vector<std::vector<ParticleRecord>> out(P);
  int ranks[9];
  for (std::size_t k = 0; k < n; ++k) {
    const double x = p.x[k], y = p.y[k];
    const auto b = static_cast<std::int64_t>(block_of(x, y));
    const std::int64_t bx = b % nbx_, by = b / nbx_;
    int nr = 0;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const std::int64_t ox = bx + dx, oy = by + dy;
        if (ox < 0 || oy < 0 || ox >= nbx_ || oy >= nby_) continue;
        const int r = owner_[static_cast<std::size_t>(oy * nbx_ + ox)];
        if (r == me) continue;
        // Distance from (x, y) to the block's region; edge blocks reach to infinity, since
        // positions outside the grid belong to them.
        constexpr double inf = std::numeric_limits<double>::infinity();
        const double rx0 = ox == 0 ? -inf : x0_ + static_cast<double>(ox) * bs_;
        const double ry0 = oy == 0 ? -inf : y0_ + static_cast<double>(oy) * bs_;
        const double rx1 = ox == nbx_ - 1 ? inf : x0_ + static_cast<double>(ox + 1) * bs_;
        const double ry1 = oy == nby_ - 1 ? inf : y0_ + static_cast<double>(oy + 1) * bs_;
        const double ddx = std::max({rx0 - x, 0.0, x - rx1});
        const double ddy = std::max({ry0 - y, 0.0, y - ry1});
        if (ddx * ddx + ddy * ddy >= halo_ * halo_) continue;
        if (std::find(ranks, ranks + nr, r) == ranks + nr) ranks[nr++] = r;
      }
    for (int q = 0; q < nr; ++q) {
      send_[ranks[q]].push_back(static_cast<Index>(k));
      out[ranks[q]].push_back(p.record(k));
    }
  }
  send_count_.resize(static_cast<std::size_t>(P));
  for (int r = 0; r < P; ++r) send_count_[static_cast<std::size_t>(r)] = static_cast<int>(send_[r].size());
  const auto got = comm_.alltoallv(out, &recv_count_);
  for (const auto& q : got) p.add_ghost(q.id, q.x, q.y, q.r, q.m, q.motion, q.vx, q.vy, q.w);
}

void Domain::update_ghosts(Engine& e) {
  if (comm_.size() == 1) return;
  auto& p = e.particles;
  const int P = comm_.size();
  // Point-to-point with the neighbours of the plan only; ghosts arrive in rank order.
  std::size_t nsend = 0, nrecv = 0;
  for (int r = 0; r < P; ++r) {
    nsend += send_[r].size();
    nrecv += static_cast<std::size_t>(recv_count_[r]);
  }
  if (nrecv != p.n_ghost()) throw std::logic_error("Domain::update_ghosts: ghost count changed");
  out_buf_.resize(nsend);
  in_buf_.resize(nrecv);
  std::size_t off = 0;
  for (int r = 0; r < P; ++r)
    for (const Index k : send_[r]) out_buf_[off++] = {p.x[k], p.y[k], p.vx[k], p.vy[k], p.w[k]};
  comm_.exchange(out_buf_, send_count_, in_buf_, recv_count_);
  const std::size_t g0 = p.n_owned();
  for (std::size_t k = 0; k < in_buf_.size(); ++k) {
    p.x[g0 + k] = in_buf_[k].x;
    p.y[g0 + k] = in_buf_[k].y;
    p.vx[g0 + k] = in_buf_[k].vx;
    p.vy[g0 + k] = in_buf_[k].vy;
    p.w[g0 + k] = in_buf_[k].w;
  }
}

void Domain::prune_bonds(Engine& e) {
  if (e.bonds.size() == 0) return;
  const auto& p = e.particles;
  // The owned ids: a prefix in increasing id (the disks held since the start, in scene order)
  // and the arrivals since, sorted here; the registry is sorted by lo, so a cursor over the
  // prefix finds lo, and hi needs a search only where lo is not owned.
  const auto first = p.id.begin(), last = first + static_cast<std::ptrdiff_t>(p.n_owned());
  const auto mid = std::is_sorted_until(first, last);
  std::vector<Gid> tail(mid, last);
  std::sort(tail.begin(), tail.end());
  auto in_tail = [&](Gid g) { return std::binary_search(tail.begin(), tail.end(), g); };
  auto at = first;
  e.bonds.retain([&](const PairKey& k) {
    while (at != mid && *at < k.lo) ++at;
    if ((at != mid && *at == k.lo) || in_tail(k.lo)) return true;
    return std::binary_search(first, mid, k.hi) || in_tail(k.hi);
  });
}

bool Domain::grid_misfit(const double* box) const {
  const double grid_area = (gx1_ - x0_) * (gy1_ - y0_);
  const double box_area = std::max(box[2] - box[0], halo_) * std::max(box[3] - box[1], halo_);
  const bool outside = box[0] < x0_ - bs_ || box[1] < y0_ - bs_ || box[2] > gx1_ + bs_ || box[3] > gy1_ + bs_;
  return outside || grid_area > 1.5 * box_area;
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
  if (opt_.repartition && (imbalance_ > opt_.imbalance || grid_misfit(box))) repartition_now(e, box);
  migrate(e);  // drops the ghosts; the pair table is history until e.rebuild()
  prune_bonds(e);
  build_ghosts(e);
  e.rebuild();
}

}  // namespace bdem
