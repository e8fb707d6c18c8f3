#pragma once
/// \file domain_options.hpp
/// How the domain decomposition is laid out and kept balanced (Domain, parallel/domain.hpp): the
/// settings of a scene's [parallel] table that concern it. They never change a result.

namespace bdem {

struct DomainOptions {
  bool repartition = true;   ///< re-partition when imbalanced or when the specimen outgrows the grid
  double imbalance = 1.10;   ///< re-partition when max/mean owned particles per rank exceeds this
  int blocks_per_rank = 64;  ///< target number of partition blocks per rank (blocks are at least h wide)
};

}  // namespace bdem
