#pragma once
/// \file walls.hpp
/// Rigid straight walls (infinite lines), frictionless or frictional.
///
/// A wall is the line through `(px, py)` with unit normal `(nx, ny)` pointing into the space the
/// particles occupy. A disk overlaps it by `r - (x - p)·n`; the wall pushes it with force
/// `kn * overlap` (plus the normal dashpot, if any) along `n`. A frictional wall (mu > 0) adds a
/// shear spring ks with Coulomb's limit mu F_n along the wall (core/laws/wall.hpp), whose
/// displacement each disk keeps in its wall slots (ParticleColumns::wall_a).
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
  double ks = 0;          ///< shear stiffness of a frictional wall, N/m
  double mu = 0;          ///< friction coefficient; 0: frictionless (ks unused)
  double moved = 0;       ///< distance travelled since the last neighbour rebuild, m

  // Results of the last force evaluation: exact sums of the forces the particles exert on the
  // wall (N) and the number of particles touching it.
  ExactSum force_x, force_y;
  std::int64_t contacts = 0;
  /// Sum of the normal dashpot coefficients c = 2 beta sqrt(kn m) of the disks touching the wall,
  /// N s/m (zero without a normal dashpot): how much more the wall's force grows per m/s of its
  /// own speed, which a stress servo must account for (drivers/servo.hpp).
  ExactSum dashpot;
  /// Sum over the disks touching the wall of their velocity along its inward normal, m/s (> 0:
  /// moving away from the wall), at the half step the forces were evaluated with.
  ExactSum contact_speed;
  /// Smallest gap between the wall and an owned candidate's surface, m (negative: overlap);
  /// +infinity when no particle is within reach.
  double min_gap = 0;
  /// Owned particles within reach at the last rebuild.
  std::vector<Index> candidates;

  /// Whether the wall resists sliding along it.
  [[nodiscard]] bool frictional() const { return mu > 0.0; }
};

/// A wall named `name` through (px, py) with unit normal (nx, ny) into the particles, moving at
/// (vx, vy) m/s, of normal stiffness kn N/m.
inline Wall plane_wall(const char* name, double px, double py, double nx, double ny, double vx, double vy, double kn) {
  Wall w;
  w.name = name;
  w.px = px;
  w.py = py;
  w.nx = nx;
  w.ny = ny;
  w.vx = vx;
  w.vy = vy;
  w.kn = kn;
  return w;
}

/// Axis-aligned box of four walls (normals +x, -x, +y, -y), the usual specimen boundary.
struct WallBox {
  int left = -1, right = -1, bottom = -1, top = -1;  ///< wall indices, -1 if absent
  [[nodiscard]] bool complete() const { return left >= 0 && right >= 0 && bottom >= 0 && top >= 0; }
};

inline WallBox find_wall_box(const std::vector<Wall>& walls) {
  WallBox b;
  for (int k = 0; k < static_cast<int>(walls.size()); ++k) {
    const auto& w = walls[static_cast<std::size_t>(k)];
    if (w.nx == 1.0 && w.ny == 0.0) b.left = k;
    if (w.nx == -1.0 && w.ny == 0.0) b.right = k;
    if (w.nx == 0.0 && w.ny == 1.0) b.bottom = k;
    if (w.nx == 0.0 && w.ny == -1.0) b.top = k;
  }
  return b;
}

}  // namespace bdem
