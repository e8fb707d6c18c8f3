#include "parallel/ghosts.hpp"

#include <algorithm>
#include <stdexcept>

namespace bdem {

void GhostExchange::build(Engine& e, const Partition& part, double halo, const Comm& comm) {
  auto& p = e.particles;
  const int me = comm.rank(), P = comm.size();
  const std::size_t n = p.n_owned();
  send_.assign(P, {});
  std::vector<std::vector<GhostRecord>> out(P);
  int ranks[9];
  for (std::size_t k = 0; k < n; ++k) {
    const double x = p.x[k], y = p.y[k];
    const auto b = static_cast<std::int64_t>(part.block_of(x, y));
    const std::int64_t bx = b % part.nbx(), by = b / part.nbx();
    int nr = 0;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const std::int64_t ox = bx + dx, oy = by + dy;
        if (!part.in_grid(ox, oy)) continue;
        const int r = part.owner_of(ox, oy);
        if (r == me) continue;
        if (part.distance2(x, y, ox, oy) >= halo * halo) continue;
        if (std::find(ranks, ranks + nr, r) == ranks + nr) ranks[nr++] = r;
      }
    for (int q = 0; q < nr; ++q) {
      send_[ranks[q]].push_back(static_cast<Index>(k));
      out[ranks[q]].push_back(p.record<kGhost>(k));
    }
  }
  send_count_.resize(static_cast<std::size_t>(P));
  for (int r = 0; r < P; ++r) send_count_[static_cast<std::size_t>(r)] = static_cast<int>(send_[r].size());
  const auto got = comm.alltoallv(out, &recv_count_);
  for (const auto& q : got) p.add_ghost(q);
}

void GhostExchange::forward(Engine& e, const Comm& comm) {
  if (comm.size() == 1) return;
  auto& p = e.particles;
  const int P = comm.size();
  std::size_t nsend = 0, nrecv = 0;
  for (int r = 0; r < P; ++r) {
    nsend += send_[r].size();
    nrecv += static_cast<std::size_t>(recv_count_[r]);
  }
  if (nrecv != p.n_ghost()) throw std::logic_error("GhostExchange::forward: ghost count changed");
  out_buf_.resize(nsend);
  in_buf_.resize(nrecv);
  std::size_t off = 0;
  for (int r = 0; r < P; ++r)
    for (const Index k : send_[r]) out_buf_[off++] = p.record<kKinematics>(k);
  comm.exchange(out_buf_, send_count_, in_buf_, recv_count_);
  const std::size_t g0 = p.n_owned();
  for (std::size_t k = 0; k < in_buf_.size(); ++k) p.assign(g0 + k, in_buf_[k]);
}

}  // namespace bdem
