#pragma once
/// \file ghosts.hpp
/// The ghost layer: copies of other ranks' disks within the interaction range of this rank.
///
/// The plan (export lists) is built at each neighbour-list rebuild: an owned disk is exported
/// to every other rank owning a block within the halo h = 2 r_max + skin of it, with its shape
/// and kinematics, and ghosts arrive in rank order. Every step, forward() refreshes the ghosts'
/// positions, velocities and spins from their owners along the same lists, point to point with
/// the ranks of the plan only. No force is sent back: a pair that spans two ranks is evaluated
/// on both from byte-identical inputs.
#include <vector>

#include "core/engine.hpp"
#include "parallel/comm.hpp"
#include "parallel/partition.hpp"

namespace bdem {

class GhostExchange {
 public:
  /// Builds the plan and appends the ghosts to the engine's particles.
  /// \param halo interaction range h, m
  /// \pre collective; no ghosts held; `part` the same on every rank.
  /// \post the ghosts of every rank's exports are held, in rank order.
  void build(Engine& e, const Partition& part, double halo, const Comm& comm);

  /// Refreshes the ghosts' positions, velocities and spins from their owners.
  /// \pre collective; build() was called since the owned disks last changed.
  /// \post every ghost's kinematics equal its owner's, bit for bit.
  void forward(Engine& e, const Comm& comm);

 private:
  std::vector<std::vector<Index>> send_;  // per rank: owned indices to copy there
  std::vector<int> send_count_, recv_count_;
  std::vector<GhostKinematics> out_buf_, in_buf_;
};

}  // namespace bdem
