#pragma once
/// \file redistribute.hpp
/// Redistribution of a distributed table into global order (to write it as one table, io/).
///
/// Each rank holds some rows of a table whose rows have a global sort key. `to_global_order`
/// moves every row to the rank whose range of bucket ids contains it (ranges split the span of
/// bucket ids evenly), sorts the rows there, and returns them with their offset in the global
/// table: rank r then holds rows [offset, offset + rows.size()) of the table in global order,
/// and the ranks' blocks tile [0, total). The result does not depend on how the rows were
/// distributed before.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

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
  lo = comm.min(lo);
  hi = comm.max(hi);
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
  const std::uint64_t n = out.rows.size();
  out.offset = comm.exscan_sum(n);
  out.total = comm.sum(n);
  return out;
}

}  // namespace bdem
