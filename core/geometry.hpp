#pragma once
/// \file geometry.hpp
/// Pair and wall kinematics, written once over a lane type V (core/lanes.hpp) for every user:
/// the pair loops at one and eight lanes, the network bound, bonding and the measures.
///
/// Conventions (docs/model.md, "Kinematics and sign conventions"): a pair is (i, j), i the lower
/// id; n = (x_j - x_i)/|x_j - x_i| and s = (-n_y, n_x); the overlap u_n = r_i + r_j - d (> 0
/// compression); the shear rate v_s = (v_j - v_i)·s - (omega_i r_i + omega_j r_j); the force on
/// j is F_n n - F_s s, on i its opposite. A wall is the line through p with unit normal n into
/// the particles; a disk overlaps it by r - (x - p)·n.
#include "core/lanes.hpp"
#include "core/walls.hpp"

namespace bdem {

/// Separation of two disk centres: (dx, dy) = x_j - x_i, m, and d2 = dx^2 + dy^2, m^2.
template <class V>
struct SeparationOf {
  V dx, dy, d2;
};

template <class V>
SeparationOf<V> separation(const V& xi, const V& yi, const V& xj, const V& yj) {
  const V dx = xj - xi, dy = yj - yi;
  return {dx, dy, dx * dx + dy * dy};
}

/// Whether two disks whose radii add up to rsum are apart, d^2 >= rsum^2; a NaN separation is
/// not apart (the pair loops then evaluate the pair, and the NaN reaches its forces).
template <class V>
lane::MaskOf<V> apart(const SeparationOf<V>& s, const V& rsum) {
  return s.d2 >= rsum * rsum;
}

/// Whether two disks whose radii add up to rsum touch, d^2 < rsum^2; a NaN separation does not.
template <class V>
lane::MaskOf<V> touching(const SeparationOf<V>& s, const V& rsum) {
  return s.d2 < rsum * rsum;
}

/// The frame of a pair: its distance d (m), unit normal n from i to j, and overlap u_n (m, > 0
/// compression).
template <class V>
struct ContactFrameOf {
  V d, nx, ny, un;
};

template <class V>
ContactFrameOf<V> contact_frame(const SeparationOf<V>& s, const V& rsum) {
  const V d = lane::sqrt(s.d2);
  return {d, s.dx / d, s.dy / d, rsum - d};
}

/// The velocity of j relative to i, (dvx, dvy) = v_j - v_i, m/s.
template <class V>
struct RelativeMotionOf {
  V dvx, dvy;
};

/// Shear rate v_s = (v_j - v_i)·s - (omega_i r_i + omega_j r_j), m/s, in the frame `f`, from the
/// relative velocity `m`, the disks' spins w (rad/s, counter-clockwise) and radii r (m).
template <class V>
V shear_rate(const ContactFrameOf<V>& f, const RelativeMotionOf<V>& m, const V& wi, const V& ri, const V& wj,
             const V& rj) {
  return -m.dvx * f.ny + m.dvy * f.nx - (wi * ri + wj * rj);
}

/// Closing rate d(u_n)/dt = -(v_j - v_i)·n, m/s (> 0 approaching).
template <class V>
V closing_rate(const ContactFrameOf<V>& f, const RelativeMotionOf<V>& m) {
  return -(m.dvx * f.nx + m.dvy * f.ny);
}

/// What the contact laws take of a pair's motion.
template <class V>
struct PairKinematicsOf {
  V un;  ///< overlap u_n, m (> 0 compression, < 0 a gap: tension while bonded)
  V vn;  ///< closing rate d(u_n)/dt, m/s, for the normal dashpot
  V vs;  ///< shear rate, m/s, for the shear dashpot
};
using PairKinematics = PairKinematicsOf<double>;

/// Force of one contact in its local frame, N.
template <class V>
struct PairForceOf {
  V fn = 0.0;  ///< normal force, > 0 compression
  V fs = 0.0;  ///< shear force
};
using PairForce = PairForceOf<double>;

/// A force in the plane, N.
template <class V>
struct Force2Of {
  V x, y;
};

/// The force of a contact on j, F_n n - F_s s: (F_n n_x + F_s n_y, F_n n_y - F_s n_x).
template <class V>
Force2Of<V> force_on_j(const PairForceOf<V>& f, const ContactFrameOf<V>& fr) {
  return {f.fn * fr.nx + f.fs * fr.ny, f.fn * fr.ny - f.fs * fr.nx};
}

/// Distance of (x, y) from a wall's line along its normal, (x - p)·n, m (> 0 on the particles'
/// side).
inline double wall_distance(const Wall& w, double x, double y) { return (x - w.px) * w.nx + (y - w.py) * w.ny; }

/// Overlap of a disk of radius r at (x, y) with a wall, r - (x - p)·n, m (> 0 in contact).
inline double wall_overlap(const Wall& w, double x, double y, double r) { return r - wall_distance(w, x, y); }

/// Rate at which a disk moving at (vx, vy) closes on a wall, d(overlap)/dt = -(v - v_w)·n, m/s.
inline double wall_closing_rate(const Wall& w, double vx, double vy) {
  return -((vx - w.vx) * w.nx + (vy - w.vy) * w.ny);
}

}  // namespace bdem
