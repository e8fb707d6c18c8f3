#pragma once
/// \file contact_store.hpp
/// Pair table: every candidate pair of the current neighbour list with its contact history.
///
/// Rows are sorted by PairKey. History that must survive from step to step (shear
/// displacement, bond flag) is keyed by the global-id pair and carried across rebuilds by a
/// merge of the old and new sorted tables; local indices are valid only until the next rebuild.
/// Per-particle gathering follows a CSR adjacency in partner-global-id order, so the force on a
/// disk is summed in the same order however the pairs were found (docs/determinism.md, point 3).
#include <cstdint>
#include <vector>

#include "core/cell_list.hpp"
#include "core/types.hpp"

namespace bdem {

class ContactStore {
 public:
  /// Row flags.
  enum Flag : std::uint8_t {
    kBonded = 1,  ///< an intact cement bond joins the pair
  };

  // Persistent, keyed state.
  std::vector<PairKey> key;
  std::vector<double> us;           ///< accumulated shear displacement, m
  std::vector<std::uint8_t> flags;  ///< Flag bits
  // Current neighbour list, valid until the next rebuild.
  std::vector<Index> i, j;  ///< local indices, id[i] == key.lo, id[j] == key.hi
  // Results of the last force evaluation.
  std::vector<double> fn;        ///< normal force, N, > 0 compression
  std::vector<double> fs;        ///< shear force, N
  std::vector<double> fxj, fyj;  ///< force on particle j (on i: the opposite), N

  [[nodiscard]] std::size_t size() const { return key.size(); }

  /// Replaces the neighbour list by `cand` (sorted by key), keeping the history of pairs in
  /// both the old and the new list; new pairs start with u_s = 0 and no bond.
  /// \post every row of the old table whose key is absent from `cand` is appended to `dropped`
  ///       (with its flags), so that the caller can check that no intact bond was lost.
  void rebuild(const std::vector<CandidatePair>& cand, std::size_t n_owned, std::vector<PairKey>* dropped_bonds);

  /// History of one pair, as it travels with a migrating particle.
  struct HistoryRow {
    PairKey key;
    double us;
    std::uint8_t flags;
  };

  /// Merges history rows received from other ranks into the table (a key already present keeps
  /// its row: both copies come from the same evaluation and are identical). The neighbour-list
  /// columns become stale. \post rebuild() must be called before the next force evaluation.
  void import_history(std::vector<HistoryRow> rows);

  /// Finds the row of a key, or -1. O(log n).
  [[nodiscard]] std::int64_t find(const PairKey& k) const;

  /// CSR adjacency of owned particles: entries adj[adj_start[p] .. adj_start[p+1]) are
  /// (row << 1) | side, side 1 when p is the row's j (hi), in increasing partner global id.
  std::vector<std::uint32_t> adj_start;
  std::vector<std::uint32_t> adj;

 private:
  std::vector<PairKey> key_old_;
  std::vector<double> us_old_;
  std::vector<std::uint8_t> flags_old_;
};

}  // namespace bdem
