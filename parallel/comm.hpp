#pragma once
/// \file comm.hpp
/// The MPI communicator of a run and its exact, rank-count-independent reductions.
///
/// Reductions of doubles go through ExactSum (integer limbs reduced with MPI_SUM), never through
/// MPI_SUM on doubles, whose result depends on the number of ranks (docs/determinism.md, point 4).
#include <mpi.h>

#include <cstdint>
#include <vector>

#include "core/exact_sum.hpp"

namespace bdem {

/// RAII for MPI_Init/MPI_Finalize.
class MpiSession {
 public:
  MpiSession(int* argc, char*** argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
};

class Comm {
 public:
  explicit Comm(MPI_Comm c = MPI_COMM_WORLD);

  [[nodiscard]] int rank() const { return rank_; }
  [[nodiscard]] int size() const { return size_; }
  [[nodiscard]] bool root() const { return rank_ == 0; }
  [[nodiscard]] MPI_Comm raw() const { return comm_; }

  /// Exact sums over ranks, in place. \pre called by every rank with the same count.
  void sum(ExactSum* values, int count) const;
  /// Integer sums over ranks, in place.
  void sum(std::int64_t* values, int count) const;
  /// Maximum over ranks (exact for doubles: max is associative).
  [[nodiscard]] double max(double v) const;
  /// True on every rank if it is true on any rank.
  [[nodiscard]] bool any(bool v) const;
  void barrier() const;

 private:
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
};

}  // namespace bdem
