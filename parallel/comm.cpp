#include "parallel/comm.hpp"

namespace bdem {

MpiSession::MpiSession(int* argc, char*** argv) {
  int init = 0;
  MPI_Initialized(&init);
  if (!init) MPI_Init(argc, argv);
}

MpiSession::~MpiSession() {
  int fin = 0;
  MPI_Finalized(&fin);
  if (!fin) MPI_Finalize();
}

Comm::Comm(MPI_Comm c) : comm_(c) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
}

void Comm::sum(ExactSum* values, int count) const {
  if (size_ == 1) return;
  std::vector<std::int64_t> words(static_cast<std::size_t>(count) * ExactSum::kWords);
  for (int k = 0; k < count; ++k) values[k].to_words(&words[static_cast<std::size_t>(k) * ExactSum::kWords]);
  MPI_Allreduce(MPI_IN_PLACE, words.data(), static_cast<int>(words.size()), MPI_INT64_T, MPI_SUM, comm_);
  for (int k = 0; k < count; ++k)
    values[k] = ExactSum::from_words(&words[static_cast<std::size_t>(k) * ExactSum::kWords]);
}

void Comm::sum(std::int64_t* values, int count) const {
  if (size_ == 1) return;
  MPI_Allreduce(MPI_IN_PLACE, values, count, MPI_INT64_T, MPI_SUM, comm_);
}

double Comm::max(double v) const {
  if (size_ == 1) return v;
  MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_DOUBLE, MPI_MAX, comm_);
  return v;
}

void Comm::max(double* values, int count) const {
  if (size_ == 1) return;
  MPI_Allreduce(MPI_IN_PLACE, values, count, MPI_DOUBLE, MPI_MAX, comm_);
}

int Comm::any_bits(int bits) const {
  if (size_ == 1) return bits;
  MPI_Allreduce(MPI_IN_PLACE, &bits, 1, MPI_INT, MPI_BOR, comm_);
  return bits;
}

bool Comm::any(bool v) const {
  if (size_ == 1) return v;
  int i = v ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &i, 1, MPI_INT, MPI_LOR, comm_);
  return i != 0;
}

std::uint64_t Comm::sum(std::uint64_t v) const {
  if (size_ == 1) return v;
  MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_UINT64_T, MPI_SUM, comm_);
  return v;
}

std::uint64_t Comm::exscan_sum(std::uint64_t v) const {
  if (size_ == 1) return 0;
  std::uint64_t before = 0;
  MPI_Exscan(&v, &before, 1, MPI_UINT64_T, MPI_SUM, comm_);
  return rank_ == 0 ? 0 : before;  // MPI_Exscan leaves rank 0's result undefined
}

std::uint64_t Comm::min(std::uint64_t v) const {
  if (size_ == 1) return v;
  MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_UINT64_T, MPI_MIN, comm_);
  return v;
}

std::uint64_t Comm::max(std::uint64_t v) const {
  if (size_ == 1) return v;
  MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_UINT64_T, MPI_MAX, comm_);
  return v;
}

int Comm::broadcast(int v) const {
  if (size_ == 1) return v;
  MPI_Bcast(&v, 1, MPI_INT, 0, comm_);
  return v;
}

void Comm::barrier() const { MPI_Barrier(comm_); }

void Comm::abort(int code) const { MPI_Abort(comm_, code); }

Comm::Node Comm::node() const {
  MPI_Comm node = MPI_COMM_NULL;
  MPI_Comm_split_type(comm_, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node);
  Node out;
  MPI_Comm_size(node, &out.size);
  MPI_Comm_rank(node, &out.rank);
  MPI_Comm_free(&node);
  return out;
}

std::vector<int> Comm::counts_from(const std::vector<int>& counts_to) const {
  std::vector<int> from(static_cast<std::size_t>(size_));
  MPI_Alltoall(counts_to.data(), 1, MPI_INT, from.data(), 1, MPI_INT, comm_);
  return from;
}

namespace {
/// Offsets of consecutive blocks of the given sizes: displs[r] = counts[0] + ... + counts[r-1].
std::vector<int> offsets(const std::vector<int>& counts) {
  std::vector<int> displs(counts.size() + 1, 0);
  for (std::size_t r = 0; r < counts.size(); ++r) displs[r + 1] = displs[r] + counts[r];
  return displs;
}
}  // namespace

void Comm::alltoallv_bytes(const void* send, const std::vector<int>& counts, void* recv,
                           const std::vector<int>& recv_counts) const {
  const std::vector<int> sdispl = offsets(counts), rdispl = offsets(recv_counts);
  MPI_Alltoallv(send, counts.data(), sdispl.data(), MPI_BYTE, recv, recv_counts.data(), rdispl.data(), MPI_BYTE, comm_);
}

void Comm::exchange_bytes(const void* send, const std::vector<int>& counts, void* recv,
                          const std::vector<int>& recv_counts) const {
  constexpr int kTag = 7301;
  std::vector<MPI_Request> req;
  req.reserve(2 * static_cast<std::size_t>(size_));
  const std::vector<int> sdispl = offsets(counts), rdispl = offsets(recv_counts);
  for (int r = 0; r < size_; ++r) {
    const auto k = static_cast<std::size_t>(r);
    if (recv_counts[k] == 0) continue;
    req.emplace_back();
    MPI_Irecv(static_cast<char*>(recv) + rdispl[k], recv_counts[k], MPI_BYTE, r, kTag, comm_, &req.back());
  }
  for (int r = 0; r < size_; ++r) {
    const auto k = static_cast<std::size_t>(r);
    if (counts[k] == 0) continue;
    req.emplace_back();
    MPI_Isend(static_cast<const char*>(send) + sdispl[k], counts[k], MPI_BYTE, r, kTag, comm_, &req.back());
  }
  MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
}

std::vector<int> Comm::gather_counts(int bytes) const {
  std::vector<int> counts(root() ? static_cast<std::size_t>(size_) : 0);
  MPI_Gather(&bytes, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_);
  return counts;
}

void Comm::gather_bytes(const void* mine, int bytes, void* out, const std::vector<int>& counts) const {
  const std::vector<int> displs = root() ? offsets(counts) : std::vector<int>{};
  MPI_Gatherv(mine, bytes, MPI_BYTE, out, counts.data(), displs.data(), MPI_BYTE, 0, comm_);
}

std::uint64_t Comm::broadcast_count(std::uint64_t n) const {
  MPI_Bcast(&n, 1, MPI_UINT64_T, 0, comm_);
  return n;
}

void Comm::broadcast_bytes(void* data, std::size_t bytes) const {
  MPI_Bcast(data, static_cast<int>(bytes), MPI_BYTE, 0, comm_);
}

}  // namespace bdem
