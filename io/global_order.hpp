#pragma once
/// \file global_order.hpp
/// Tables in global order (parallel/redistribute.hpp) written to HDF5.
#include <cstdint>
#include <string>
#include <vector>

#include "io/h5.hpp"
#include "parallel/redistribute.hpp"

namespace bdem {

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
