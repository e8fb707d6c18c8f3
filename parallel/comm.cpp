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

void Comm::barrier() const { MPI_Barrier(comm_); }

}  // namespace bdem
