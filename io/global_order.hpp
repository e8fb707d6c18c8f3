#pragma once
/// \file global_order.hpp
/// Redistribution of a distributed table into global order, for writing it as one HDF5 table.
///
/// Each rank holds some rows of a table whose rows have a global sort key. `to_global_order`
/// moves every row to the rank whose range of bucket ids contains it (ranges split the span of
/// bucket ids evenly), sorts the rows there, and returns them with their offset in the global
/// table: rank r then holds rows [offset, offset + rows.size()) of the table in global order,
/// and the ranks' blocks tile [0, total). The result does not depend on how the rows were
/// distributed before.
#include <mpi.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/types.hpp"
#include "io/h5.hpp"
#include "parallel/comm.hpp"

namespace bdem {

template <class T>
struct GlobalBlock {
  std::vector<T> rows;       ///< this rank's block, in global order
  std::uint64_t offset = 0;  ///< index of rows[0] in the global table
  std::uint64_t total = 0;   ///< rows in the global table
};

/// \param bucket row -> unsigned bucket id, non-decreasing in the sort order (e.g. a particle's
///        id, or the lower id of a pair)
/// \param less strict weak order of rows, consistent with bucket
/// \pre collective; no two ranks hold rows that compare equal.
template <class T, class Bucket, class Less>
GlobalBlock<T> to_global_order(std::vector<T> rows, const Comm& comm, Bucket bucket, Less less) {
  GlobalBlock<T> out;
  const int p = comm.size();
  if (p == 1) {
    std::sort(rows.begin(), rows.end(), less);
    out.total = rows.size();
    out.rows = std::move(rows);
    return out;
  }
  std::uint64_t lo = std::numeric_limits<std::uint64_t>::max(), hi = 0;
  for (const auto& r : rows) {
    lo = std::min<std::uint64_t>(lo, bucket(r));
    hi = std::max<std::uint64_t>(hi, bucket(r));
  }
  MPI_Allreduce(MPI_IN_PLACE, &lo, 1, MPI_UINT64_T, MPI_MIN, comm.raw());
  MPI_Allreduce(MPI_IN_PLACE, &hi, 1, MPI_UINT64_T, MPI_MAX, comm.raw());
  std::vector<std::vector<T>> send(static_cast<std::size_t>(p));
  if (lo <= hi) {
    // Ranges of `width` bucket ids each, so that rank r receives ids lo + [r width, (r+1) width).
    const std::uint64_t span = hi - lo, width = span / static_cast<std::uint64_t>(p) + 1;
    for (auto& r : rows) send[static_cast<std::size_t>((bucket(r) - lo) / width)].push_back(r);
  }
  rows.clear();
  rows.shrink_to_fit();
  out.rows = comm.alltoallv(send);
  std::sort(out.rows.begin(), out.rows.end(), less);
  std::uint64_t n = out.rows.size(), before = 0, total = n;
  MPI_Exscan(&n, &before, 1, MPI_UINT64_T, MPI_SUM, comm.raw());
  if (comm.rank() == 0) before = 0;  // MPI_Exscan leaves rank 0's result undefined
  MPI_Allreduce(MPI_IN_PLACE, &total, 1, MPI_UINT64_T, MPI_SUM, comm.raw());
  out.offset = before;
  out.total = total;
  return out;
}

/// Writes the id pairs (`key.lo`, `key.hi`) of a block of pair rows as rows of an (total x 2)
/// int64 table. Collective.
template <class Row>
void write_pair_ids(const h5::File& f, const std::string& name, const GlobalBlock<Row>& b) {
  std::vector<std::int64_t> ids;
  ids.reserve(2 * b.rows.size());
  for (const auto& r : b.rows) {
    ids.push_back(static_cast<std::int64_t>(r.key.lo));
    ids.push_back(static_cast<std::int64_t>(r.key.hi));
  }
  f.write_rows(name, ids.data(), b.rows.size(), b.offset, b.total, 2);
}

}  // namespace bdem
