#pragma once
/// \file measures.hpp
/// Macroscopic measures of a specimen (docs/physics.md §5), as rank-local exact partial sums.
///
/// Stresses are positive in compression (the geomechanics convention): the Love-Weber average
/// sigma_ij = 1/(A t) sum_c f_i l_j over pair contacts (f the force on the higher-id disk, l the
/// branch vector from the lower-id centre to the higher-id centre) and wall contacts (f the wall's
/// force on the disk, l from the contact point on the wall to the disk centre). A is the area
/// inside the walls and t the disk thickness. Each pair is summed by the owner of its lower id,
/// each wall contact by the owner of the disk, so partial sums add up over ranks exactly.
#include <array>

#include "core/engine.hpp"
#include "core/exact_sum.hpp"

namespace bdem {

/// Partial sums of sum_c f_i l_j, components xx, xy, yx, yy (N m), over this rank's contacts.
inline std::array<ExactSum, 4> love_weber_sums(const Engine& e) {
  std::array<ExactSum, 4> s;
  const auto& p = e.particles;
  const auto& c = e.contacts;
  const std::size_t n = p.n_owned();
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (c.i[k] >= n || (c.fxj[k] == 0.0 && c.fyj[k] == 0.0)) continue;
    const double lx = p.x[c.j[k]] - p.x[c.i[k]], ly = p.y[c.j[k]] - p.y[c.i[k]];
    s[0].add(c.fxj[k] * lx);
    s[1].add(c.fxj[k] * ly);
    s[2].add(c.fyj[k] * lx);
    s[3].add(c.fyj[k] * ly);
  }
  for (const auto& w : e.walls)
    for (const Index k : w.candidates) {
      const double dist = (p.x[k] - w.px) * w.nx + (p.y[k] - w.py) * w.ny;
      const double ov = p.r[k] - dist;
      if (ov <= 0.0) continue;
      const double f = w.kn * ov;  // elastic part: the dashpot vanishes at equilibrium
      const double fx = f * w.nx, fy = f * w.ny, lx = dist * w.nx, ly = dist * w.ny;
      s[0].add(fx * lx);
      s[1].add(fx * ly);
      s[2].add(fy * lx);
      s[3].add(fy * ly);
    }
  return s;
}

}  // namespace bdem
