#pragma once
/// \file particle_store.hpp
/// Structure-of-arrays store of disks: owned particles first, ghosts after.
///
/// A ghost is a byte-exact copy of the state its owning rank holds, so a contact evaluated
/// on two ranks from the same two particles gives the same result on both. The columns and the
/// records that carry a disk are declared in core/particle_fields.hpp.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/particle_fields.hpp"
#include "core/types.hpp"

namespace bdem {

/// Particle state in SI units, one column a field (ParticleColumns).
class ParticleStore : public ParticleColumns {
 public:
  [[nodiscard]] std::size_t size() const { return id.size(); }
  [[nodiscard]] std::size_t n_owned() const { return n_owned_; }
  [[nodiscard]] std::size_t n_ghost() const { return id.size() - n_owned_; }

  /// Appends an owned particle at rest or with the given velocity, spin and rotation, no force,
  /// of type `t0` (ModelParams::types). \pre no ghosts are stored (call drop_ghosts() first).
  void add_owned(Gid gid, double x0, double y0, double r0, double mass, Motion mot, double vx0 = 0.0, double vy0 = 0.0,
                 double w0 = 0.0, double theta0 = 0.0, TypeId t0 = 0);

  /// Appends an owned particle with its full state (forces included). \pre no ghosts stored.
  void add_owned(const ParticleRecord& rec);

  /// Appends a ghost copy of a particle owned elsewhere (shape, mass and kinematics; no
  /// rotation, no force).
  void add_ghost(const GhostRecord& rec) { append(rec); }

  /// Disk k's values of the fields of a record (Record<kState> = ParticleRecord by default).
  template <unsigned R = kState>
  [[nodiscard]] Record<R> record(std::size_t k) const {
    Record<R> q;
    for_each_value(q, [&](auto f, auto& v) { v = (this->*f.column)[k]; });
    return q;
  }

  /// Sets disk k's values of the fields of a record (a ghost's kinematics each step).
  template <unsigned R>
  void assign(std::size_t k, const Record<R>& q) {
    for_each_value(q, [&](auto f, const auto& v) { (this->*f.column)[k] = v; });
  }

  /// Gives disk k (owned or ghost) the radius r0 and mass `mass`, with the inverse mass and
  /// inertia add_owned would give it (a disk growing in a specimen generation). The same call on
  /// an owned disk and its ghost copies keeps them byte-identical.
  void set_size(std::size_t k, double r0, double mass) {
    r[k] = r0;
    m[k] = mass;
    derive_inertia(k);
  }

  /// Removes all ghosts; owned particles keep their order.
  void drop_ghosts() { resize(n_owned_); }

  /// Keeps the owned particles for which keep[i] is true, preserving their order.
  /// \pre no ghosts are stored.
  void compact_owned(const std::vector<std::uint8_t>& keep);

  void reserve(std::size_t n);

  /// Disk k's shear displacement (m) on wall `w` (an index of Engine::walls), nullptr if the
  /// disk holds no contact with it.
  [[nodiscard]] double* wall_slip(std::size_t k, std::size_t w) {
    const auto s = static_cast<WallSlot>(w + 1);
    return wall_a[k] == s ? &wall_us_a[k] : wall_b[k] == s ? &wall_us_b[k] : nullptr;
  }
  [[nodiscard]] const double* wall_slip(std::size_t k, std::size_t w) const {
    return const_cast<ParticleStore*>(this)->wall_slip(k, w);
  }
  /// Disk k's shear displacement on wall w, in a free slot (at 0) if it held none; nullptr if
  /// both slots hold other walls. \pre w < kMaxWalls
  [[nodiscard]] double* take_wall_slot(std::size_t k, std::size_t w) {
    if (double* s = wall_slip(k, w)) return s;
    const auto s = static_cast<WallSlot>(w + 1);
    if (wall_a[k] == 0) {
      wall_a[k] = s;
      wall_us_a[k] = 0.0;
      return &wall_us_a[k];
    }
    if (wall_b[k] == 0) {
      wall_b[k] = s;
      wall_us_b[k] = 0.0;
      return &wall_us_b[k];
    }
    return nullptr;
  }
  /// Frees disk k's slot of wall w (a contact that opened), if it holds one.
  void release_wall_slot(std::size_t k, std::size_t w) {
    const auto s = static_cast<WallSlot>(w + 1);
    if (wall_a[k] == s) {
      wall_a[k] = 0;
      wall_us_a[k] = 0.0;
    }
    if (wall_b[k] == s) {
      wall_b[k] = 0;
      wall_us_b[k] = 0.0;
    }
  }

 private:
  void resize(std::size_t n);
  /// Appends a disk with the record's fields, the other fields 0, then the derived ones.
  template <unsigned R>
  void append(const Record<R>& q) {
    for_each_field([&](auto f) { (this->*f.column).emplace_back(); });
    const std::size_t k = size() - 1;
    assign(k, q);
    derive_inertia(k);
    x_ref[k] = x[k];
    y_ref[k] = y[k];
  }
  /// 1/m and 1/I of disk k from its mass, radius and motion (0 for prescribed motion).
  void derive_inertia(std::size_t k) {
    const bool free = motion[k] == Motion::Free;
    inv_m[k] = free ? 1.0 / m[k] : 0.0;
    inv_I[k] = free ? 2.0 / (m[k] * r[k] * r[k]) : 0.0;
  }
  std::size_t n_owned_ = 0;
};

}  // namespace bdem
