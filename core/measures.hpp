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
#include <algorithm>
#include <array>
#include <vector>

#include "core/engine.hpp"
#include "core/exact_sum.hpp"
#include "core/geometry.hpp"
#include "core/laws/wall.hpp"

namespace bdem {

/// Partial sums of sum_c f_i l_j, components xx, xy, yx, yy (N m), over this rank's contacts.
inline std::array<ExactSum, 4> love_weber_sums(const Engine& e) {
  std::array<ExactSum, 4> s;
  const auto& p = e.particles;
  const auto& c = e.contacts;
  const std::size_t n = p.n_owned();
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (c.i[k] >= n || (c.fxj[k] == 0.0 && c.fyj[k] == 0.0)) continue;
    const Index i = c.i[k], j = c.j[k];
    const SeparationOf<double> l = separation(p.x[i], p.y[i], p.x[j], p.y[j]);
    s[0].add(c.fxj[k] * l.dx);
    s[1].add(c.fxj[k] * l.dy);
    s[2].add(c.fyj[k] * l.dx);
    s[3].add(c.fyj[k] * l.dy);
  }
  for (std::size_t wi = 0; wi < e.walls.size(); ++wi) {
    const Wall& w = e.walls[wi];
    const WallLaw law(w, e.model.damping);
    for (const Index k : w.candidates) {
      const double dist = wall_distance(w, p.x[k], p.y[k]);
      const double ov = p.r[k] - dist;
      if (ov <= 0.0) continue;
      const double f = law.spring(ov);  // the dashpot vanishes at equilibrium
      double fx = f * w.nx, fy = f * w.ny;
      const double lx = dist * w.nx, ly = dist * w.ny;
      if (law.mu > 0.0) {
        // The shear spring's force k_s u_s (at its limit after a slide), F_n n - F_s s on the disk.
        const double* us = p.wall_slip(k, wi);
        const double fs = us ? law.ks * *us : 0.0;
        fx += fs * w.ny;
        fy -= fs * w.nx;
      }
      s[0].add(fx * lx);
      s[1].add(fx * ly);
      s[2].add(fy * lx);
      s[3].add(fy * ly);
    }
  }
  return s;
}

}  // namespace bdem

namespace bdem {

/// The homogeneous deformation of a box of four walls as they move now: v_a(x) = v0 +
/// diag(exx, eyy) (x - x0) about the box centre x0, with v0 the mean velocity of each pair of
/// facing walls and exx = (v_right - v_left) / (x_right - x_left), eyy likewise (1/s, > 0:
/// extension). With each pair servo-controlled about a fixed centre (drivers/servo.hpp) v0 is
/// zero, so the field carries only the imposed strain rates.
/// \pre box.complete()
inline DampingFrame box_affine_field(const std::vector<Wall>& walls, const WallBox& box) {
  const Wall& l = walls[static_cast<std::size_t>(box.left)];
  const Wall& r = walls[static_cast<std::size_t>(box.right)];
  const Wall& b = walls[static_cast<std::size_t>(box.bottom)];
  const Wall& t = walls[static_cast<std::size_t>(box.top)];
  DampingFrame f;
  f.on = true;
  f.x0 = 0.5 * (l.px + r.px);
  f.y0 = 0.5 * (b.py + t.py);
  f.vx0 = 0.5 * (l.vx + r.vx);
  f.vy0 = 0.5 * (b.vy + t.vy);
  f.exx = (r.vx - l.vx) / (r.px - l.px);
  f.eyy = (t.vy - b.vy) / (t.py - b.py);
  return f;
}

/// Partial sums, over this rank's owned disks, that split the kinetic energy about an affine
/// field v_a (a DampingFrame): v = v_a(x) + V + dv with V the mass-weighted mean of v - v_a, so
/// that sum m dv = 0 and
///   (1/2) sum m |v - v_a|^2 = (1/2) M |V|^2 + (1/2) sum m |dv|^2.
/// Rotation is not part of the affine field and counts with the fluctuations.
struct AffineEnergySums {
  ExactSum mass;      ///< M = sum m, kg
  ExactSum mx, my;    ///< sum m x, sum m y, kg m
  ExactSum px, py;    ///< sum m v, kg m/s
  ExactSum relative;  ///< sum (1/2) m |v - v_a|^2 + (1/2) I omega^2, J
  ExactSum affine;    ///< sum (1/2) m |v_a(x)|^2, J
  /// Every sum, for a reduction over ranks.
  [[nodiscard]] std::array<ExactSum*, 7> fields() { return {&mass, &mx, &my, &px, &py, &relative, &affine}; }
};

/// The kinetic energies of an affine field, of the mean motion about it and of the fluctuations,
/// from sums reduced over every disk (J; the mean velocity V in m/s).
struct AffineEnergy {
  double affine = 0;      ///< (1/2) sum m |v_a(x)|^2: the imposed deformation's
  double mean = 0;        ///< (1/2) M |V|^2: the specimen moving as a whole relative to v_a
  double fluct = 0;       ///< (1/2) sum m |dv|^2 + (1/2) sum I omega^2: the fluctuations
  double vx = 0, vy = 0;  ///< the mass centre's velocity (sum m v / M), m/s
  double cx = 0, cy = 0;  ///< the mass centre, m
};

inline AffineEnergySums affine_energy_sums(const Engine& e, const DampingFrame& f) {
  AffineEnergySums s;
  const auto& p = e.particles;
  for (std::size_t k = 0; k < p.n_owned(); ++k) {
    const double m = p.m[k];
    const double ax = f.vx0 + f.exx * (p.x[k] - f.x0), ay = f.vy0 + f.eyy * (p.y[k] - f.y0);
    const double ux = p.vx[k] - ax, uy = p.vy[k] - ay;
    s.mass.add(m);
    s.mx.add(m * p.x[k]);
    s.my.add(m * p.y[k]);
    s.px.add(m * p.vx[k]);
    s.py.add(m * p.vy[k]);
    s.relative.add(0.5 * m * (ux * ux + uy * uy) + 0.25 * m * p.r[k] * p.r[k] * p.w[k] * p.w[k]);
    s.affine.add(0.5 * m * (ax * ax + ay * ay));
  }
  return s;
}

/// \pre s holds the sums over every disk (reduced over ranks), about the field f
inline AffineEnergy affine_energy(const AffineEnergySums& s, const DampingFrame& f) {
  AffineEnergy a;
  const double mass = s.mass.value();
  if (!(mass > 0)) return a;
  a.cx = s.mx.value() / mass;
  a.cy = s.my.value() / mass;
  a.vx = s.px.value() / mass;
  a.vy = s.py.value() / mass;
  // The field is linear, so sum m v_a(x) = M v_a(x_cm): V = v_cm - v_a(x_cm).
  const double ux = a.vx - (f.vx0 + f.exx * (a.cx - f.x0)), uy = a.vy - (f.vy0 + f.eyy * (a.cy - f.y0));
  a.affine = s.affine.value();
  a.mean = 0.5 * mass * (ux * ux + uy * uy);
  a.fluct = std::max(0.0, s.relative.value() - a.mean);
  return a;
}

}  // namespace bdem
