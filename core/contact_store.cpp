#include "core/contact_store.hpp"

#include <algorithm>
#include <stdexcept>

namespace bdem {

void ContactStore::rebuild(const std::vector<CandidatePair>& cand, std::size_t n_owned,
                           std::vector<PairKey>* dropped_bonds) {
  key_old_.swap(key);
  us_old_.swap(us);
  flags_old_.swap(flags);
  const std::size_t n = cand.size();
  // reserve() first: resize() of a non-empty vector may double its capacity.
  for (auto* v : {&us, &fn, &fs, &fxj, &fyj}) v->reserve(n);
  key.reserve(n);
  flags.reserve(n);
  i.reserve(n);
  j.reserve(n);
  key.resize(n);
  us.assign(n, 0.0);
  flags.assign(n, 0);
  i.resize(n);
  j.resize(n);
  fn.assign(n, 0.0);
  fs.assign(n, 0.0);
  fxj.assign(n, 0.0);
  fyj.assign(n, 0.0);
  // Merge-join of two sorted tables.
  std::size_t o = 0;
  const std::size_t n_old = key_old_.size();
  for (std::size_t k = 0; k < n; ++k) {
    key[k] = cand[k].key;
    i[k] = cand[k].i;
    j[k] = cand[k].j;
    while (o < n_old && key_old_[o] < key[k]) {
      if (dropped_bonds && (flags_old_[o] & kBonded)) dropped_bonds->push_back(key_old_[o]);
      ++o;
    }
    if (o < n_old && key_old_[o] == key[k]) {
      us[k] = us_old_[o];
      flags[k] = flags_old_[o];
      ++o;
    }
  }
  for (; o < n_old; ++o)
    if (dropped_bonds && (flags_old_[o] & kBonded)) dropped_bonds->push_back(key_old_[o]);

  // Adjacency by counting sort. Rows are in key order, so appending in row order yields, for
  // each particle, partners with smaller ids (rows where it is j, ascending lo) before partners
  // with larger ids (rows where it is i, ascending hi): increasing partner id.
  if (n > (1u << 31)) throw std::length_error("ContactStore: more than 2^31 pairs on one rank");
  adj_start.assign(n_owned + 1, 0);
  for (std::size_t k = 0; k < n; ++k) {
    if (i[k] < n_owned) ++adj_start[i[k] + 1];
    if (j[k] < n_owned) ++adj_start[j[k] + 1];
  }
  for (std::size_t p = 0; p < n_owned; ++p) adj_start[p + 1] += adj_start[p];
  adj.resize(adj_start[n_owned]);
  std::vector<std::uint32_t> fill(adj_start.begin(), adj_start.end() - 1);
  for (std::size_t k = 0; k < n; ++k) {
    const auto row = static_cast<std::uint32_t>(k) << 1;
    if (i[k] < n_owned) adj[fill[i[k]]++] = row;
    if (j[k] < n_owned) adj[fill[j[k]]++] = row | 1u;
  }
}

void ContactStore::import_history(std::vector<HistoryRow> rows) {
  if (rows.empty()) return;
  std::sort(rows.begin(), rows.end(), [](const HistoryRow& a, const HistoryRow& b) { return a.key < b.key; });
  std::vector<PairKey> k2;
  std::vector<double> u2;
  std::vector<std::uint8_t> f2;
  const std::size_t n = key.size();
  k2.reserve(n + rows.size());
  u2.reserve(n + rows.size());
  f2.reserve(n + rows.size());
  std::size_t a = 0, b = 0;
  while (a < n || b < rows.size()) {
    if (b == rows.size() || (a < n && key[a] < rows[b].key)) {
      k2.push_back(key[a]);
      u2.push_back(us[a]);
      f2.push_back(flags[a++]);
    } else if (a < n && key[a] == rows[b].key) {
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
  key.swap(k2);
  us.swap(u2);
  flags.swap(f2);
}

std::int64_t ContactStore::find(const PairKey& k) const {
  auto it = std::lower_bound(key.begin(), key.end(), k);
  if (it == key.end() || *it != k) return -1;
  return it - key.begin();
}

}  // namespace bdem
