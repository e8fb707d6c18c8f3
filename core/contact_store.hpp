#pragma once
/// \file contact_store.hpp
/// Pair table: every candidate pair of the current neighbour list with its contact history.
///
/// Rows are sorted by PairKey. History that must survive from step to step (shear
/// displacement, bond flag) is keyed by the global-id pair and carried across rebuilds by a
/// merge of the old history and the new pairs, both in key order; local indices are valid only
/// until the next rebuild. Because the rows are in key order, the rows of one disk come in
/// increasing partner global id (partners of smaller id first, as the row's hi, then those of
/// larger id, as its lo): the pair loop adds each row's force to its two disks in row order, and
/// so sums the force on a disk in the same order however the pairs were found
/// (docs/determinism.md, point 3). A CSR adjacency lists each owned disk's rows in that order,
/// for the passes that go disk by disk.
///
/// The table stores no keys: a row's key is the global ids of its two particles, read through
/// the local indices while they are valid. At a rebuild the table turns into its history (key,
/// history values and flags of the rows that have any), and the neighbour list is built afresh
/// from it. The history lives in the storage of the force columns, the cell search in that of
/// the adjacency, both dead during a rebuild: with one history value a rebuild needs no memory
/// beyond the table's own (each further value adds one spare column).
#include <array>
#include <cstdint>
#include <vector>

#include "core/particle_store.hpp"
#include "core/types.hpp"

namespace bdem {

class ContactStore {
 public:
  /// Row flags.
  enum Flag : std::uint8_t {
    kBonded = 1,  ///< an intact cement bond joins the pair
  };

  /// The history values of a pair, one column of doubles each (after the `dnum` values a pair
  /// keeps in LAMMPS's fix_neigh_history). The rebuild's merge, the migration with the disks and
  /// the checkpoint carry them by number: a law that keeps another value (a rolling spring's
  /// relative rotation) names it here, before kHistoryWidth, and reads history[its name].
  enum HistoryValue : std::size_t {
    kShear,         ///< u_s, accumulated shear displacement, m (grows with v_s, core/geometry.hpp)
    kRoll,          ///< theta_r, the rolling spring's relative rotation, rad (core/laws/rolling.hpp)
    kHistoryWidth,  ///< number of history values
  };

  /// The history values the run's laws keep: the first `n` of HistoryValue (kShear always,
  /// kRoll with rolling resistance). The others' columns stay empty, and the rebuild, the
  /// migration and the checkpoint carry zeros for them, so that a law a scene does not use costs
  /// it nothing. Changing it keeps the live values' rows and starts a new value at 0.
  void set_history_width(std::size_t n);
  [[nodiscard]] std::size_t history_width() const { return width_; }

  // Keyed state, carried across rebuilds.
  std::array<std::vector<double>, kHistoryWidth> history;  ///< by HistoryValue
  std::vector<std::uint8_t> flags;                         ///< Flag bits
  // Current neighbour list, valid until the next rebuild.
  std::vector<Index> i, j;  ///< local indices, id[i] < id[j]: the row's key is {id[i], id[j]}
  // Results of the last force evaluation.
  std::vector<double> fn;        ///< normal force, N, > 0 compression
  std::vector<double> fs;        ///< shear force, N
  std::vector<double> fxj, fyj;  ///< force on particle j (on i: the opposite), N
  /// Rolling moment on particle j (on i: the opposite), N m, counter-clockwise; empty without
  /// rolling resistance.
  std::vector<double> mr;

  /// CSR adjacency of owned particles: entries adj[adj_start[p] .. adj_start[p+1]) are
  /// (row << 1) | side, side 1 when p is the row's j (hi), in increasing partner global id.
  std::vector<std::uint32_t> adj_start;
  std::vector<std::uint32_t> adj;

  /// Rows of the neighbour list (0 between to_history() and rebuild()).
  [[nodiscard]] std::size_t size() const { return i.size(); }

  /// Key of row k, from the particles the table was built over.
  [[nodiscard]] static PairKey key(const ParticleStore& p, Index i, Index j) { return {p.id[i], p.id[j]}; }
  [[nodiscard]] PairKey key(const ParticleStore& p, std::size_t k) const { return key(p, i[k], j[k]); }

  /// Finds the row of a key, or -1. O(log n).
  [[nodiscard]] std::int64_t find(const ParticleStore& p, const PairKey& k) const;

  /// History of one pair, as it travels with a migrating particle.
  struct HistoryRow {
    PairKey key;
    std::array<double, kHistoryWidth> value;  ///< by HistoryValue
    std::uint8_t flags;
  };

  /// Whether row k has history: a flag set or a history value other than +0 (a -0 is kept).
  [[nodiscard]] bool has_history(std::size_t k) const;
  /// The history of row k, from the particles the table was built over.
  [[nodiscard]] HistoryRow history_row(const ParticleStore& p, std::size_t k) const;

  /// Turns the neighbour list into its history: the key, values and flags of every row that has
  /// any (has_history), in key order; the neighbour list, the force results and the adjacency
  /// are void until rebuild(). Does nothing if the table holds no neighbour list.
  /// \pre `p` holds the particles at the local indices of the table (call it before particles
  ///      move between ranks or ghosts are dropped)
  void to_history(const ParticleStore& p);

  /// Merges history rows received from other ranks into the history (a key already present
  /// keeps its row: both copies come from the same evaluation and are identical).
  /// \pre no neighbour list (to_history() was called, or the store is new); rebuild() next.
  void import_history(std::vector<HistoryRow> rows);

  /// Builds the neighbour list over the particles (owned and ghosts; see CellList) and merges
  /// the history into it: pairs in both keep it, new pairs start with values 0 and no bond.
  /// Converts a current neighbour list to history first.
  /// \post every history row with an intact bond whose key is no longer a pair is appended to
  ///       `dropped_bonds` (if given), so that the caller can check that no intact bond was lost.
  void rebuild(const ParticleStore& p, double skin, std::vector<PairKey>* dropped_bonds);

 private:
  // The history, between to_history() and rebuild(): n_hist_ rows sorted by key, row h in the
  // force columns (dead then) as the bits of key.lo in fxj[h] and of key.hi in fyj[h], the flags
  // in the bits of fs[h], value 0 in fn[h] and value v > 0 in spare_[v - 1][h]. Only copied,
  // never computed with.
  [[nodiscard]] PairKey hist_key(std::size_t h) const;
  [[nodiscard]] std::uint8_t hist_flags(std::size_t h) const;
  [[nodiscard]] const std::vector<double>& hist_values(std::size_t v) const { return v == 0 ? fn : spare_[v - 1]; }
  std::vector<double>& hist_values(std::size_t v) { return v == 0 ? fn : spare_[v - 1]; }
  void set_hist(std::size_t h, const HistoryRow& r);
  void move_hist(std::size_t from, std::size_t to);
  /// Calls f(column) for every column the history occupies.
  template <class F>
  void for_each_hist_column(F&& f) {
    for (auto* v : {&fxj, &fyj, &fs, &fn}) f(*v);
    for (std::size_t v = 1; v < width_; ++v) f(spare_[v - 1]);
  }
  std::array<std::vector<double>, kHistoryWidth - 1> spare_;  // values beyond the first
  std::size_t width_ = 1;                                     // live history values
  std::size_t n_hist_ = 0;
  std::size_t last_rows_ = 0;  // rows of the last neighbour list, to reserve for the next one
};

}  // namespace bdem
