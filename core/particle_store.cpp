#include "core/particle_store.hpp"

#include <cassert>
#include <stdexcept>

namespace bdem {

void ParticleStore::push(Gid gid, double x0, double y0, double r0, double mass, Motion mot, double vx0, double vy0,
                         double w0, double theta0) {
  id.push_back(gid);
  r.push_back(r0);
  x.push_back(x0);
  y.push_back(y0);
  vx.push_back(vx0);
  vy.push_back(vy0);
  w.push_back(w0);
  theta.push_back(theta0);
  m.push_back(mass);
  const bool free = mot == Motion::Free;
  inv_m.push_back(free ? 1.0 / mass : 0.0);
  inv_I.push_back(free ? 2.0 / (mass * r0 * r0) : 0.0);
  motion.push_back(mot);
  fx.push_back(0.0);
  fy.push_back(0.0);
  tq.push_back(0.0);
  x_ref.push_back(x0);
  y_ref.push_back(y0);
}

void ParticleStore::add_owned(Gid gid, double x0, double y0, double r0, double mass, Motion mot, double vx0, double vy0,
                              double w0, double theta0) {
  if (n_ghost() != 0) throw std::logic_error("ParticleStore::add_owned with ghosts present");
  push(gid, x0, y0, r0, mass, mot, vx0, vy0, w0, theta0);
  ++n_owned_;
}

void ParticleStore::add_owned(const ParticleRecord& q) {
  add_owned(q.id, q.x, q.y, q.r, q.m, q.motion, q.vx, q.vy, q.w, q.theta);
  const std::size_t k = n_owned_ - 1;
  fx[k] = q.fx;
  fy[k] = q.fy;
  tq[k] = q.tq;
}

void ParticleStore::add_ghost(Gid gid, double x0, double y0, double r0, double mass, Motion mot, double vx0, double vy0,
                              double w0) {
  push(gid, x0, y0, r0, mass, mot, vx0, vy0, w0, 0.0);
}

void ParticleStore::reserve(std::size_t n) {
  for (auto* v : {&r, &x, &y, &vx, &vy, &w, &theta, &m, &inv_m, &inv_I, &fx, &fy, &tq, &x_ref, &y_ref}) v->reserve(n);
  id.reserve(n);
  motion.reserve(n);
}

void ParticleStore::resize(std::size_t n) {
  for (auto* v : {&r, &x, &y, &vx, &vy, &w, &theta, &m, &inv_m, &inv_I, &fx, &fy, &tq, &x_ref, &y_ref}) v->resize(n);
  id.resize(n);
  motion.resize(n);
}

void ParticleStore::compact_owned(const std::vector<std::uint8_t>& keep) {
  if (n_ghost() != 0) throw std::logic_error("ParticleStore::compact_owned with ghosts present");
  assert(keep.size() == n_owned_);
  std::size_t k = 0;
  for (std::size_t i = 0; i < n_owned_; ++i) {
    if (!keep[i]) continue;
    if (k != i) {
      id[k] = id[i];
      motion[k] = motion[i];
      for (auto* v : {&r, &x, &y, &vx, &vy, &w, &theta, &m, &inv_m, &inv_I, &fx, &fy, &tq, &x_ref, &y_ref})
        (*v)[k] = (*v)[i];
    }
    ++k;
  }
  n_owned_ = k;
  resize(k);
}

}  // namespace bdem
