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

/// A communicator of ranks. Every MPI call of bdem is made here (parallel/comm.cpp); the rest
/// of the code communicates through these collectives, which are no-ops on one rank.
///
/// A collective must be called by every rank of the communicator, in the same order, with the
/// same count where it takes one; each returns on every rank (\post) the same result, but for
/// the ones whose result is per rank (exscan_sum, alltoallv, exchange, gather).
class Comm {
 public:
  explicit Comm(MPI_Comm c = MPI_COMM_WORLD);

  [[nodiscard]] int rank() const { return rank_; }
  [[nodiscard]] int size() const { return size_; }
  [[nodiscard]] bool root() const { return rank_ == 0; }
  /// The MPI handle, for libraries that take one (parallel HDF5).
  [[nodiscard]] MPI_Comm raw() const { return comm_; }

  /// Exact sums over ranks, in place. \pre collective, the same count on every rank.
  /// \post values[k] is the exact sum of every rank's values[k], on every rank.
  void sum(ExactSum* values, int count) const;
  /// Integer sums over ranks, in place. \pre collective, the same count on every rank.
  void sum(std::int64_t* values, int count) const;
  /// Sum over ranks modulo 2^64 (a checksum's). \pre collective.
  [[nodiscard]] std::uint64_t sum(std::uint64_t v) const;
  /// Sum of `v` over the ranks before this one (an offset in a table of blocks).
  /// \pre collective. \post 0 on rank 0.
  [[nodiscard]] std::uint64_t exscan_sum(std::uint64_t v) const;
  /// Minimum over ranks. \pre collective.
  [[nodiscard]] std::uint64_t min(std::uint64_t v) const;
  /// Maximum over ranks. \pre collective.
  [[nodiscard]] std::uint64_t max(std::uint64_t v) const;
  /// Maximum over ranks (exact for doubles: max is associative). \pre collective.
  [[nodiscard]] double max(double v) const;
  /// Element-wise maximum over ranks, in place. \pre collective, the same count on every rank.
  void max(double* values, int count) const;
  /// True on every rank if it is true on any rank. \pre collective.
  [[nodiscard]] bool any(bool v) const;
  /// Bitwise OR over ranks. \pre collective.
  [[nodiscard]] int any_bits(int bits) const;
  /// Rank 0's `v` on every rank. \pre collective.
  [[nodiscard]] int broadcast(int v) const;
  /// \pre collective. \post every rank has reached it.
  void barrier() const;
  /// Ends every rank of the job with exit code `code`: for an error that struck one rank only,
  /// so that the others do not wait for it in a collective. Not collective.
  void abort(int code) const;

  /// This rank's place among the ranks that share its machine's memory.
  struct Node {
    int size = 1;  ///< ranks on this machine
    int rank = 0;  ///< this rank's index among them (0: the machine's first rank)
  };
  /// \pre collective.
  [[nodiscard]] Node node() const;

  /// Personalised all-to-all of trivially copyable records: send[r] goes to rank r; the result
  /// holds what every rank sent here, in rank order; `recv_counts`, if given, receives the number
  /// of records from each rank. \pre send.size() == size(), collective.
  template <class T>
  std::vector<T> alltoallv(const std::vector<std::vector<T>>& send, std::vector<int>* recv_counts = nullptr) const;

  /// Point-to-point exchange along a fixed plan: `send` holds, in rank order, send_counts[r]
  /// records for each rank r; recv_counts[r] records arrive from each rank r, into `recv` in
  /// rank order. Only the ranks with a non-zero count are contacted.
  /// \pre recv.size() is the sum of recv_counts; each rank's recv_counts[r] equals rank r's
  /// send_counts for it; every rank of the plan calls it.
  /// \post `recv` holds what the ranks sent here, in rank order.
  template <class T>
  void exchange(const std::vector<T>& send, const std::vector<int>& send_counts, std::vector<T>& recv,
                const std::vector<int>& recv_counts) const;

  /// Gathers records on rank 0 in rank order. \pre collective. \post empty but on rank 0.
  template <class T>
  std::vector<T> gather(const std::vector<T>& mine) const;

  /// Broadcasts a vector from rank 0. \pre collective. \post `v` is rank 0's on every rank.
  template <class T>
  void broadcast(std::vector<T>& v) const;

