#pragma once
/// \file migration.hpp
/// Migration at a neighbour-list rebuild: each disk goes to the rank that owns its block.
///
/// A disk whose block belongs to another rank moves there with every pair-history row it takes
/// part in and every registry bond that names it. Rows and bonds of a pair shared by two ranks
/// exist on both and are identical, so the receiver keeps one.
#include "core/engine.hpp"
#include "parallel/comm.hpp"
#include "parallel/partition.hpp"

namespace bdem {

/// Moves every owned disk whose block another rank owns to that rank, with its history rows and
/// bonds; the pair table becomes its history and the ghosts are dropped.
/// \pre collective; `part` the same on every rank.
/// \post every owned disk lies in a block of this rank; no ghosts; the pair table is history
/// until the next Engine::rebuild.
void migrate(Engine& e, const Partition& part, const Comm& comm);

/// Keeps only the registry bonds that name an owned disk (a bond that left with both its disks
/// is the other ranks' to keep). Local.
void prune_bonds(Engine& e);

}  // namespace bdem
