#include "core/contact_store.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <stdexcept>
#include <type_traits>

#include "core/cell_list.hpp"

namespace bdem {

namespace {
/// Room for n elements, with a sixteenth to spare when the vector has to grow, so that the next
/// build, a little larger or smaller, fits the same storage (no new pages to fault in).
template <class V>
void room(V& v, std::size_t n) {
  if (v.capacity() < n) v.reserve(n + n / 16 + 16);
}
}  // namespace

PairKey ContactStore::hist_key(std::size_t h) const { return {std::bit_cast<Gid>(fxj[h]), std::bit_cast<Gid>(fyj[h])}; }

std::uint8_t ContactStore::hist_flags(std::size_t h) const {
  return static_cast<std::uint8_t>(std::bit_cast<std::uint64_t>(fs[h]));
}

void ContactStore::set_hist(std::size_t h, const HistoryRow& r) {
  fxj[h] = std::bit_cast<double>(r.key.lo);
  fyj[h] = std::bit_cast<double>(r.key.hi);
  fs[h] = std::bit_cast<double>(static_cast<std::uint64_t>(r.flags));
  for (std::size_t v = 0; v < width_; ++v) hist_values(v)[h] = r.value[v];
}

void ContactStore::set_history_width(std::size_t n) {
  if (n < 1 || n > kHistoryWidth) throw std::invalid_argument("ContactStore: no such history width");
  if (n == width_) return;
  if (n_hist_ != 0) throw std::logic_error("ContactStore::set_history_width between to_history and rebuild");
  for (std::size_t v = n; v < kHistoryWidth; ++v) {
    history[v].clear();
    history[v].shrink_to_fit();
    spare_[v - 1].clear();
    spare_[v - 1].shrink_to_fit();
  }
  for (std::size_t v = width_; v < n; ++v) history[v].assign(i.size(), 0.0);
  width_ = n;
  // The rolling moments of the rows, with the rolling history.
  if (width_ > kRoll)
    mr.assign(i.size(), 0.0);
  else
    mr.clear();
}

void ContactStore::move_hist(std::size_t from, std::size_t to) {
  for_each_hist_column([&](std::vector<double>& c) { c[to] = c[from]; });
}

bool ContactStore::has_history(std::size_t k) const {
  if (flags[k] != 0) return true;
  for (std::size_t v = 0; v < width_; ++v)
    if (history[v][k] != 0.0 || std::signbit(history[v][k])) return true;
  return false;
}

ContactStore::HistoryRow ContactStore::history_row(const ParticleStore& p, std::size_t k) const {
  HistoryRow r{key(p, k), {}, flags[k]};
  for (std::size_t v = 0; v < width_; ++v) r.value[v] = history[v][k];
  return r;
}

void ContactStore::to_history(const ParticleStore& p) {
  const std::size_t n = i.size();
  if (n == 0) return;
  // Row k's history goes to h <= k of the force columns, which hold n rows.
  for_each_hist_column([&](std::vector<double>& c) { c.resize(n); });
  std::size_t h = 0;
  for (std::size_t k = 0; k < n; ++k)
    if (has_history(k)) set_hist(h++, history_row(p, k));
  n_hist_ = h;
  last_rows_ = n;
  i.clear();
  j.clear();
  for (auto& v : history) v.clear();
  flags.clear();
}

void ContactStore::import_history(std::vector<HistoryRow> rows) {
  if (rows.empty()) return;
  if (!i.empty()) throw std::logic_error("ContactStore::import_history with a neighbour list");
  std::sort(rows.begin(), rows.end(), [](const HistoryRow& a, const HistoryRow& b) { return a.key < b.key; });
  rows.erase(
      std::unique(rows.begin(), rows.end(), [](const HistoryRow& a, const HistoryRow& b) { return a.key == b.key; }),
      rows.end());
  // Merged in place from the back; a key already present keeps its row, which leaves a gap at
  // the front that is closed at the end.
  const std::size_t total = n_hist_ + rows.size();
  for_each_hist_column([&](std::vector<double>& c) {
    if (c.size() < total) {
      room(c, total);
      c.resize(total);
    }
  });
  std::size_t a = n_hist_, b = rows.size(), w = total;
  while (b > 0) {
    if (a > 0 && rows[b - 1].key < hist_key(a - 1)) {
      move_hist(--a, --w);
    } else if (a > 0 && rows[b - 1].key == hist_key(a - 1)) {
      --b;  // already here
    } else {
      --b;
      set_hist(--w, rows[b]);
    }
  }
  // Rows [0, a) are in place; the merged ones, at [w, total), close the gap of the keys dropped.
  const std::size_t gap = w - a;
  if (gap > 0)
    for (std::size_t k = w; k < total; ++k) move_hist(k, k - gap);
  n_hist_ = total - gap;
}

void ContactStore::rebuild(const ParticleStore& p, double skin, std::vector<PairKey>* dropped_bonds) {
  to_history(p);
  // The new rows come in key order: merge-join with the history as they come. The columns keep
  // their storage from build to build.
  for (auto* v : {&i, &j}) room(*v, last_rows_);
  for (std::size_t v = 0; v < width_; ++v) room(history[v], last_rows_);
  room(flags, last_rows_);
  std::size_t o = 0;
  const std::size_t n_old = n_hist_;
  CellList cells;
  cells.for_each_pair(p, skin, adj, [&](Index a, Index b) {
    const PairKey k = key(p, a, b);
    for (; o < n_old && hist_key(o) < k; ++o)
      if (dropped_bonds && (hist_flags(o) & kBonded)) dropped_bonds->push_back(hist_key(o));
    const bool kept = o < n_old && hist_key(o) == k;
    i.push_back(a);
    j.push_back(b);
    for (std::size_t v = 0; v < width_; ++v) history[v].push_back(kept ? hist_values(v)[o] : 0.0);
    flags.push_back(kept ? hist_flags(o) : 0);
    if (kept) ++o;
  });
  for (; o < n_old; ++o)
    if (dropped_bonds && (hist_flags(o) & kBonded)) dropped_bonds->push_back(hist_key(o));
  n_hist_ = 0;

  const std::size_t n = i.size();
  // The first build (or one that grew far beyond the last) doubled its way up: trim.
  auto trim = [n](auto& v) {
    if (v.capacity() <= n + n / 8 + 16) return;
    std::remove_reference_t<decltype(v)> t;
    t.reserve(n + n / 16 + 16);
    t.assign(v.begin(), v.end());
    v.swap(t);
  };
  trim(i);
  trim(j);
  for (std::size_t v = 0; v < width_; ++v) trim(history[v]);
  trim(flags);
  last_rows_ = n;
  for (auto* v : {&fn, &fs, &fxj, &fyj}) {
    room(*v, n);
    v->assign(n, 0.0);
  }
  if (width_ > kRoll) {
    room(mr, n);
    mr.assign(n, 0.0);
  } else {
    mr.clear();
  }

  // Adjacency by counting sort. Rows are in key order, so appending in row order yields, for
  // each particle, partners with smaller ids (rows where it is j, ascending lo) before partners
  // with larger ids (rows where it is i, ascending hi): increasing partner id. The entries are
  // placed from the last row back, each particle's cursor counting down from its end, which
  // leaves adj_start[q] at the first entry of particle q.
  if (n > (1u << 31)) throw std::length_error("ContactStore: more than 2^31 pairs on one rank");
  const std::size_t n_owned = p.n_owned();
  room(adj_start, n_owned + 1);  // with room to spare: disks arrive, and a new list beside the old costs
  adj_start.assign(n_owned + 1, 0);
  for (std::size_t k = 0; k < n; ++k) {
    if (i[k] < n_owned) ++adj_start[i[k]];
    if (j[k] < n_owned) ++adj_start[j[k]];
  }
  for (std::size_t q = 1; q <= n_owned; ++q) adj_start[q] += adj_start[q - 1];
  if (adj.capacity() < adj_start[n_owned]) {
    adj.clear();
    adj.shrink_to_fit();
    room(adj, adj_start[n_owned]);
  }
  adj.resize(adj_start[n_owned]);
  for (std::size_t k = n; k-- > 0;) {
    const auto row = static_cast<std::uint32_t>(k) << 1;
    if (j[k] < n_owned) adj[--adj_start[j[k]]] = row | 1u;
    if (i[k] < n_owned) adj[--adj_start[i[k]]] = row;
  }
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
