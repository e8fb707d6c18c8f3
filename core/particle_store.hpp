#pragma once
/// \file particle_store.hpp
/// Structure-of-arrays store of disks: owned particles first, ghosts after.
///
/// A ghost is a byte-exact copy of the state its owning rank holds, so a contact evaluated
/// on two ranks from the same two particles gives the same result on both.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/types.hpp"

namespace bdem {

/// How a disk moves.
enum class Motion : std::uint8_t {
  Free = 0,        ///< integrated from its forces
  Prescribed = 1,  ///< velocity and spin held at their given values (0 for a fixed disk)
};

/// The full state of one disk, as it travels between ranks and into checkpoints.
struct ParticleRecord {
  Gid id;
  double r, x, y, vx, vy, w, theta, m, fx, fy, tq;
  Motion motion;
};

/// The part of a disk's state a ghost copy needs, refreshed every step.
struct GhostKinematics {
  double x, y, vx, vy, w;
};

/// Particle state in SI units. Angles in rad, counter-clockwise positive; torque about +z.
class ParticleStore {
 public:
  // Identity and shape.
  std::vector<Gid> id;
  std::vector<double> r;  ///< radius, m
  // Kinematics.
  std::vector<double> x, y;    ///< centre, m
  std::vector<double> vx, vy;  ///< velocity, m/s
  std::vector<double> w;       ///< spin omega, rad/s
  std::vector<double> theta;   ///< accumulated rotation, rad
  // Inertia: 0 for prescribed motion, so that integration leaves velocity unchanged.
  std::vector<double> m;      ///< mass rho*pi*r^2*t, kg (also for prescribed disks)
  std::vector<double> inv_m;  ///< 1/m, or 0
  std::vector<double> inv_I;  ///< 1/(m r^2/2), or 0
  std::vector<Motion> motion;
  // Net force and torque of the last evaluation (before local damping), N and N m.
  std::vector<double> fx, fy, tq;
  // Position at the last neighbour rebuild (owned only), for the Verlet-skin criterion.
  std::vector<double> x_ref, y_ref;

  [[nodiscard]] std::size_t size() const { return id.size(); }
  [[nodiscard]] std::size_t n_owned() const { return n_owned_; }
  [[nodiscard]] std::size_t n_ghost() const { return id.size() - n_owned_; }

  /// Appends an owned particle. \pre no ghosts are stored (call drop_ghosts() first).
  void add_owned(Gid gid, double x0, double y0, double r0, double mass, Motion mot, double vx0 = 0.0, double vy0 = 0.0,
                 double w0 = 0.0, double theta0 = 0.0);

  /// Appends an owned particle with its full state (forces included). \pre no ghosts stored.
  void add_owned(const ParticleRecord& rec);
  /// Full state of particle k.
  [[nodiscard]] ParticleRecord record(std::size_t k) const {
    return {id[k], r[k], x[k], y[k], vx[k], vy[k], w[k], theta[k], m[k], fx[k], fy[k], tq[k], motion[k]};
  }

  /// Appends a ghost copy of a particle owned elsewhere (kinematics and shape only).
  void add_ghost(Gid gid, double x0, double y0, double r0, double mass, Motion mot, double vx0, double vy0, double w0);

  /// Gives disk k (owned or ghost) the radius r0 and mass `mass`, with the inverse mass and
  /// inertia add_owned would give it (a disk growing in a specimen generation). The same call on
  /// an owned disk and its ghost copies keeps them byte-identical.
  void set_size(std::size_t k, double r0, double mass) {
    r[k] = r0;
    m[k] = mass;
    const bool free = motion[k] == Motion::Free;
    inv_m[k] = free ? 1.0 / mass : 0.0;
    inv_I[k] = free ? 2.0 / (mass * r0 * r0) : 0.0;
  }

  /// Removes all ghosts; owned particles keep their order.
  void drop_ghosts() { resize(n_owned_); }

  /// Keeps the owned particles for which keep[i] is true, preserving their order.
  /// \pre no ghosts are stored.
  void compact_owned(const std::vector<std::uint8_t>& keep);

  void reserve(std::size_t n);

 private:
  void resize(std::size_t n);
  void push(Gid gid, double x0, double y0, double r0, double mass, Motion mot, double vx0, double vy0, double w0,
            double theta0);
  std::size_t n_owned_ = 0;
};

}  // namespace bdem
