#pragma once
/// \file comm.hpp
/// The MPI communicator of a run and its exact, rank-count-independent reductions.
///
/// Reductions of doubles go through ExactSum (integer limbs reduced with MPI_SUM), never through
/// MPI_SUM on doubles, whose result depends on the number of ranks (docs/determinism.md, point 4).
#include <mpi.h>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <type_traits>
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
  /// Element-wise maximum over ranks, in place. \pre called by every rank with the same count.
  void max(double* values, int count) const;
  /// True on every rank if it is true on any rank.
  [[nodiscard]] bool any(bool v) const;
  /// Bitwise OR over ranks.
  [[nodiscard]] int any_bits(int bits) const;
  void barrier() const;

  /// Personalised all-to-all of trivially copyable records: send[r] goes to rank r; the result
  /// holds what every rank sent here, in rank order; `recv_counts`, if given, receives the number
  /// of records from each rank. \pre send.size() == size(), collective.
  template <class T>
  std::vector<T> alltoallv(const std::vector<std::vector<T>>& send, std::vector<int>* recv_counts = nullptr) const;

  /// Gathers records on rank 0 in rank order (empty elsewhere). Collective.
  template <class T>
  std::vector<T> gather(const std::vector<T>& mine) const;

  /// Broadcasts a vector from rank 0. Collective.
  template <class T>
  void broadcast(std::vector<T>& v) const;

 private:
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
};

template <class T>
std::vector<T> Comm::alltoallv(const std::vector<std::vector<T>>& send, std::vector<int>* recv_counts) const {
  static_assert(std::is_trivially_copyable_v<T>);
  if (static_cast<int>(send.size()) != size_) throw std::logic_error("Comm::alltoallv: one list per rank needed");
  std::vector<int> scount(size_), rcount(size_), sdispl(size_ + 1, 0), rdispl(size_ + 1, 0);
  for (int r = 0; r < size_; ++r) scount[r] = static_cast<int>(send[r].size() * sizeof(T));
  MPI_Alltoall(scount.data(), 1, MPI_INT, rcount.data(), 1, MPI_INT, comm_);
  if (recv_counts) {
    recv_counts->resize(static_cast<std::size_t>(size_));
    for (int r = 0; r < size_; ++r)
      (*recv_counts)[static_cast<std::size_t>(r)] = rcount[r] / static_cast<int>(sizeof(T));
  }
  for (int r = 0; r < size_; ++r) {
    sdispl[r + 1] = sdispl[r] + scount[r];
    rdispl[r + 1] = rdispl[r] + rcount[r];
  }
  std::vector<char> sbuf(static_cast<std::size_t>(sdispl[size_]));
  for (int r = 0; r < size_; ++r)
    if (scount[r]) std::memcpy(sbuf.data() + sdispl[r], send[r].data(), static_cast<std::size_t>(scount[r]));
  std::vector<T> out(static_cast<std::size_t>(rdispl[size_]) / sizeof(T));
  MPI_Alltoallv(sbuf.data(), scount.data(), sdispl.data(), MPI_BYTE, out.data(), rcount.data(), rdispl.data(), MPI_BYTE,
                comm_);
  return out;
}

template <class T>
std::vector<T> Comm::gather(const std::vector<T>& mine) const {
  static_assert(std::is_trivially_copyable_v<T>);
  if (size_ == 1) return mine;
  const int bytes = static_cast<int>(mine.size() * sizeof(T));
  std::vector<int> counts(root() ? size_ : 0), displs(root() ? size_ + 1 : 0, 0);
  MPI_Gather(&bytes, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_);
  if (root())
    for (int r = 0; r < size_; ++r) displs[r + 1] = displs[r] + counts[r];
  std::vector<T> out(root() ? static_cast<std::size_t>(displs[size_]) / sizeof(T) : 0);
  MPI_Gatherv(mine.data(), bytes, MPI_BYTE, out.data(), counts.data(), displs.data(), MPI_BYTE, 0, comm_);
  return out;
}

template <class T>
void Comm::broadcast(std::vector<T>& v) const {
  static_assert(std::is_trivially_copyable_v<T>);
  if (size_ == 1) return;
  std::uint64_t n = v.size();
  MPI_Bcast(&n, 1, MPI_UINT64_T, 0, comm_);
  v.resize(n);
  MPI_Bcast(v.data(), static_cast<int>(n * sizeof(T)), MPI_BYTE, 0, comm_);
}

}  // namespace bdem