 private:
  /// Byte counts to every rank in, byte counts from every rank out (MPI_Alltoall).
  [[nodiscard]] std::vector<int> counts_from(const std::vector<int>& counts_to) const;
  /// Sends `counts[r]` bytes of `send` (rank order) to each rank r; receives `recv_counts[r]`
  /// bytes from each rank r into `recv` (rank order).
  void alltoallv_bytes(const void* send, const std::vector<int>& counts, void* recv,
                       const std::vector<int>& recv_counts) const;
  /// Point-to-point form of alltoallv_bytes: only the ranks with a non-zero count are contacted.
  void exchange_bytes(const void* send, const std::vector<int>& counts, void* recv,
                      const std::vector<int>& recv_counts) const;
  /// Every rank's `bytes` on rank 0 (empty elsewhere).
  [[nodiscard]] std::vector<int> gather_counts(int bytes) const;
  /// `bytes` bytes of `mine` from each rank into `out` on rank 0, in rank order.
  void gather_bytes(const void* mine, int bytes, void* out, const std::vector<int>& counts) const;
  /// Rank 0's `n` on every rank.
  [[nodiscard]] std::uint64_t broadcast_count(std::uint64_t n) const;
  void broadcast_bytes(void* data, std::size_t bytes) const;

  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
};

template <class T>
std::vector<T> Comm::alltoallv(const std::vector<std::vector<T>>& send, std::vector<int>* recv_counts) const {
  static_assert(std::is_trivially_copyable_v<T>);
  if (static_cast<int>(send.size()) != size_) throw std::logic_error("Comm::alltoallv: one list per rank needed");
  std::vector<int> scount(static_cast<std::size_t>(size_));
  std::size_t bytes = 0;
  for (int r = 0; r < size_; ++r) {
    scount[static_cast<std::size_t>(r)] = static_cast<int>(send[static_cast<std::size_t>(r)].size() * sizeof(T));
    bytes += static_cast<std::size_t>(scount[static_cast<std::size_t>(r)]);
  }
  const std::vector<int> rcount = counts_from(scount);
  if (recv_counts) {
    recv_counts->resize(static_cast<std::size_t>(size_));
    for (int r = 0; r < size_; ++r)
      (*recv_counts)[static_cast<std::size_t>(r)] = rcount[static_cast<std::size_t>(r)] / static_cast<int>(sizeof(T));
  }
  std::vector<char> sbuf(bytes);
  std::size_t at = 0;
  for (int r = 0; r < size_; ++r) {
    const auto n = static_cast<std::size_t>(scount[static_cast<std::size_t>(r)]);
    if (n) std::memcpy(sbuf.data() + at, send[static_cast<std::size_t>(r)].data(), n);
    at += n;
  }
  std::size_t rbytes = 0;
  for (const int c : rcount) rbytes += static_cast<std::size_t>(c);
  std::vector<T> out(rbytes / sizeof(T));
  alltoallv_bytes(sbuf.data(), scount, out.data(), rcount);
  return out;
}

template <class T>
void Comm::exchange(const std::vector<T>& send, const std::vector<int>& send_counts, std::vector<T>& recv,
                    const std::vector<int>& recv_counts) const {
  static_assert(std::is_trivially_copyable_v<T>);
  std::vector<int> sbytes(send_counts.size()), rbytes(recv_counts.size());
  for (std::size_t r = 0; r < sbytes.size(); ++r) sbytes[r] = send_counts[r] * static_cast<int>(sizeof(T));
  for (std::size_t r = 0; r < rbytes.size(); ++r) rbytes[r] = recv_counts[r] * static_cast<int>(sizeof(T));
  exchange_bytes(send.data(), sbytes, recv.data(), rbytes);
}

template <class T>
std::vector<T> Comm::gather(const std::vector<T>& mine) const {
  static_assert(std::is_trivially_copyable_v<T>);
  if (size_ == 1) return mine;
  const int bytes = static_cast<int>(mine.size() * sizeof(T));
  const std::vector<int> counts = gather_counts(bytes);
  std::size_t total = 0;
  for (const int c : counts) total += static_cast<std::size_t>(c);
  std::vector<T> out(total / sizeof(T));
  gather_bytes(mine.data(), bytes, out.data(), counts);
  return out;
}

template <class T>
void Comm::broadcast(std::vector<T>& v) const {
  static_assert(std::is_trivially_copyable_v<T>);
  if (size_ == 1) return;
  v.resize(broadcast_count(v.size()));
  broadcast_bytes(v.data(), v.size() * sizeof(T));
}

}  // namespace bdem
