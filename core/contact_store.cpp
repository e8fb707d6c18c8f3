#include "core/contact_store.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/cell_list.hpp"

namespace bdem {

namespace {
/// Frees a vector's storage (clear() keeps it).
template <class V>
void release(V& v) {
  V().swap(v);
}
}  // namespace

void ContactStore::to_history(const ParticleStore& p) {
  const std::size_t n = i.size();
  // The force results and the adjacency are rebuilt from scratch: free them before the history
  // is allocated, so that the two never coexist.
  for (auto* v : {&fn, &fs, &fxj, &fyj}) release(*v);
  release(adj_start);
  release(adj);
  if (n == 0) return;
  if (!hkey_.empty()) throw std::logic_error("ContactStore::to_history: history not merged yet");
  // A row has history if u_s is anything but +0 (a -0 is carried as it is) or a flag is set.
  auto has_state = [&](std::size_t k) { return flags[k] != 0 || us[k] != 0.0 || std::signbit(us[k]); };
  std::size_t m = 0;
  for (std::size_t k = 0; k < n; ++k) m += has_state(k) ? 1 : 0;
  hkey_.reserve(m);
  hus_.reserve(m);
  hflags_.reserve(m);
  for (std::size_t k = 0; k < n; ++k)
    if (has_state(k)) {
      hkey_.push_back(key(p, k));
      hus_.push_back(us[k]);
      hflags_.push_back(flags[k]);
    }
  last_rows_ = n;
  release(i);
  release(j);
  release(us);
  release(flags);
}

void ContactStore::rebuild(const ParticleStore& p, double skin, std::vector<PairKey>* dropped_bonds) {
  to_history(p);
  // The new rows come in key order: merge-join with the history as they come.
  const std::size_t guess = last_rows_ + last_rows_ / 16 + 16;
  i.reserve(guess);
  j.reserve(guess);
  us.reserve(guess);
  flags.reserve(guess);
  std::size_t o = 0;
  const std::size_t n_old = hkey_.size();
  {
    CellList cells;
    cells.for_each_pair(p, skin, [&](Index a, Index b) {
      const PairKey k = key(p, a, b);
      while (o < n_old && hkey_[o] < k) {
        if (dropped_bonds && (hflags_[o] & kBonded)) dropped_bonds->push_back(hkey_[o]);
        ++o;
      }
      double u = 0.0;
      std::uint8_t f = 0;
      if (o < n_old && hkey_[o] == k) {
        u = hus_[o];
        f = hflags_[o];
        ++o;
      }
      i.push_back(a);
      j.push_back(b);
      us.push_back(u);
      flags.push_back(f);
    });
  }
  for (; o < n_old; ++o)
    if (dropped_bonds && (hflags_[o] & kBonded)) dropped_bonds->push_back(hkey_[o]);
  release(hkey_);
  release(hus_);
  release(hflags_);

  const std::size_t n = i.size();
  // The first build (or one that grew far beyond the last) doubled its way up: trim to size.
  if (i.capacity() > n + n / 8) {
    i.shrink_to_fit();
    j.shrink_to_fit();
    us.shrink_to_fit();
    flags.shrink_to_fit();
  }
  last_rows_ = n;
  fn.assign(n, 0.0);
  fs.assign(n, 0.0);
  fxj.assign(n, 0.0);
  fyj.assign(n, 0.0);

  // Adjacency by counting sort. Rows are in key order, so appending in row order yields, for
  // each particle, partners with smaller ids (rows where it is j, ascending lo) before partners
  // with larger ids (rows where it is i, ascending hi): increasing partner id. The entries are
  // placed from the last row back, each particle's cursor counting down from its end, which
  // leaves adj_start[q] at the first entry of particle q.
  if (n > (1u << 31)) throw std::length_error("ContactStore: more than 2^31 pairs on one rank");
  const std::size_t n_owned = p.n_owned();
  adj_start.assign(n_owned + 1, 0);
  for (std::size_t k = 0; k < n; ++k) {
    if (i[k] < n_owned) ++adj_start[i[k]];
    if (j[k] < n_owned) ++adj_start[j[k]];
  }
  for (std::size_t q = 1; q <= n_owned; ++q) adj_start[q] += adj_start[q - 1];
  adj.resize(adj_start[n_owned]);
  for (std::size_t k = n; k-- > 0;) {
    const auto row = static_cast<std::uint32_t>(k) << 1;
    if (j[k] < n_owned) adj[--adj_start[j[k]]] = row | 1u;
    if (i[k] < n_owned) adj[--adj_start[i[k]]] = row;
  }
}

void ContactStore::import_history(std::vector<HistoryRow> rows) {
  if (rows.empty()) return;
  if (!i.empty()) throw std::logic_error("ContactStore::import_history with a neighbour list");
  std::sort(rows.begin(), rows.end(), [](const HistoryRow& a, const HistoryRow& b) { return a.key < b.key; });
  std::vector<PairKey> k2;
  std::vector<double> u2;
  std::vector<std::uint8_t> f2;
  const std::size_t n = hkey_.size();
  k2.reserve(n + rows.size());
  u2.reserve(n + rows.size());
  f2.reserve(n + rows.size());
  std::size_t a = 0, b = 0;
  while (a < n || b < rows.size()) {
    if (b == rows.size() || (a < n && hkey_[a] < rows[b].key)) {
      k2.push_back(hkey_[a]);
      u2.push_back(hus_[a]);
      f2.push_back(hflags_[a++]);
    } else if (a < n && hkey_[a] == rows[b].key) {
      ++b;  // already here
    } else {
      if (k2.empty() || k2.back() != rows[b].key) {
        k2.push_back(rows[b].key);
        u2.push_back(rows[b].us);
        f2.push_back(rows[b].flags);
      }
      ++b;
    }
  }
  hkey_.swap(k2);
  hus_.swap(u2);
  hflags_.swap(f2);
}

std::int64_t ContactStore::find(const ParticleStore& p, const PairKey& k) const {
  std::size_t lo = 0, hi = i.size();
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (key(p, mid) < k)
      lo = mid + 1;
    else
      hi = mid;
  }
  if (lo == i.size() || key(p, lo) != k) return -1;
  return static_cast<std::int64_t>(lo);
}

}  // namespace bdem
