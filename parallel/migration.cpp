#include "parallel/migration.hpp"

#include <algorithm>
#include <unordered_map>
#include <vector>

namespace bdem {

void migrate(Engine& e, const Partition& part, const Comm& comm) {
  auto& p = e.particles;
  const int me = comm.rank(), P = comm.size();
  const std::size_t n = p.n_owned();
  std::vector<std::vector<ParticleRecord>> send_p(P);
  std::vector<std::vector<ContactStore::HistoryRow>> send_c(P);
  std::vector<std::vector<BondEntry>> send_b(P);
  std::vector<std::uint8_t> keep(n, 1);
  std::unordered_map<Gid, int> leaving;
  auto& c = e.contacts;
  const bool adj_valid = c.adj_start.size() == n + 1;
  for (std::size_t k = 0; k < n; ++k) {
    const int d = part.owner(p.x[k], p.y[k]);
    if (d == me) continue;
    keep[k] = 0;
    send_p[d].push_back(p.record(k));
    leaving[p.id[k]] = d;
    // The rows with history (a row without any starts afresh wherever it is rebuilt).
    if (adj_valid)
      for (std::uint32_t a = c.adj_start[k]; a < c.adj_start[k + 1]; ++a) {
        const std::uint32_t row = c.adj[a] >> 1;
        if (c.has_history(row)) send_c[d].push_back(c.history_row(p, row));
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
  auto got_p = comm.alltoallv(send_p);
  auto got_c = comm.alltoallv(send_c);
  auto got_b = comm.alltoallv(send_b);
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

void prune_bonds(Engine& e) {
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

}  // namespace bdem
