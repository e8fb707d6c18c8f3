#include "core/bond_store.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace bdem {

bool BondStore::known(const PairKey& k) const { return std::binary_search(key.begin(), key.end(), k); }

std::vector<PairKey> BondStore::add(std::vector<PairKey> keys) {
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::vector<PairKey> added;
  for (const auto& k : keys)
    if (!known(k)) added.push_back(k);
  add_sorted(added);
  return added;
}

void BondStore::add_sorted(std::vector<PairKey> keys) {
  if (keys.empty()) return;
  if (key.empty()) {
    key = std::move(keys);
    state.assign(key.size(), BreakMode::None);
    return;
  }
  std::vector<PairKey> k2;
  std::vector<BreakMode> s2;
  k2.reserve(key.size() + keys.size());
  s2.reserve(key.size() + keys.size());
  std::size_t a = 0;
  for (const auto& k : keys) {
    for (; a < key.size() && key[a] < k; ++a) {
      k2.push_back(key[a]);
      s2.push_back(state[a]);
    }
    k2.push_back(k);
    s2.push_back(BreakMode::None);
  }
  for (; a < key.size(); ++a) {
    k2.push_back(key[a]);
    s2.push_back(state[a]);
  }
  key.swap(k2);
  state.swap(s2);
}

void BondStore::import(const std::vector<PairKey>& keys, const std::vector<BreakMode>& states) {
  std::vector<std::size_t> order(keys.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return keys[a] < keys[b]; });
  std::vector<PairKey> k2;
  std::vector<BreakMode> s2;
  k2.reserve(key.size() + keys.size());
  s2.reserve(key.size() + keys.size());
  std::size_t a = 0, b = 0;
  while (a < key.size() || b < order.size()) {
    if (b == order.size() || (a < key.size() && key[a] < keys[order[b]])) {
      k2.push_back(key[a]);
      s2.push_back(state[a++]);
    } else if (a < key.size() && key[a] == keys[order[b]]) {
      ++b;
    } else {
      if (k2.empty() || k2.back() != keys[order[b]]) {
        k2.push_back(keys[order[b]]);
        s2.push_back(states[order[b]]);
      }
      ++b;
    }
  }
  key.swap(k2);
  state.swap(s2);
}

void BondStore::mark_broken(const PairKey& k, BreakMode mode) {
  auto it = std::lower_bound(key.begin(), key.end(), k);
  if (it == key.end() || *it != k)
    throw std::logic_error("BondStore::mark_broken: unknown bond " + std::to_string(k.lo) + "-" + std::to_string(k.hi));
  auto& s = state[static_cast<std::size_t>(it - key.begin())];
  if (s != BreakMode::None) throw std::logic_error("BondStore::mark_broken: bond already broken");
  s = mode;
  ++counts_[static_cast<int>(mode)];
}

}  // namespace bdem
