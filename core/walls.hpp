#pragma once
/// \file walls.hpp
/// Rigid, frictionless straight walls (infinite lines).
///
/// A wall is the line through `(px, py)` with unit normal `(nx, ny)` pointing into the space the
/// particles occupy. A disk overlaps it by `r - (x - p)·n`; the wall pushes it with force
/// `kn * overlap` (plus the normal dashpot, if any) along `n`.
#include <string>
#include <vector>

#include "core/exact_sum.hpp"
#include "core/types.hpp"

namespace bdem {

struct Wall {
  std::string name;
  double px = 0, py = 0;  ///< a point of the line, m
  double nx = 0, ny = 1;  ///< unit normal, into the particles
  double vx = 0, vy = 0;  ///< prescribed velocity, m/s
  double kn = 0;          ///< normal stiffness, N/m
  double moved = 0;       ///< distance travelled since the last neighbour rebuild, m

  // Results of the last force evaluation: exact sums of the forces the particles exert on the
  // wall (N), the number of particles touching it and the sum of their contact stiffnesses.
  ExactSum force_x, force_y;
  std::int64_t contacts = 0;
  /// Smallest gap between the wall and an owned candidate's surface, m (negative: overlap);
  /// +infinity when no particle is within reach.
  double min_gap = 0;
  /// Owned particles within reach at the last rebuild.
  std::vector<Index> candidates;
};

}  // namespace bdem
