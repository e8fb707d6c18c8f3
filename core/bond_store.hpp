#pragma once
/// \file bond_store.hpp
/// Registry of every cement bond ever formed, sorted by PairKey.
///
/// The pair table (ContactStore) carries an "intact bond" flag for speed; this registry is the
/// record that survives the pair separating, so that a broken bond is never formed again and the
/// breakage statistics count each bond once. A scene without bonds allocates nothing here.
#include <array>
#include <cstdint>
#include <vector>

#include "core/laws/cement_bond.hpp"
#include "core/types.hpp"

namespace bdem {

/// One bond failure, as written to breakage output.
struct BreakEvent {
  std::int64_t step = 0;
  PairKey key;
  BreakMode mode = BreakMode::None;
  double fn = 0.0, fs = 0.0;  ///< elastic forces at failure, N
  double x = 0.0, y = 0.0;    ///< contact point, m
  friend bool operator<(const BreakEvent& a, const BreakEvent& b) {
    return a.step != b.step ? a.step < b.step : a.key < b.key;
  }
};

/// One entry of the registry: a bond and its state, as it travels between ranks and to files.
struct BondEntry {
  PairKey key;
  BreakMode state = BreakMode::None;  ///< None while intact, else how it failed
};

class BondStore {
 public:
  std::vector<PairKey> key;      ///< sorted
  std::vector<BreakMode> state;  ///< None while intact, else how it failed

  [[nodiscard]] std::size_t size() const { return key.size(); }
  // Counts below are of this rank's registry; a bond shared by two ranks is in both.
  [[nodiscard]] std::int64_t intact() const { return static_cast<std::int64_t>(key.size()) - broken_total(); }
  [[nodiscard]] std::int64_t broken(BreakMode m) const { return counts_[static_cast<int>(m)]; }
  [[nodiscard]] std::int64_t broken_total() const { return counts_[1] + counts_[2] + counts_[3]; }

  /// True if this pair was ever bonded (intact or broken).
  [[nodiscard]] bool known(const PairKey& k) const;

  /// Adds new intact bonds. Keys already known (intact or broken) are skipped: a broken bond is
  /// never formed again. \return the keys actually added, sorted.
  std::vector<PairKey> add(std::vector<PairKey> keys);

  /// Adds new intact bonds. \pre `keys` is sorted and unique and holds no known key.
  void add_sorted(std::vector<PairKey> keys);

  /// Merges entries received from other ranks (known keys keep their entry). Does not change the
  /// rank-local counts of broken bonds.
  void import(const std::vector<PairKey>& keys, const std::vector<BreakMode>& states);

  /// Keeps only the entries for which keep(key) is true.
  template <class Pred>
  void retain(Pred keep) {
    std::size_t w = 0;
    for (std::size_t r = 0; r < key.size(); ++r)
      if (keep(key[r])) {
        key[w] = key[r];
        state[w++] = state[r];
      }
    key.resize(w);
    state.resize(w);
  }

  /// Marks a bond broken. \pre the bond is known and intact.
  void mark_broken(const PairKey& k, BreakMode mode);

 private:
  std::array<std::int64_t, 4> counts_{};
};

}  // namespace bdem
