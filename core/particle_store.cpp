#include "core/particle_store.hpp"

#include <cassert>
#include <stdexcept>

namespace bdem {

void ParticleStore::add_owned(Gid gid, double x0, double y0, double r0, double mass, Motion mot, double vx0, double vy0,
                              double w0, double theta0, TypeId t0) {
  ParticleRecord q{};
  get<&ParticleStore::id>(q) = gid;
  get<&ParticleStore::x>(q) = x0;
  get<&ParticleStore::y>(q) = y0;
  get<&ParticleStore::r>(q) = r0;
  get<&ParticleStore::m>(q) = mass;
  get<&ParticleStore::motion>(q) = mot;
  get<&ParticleStore::vx>(q) = vx0;
  get<&ParticleStore::vy>(q) = vy0;
  get<&ParticleStore::w>(q) = w0;
  get<&ParticleStore::theta>(q) = theta0;
  get<&ParticleStore::type>(q) = t0;
  add_owned(q);
}

void ParticleStore::add_owned(const ParticleRecord& q) {
  if (n_ghost() != 0) throw std::logic_error("ParticleStore::add_owned with ghosts present");
  append(q);
  ++n_owned_;
}

void ParticleStore::reserve(std::size_t n) {
  for_each_field([&](auto f) { (this->*f.column).reserve(n); });
}

void ParticleStore::resize(std::size_t n) {
  for_each_field([&](auto f) { (this->*f.column).resize(n); });
}

void ParticleStore::compact_owned(const std::vector<std::uint8_t>& keep) {
  if (n_ghost() != 0) throw std::logic_error("ParticleStore::compact_owned with ghosts present");
  assert(keep.size() == n_owned_);
  std::size_t k = 0;
  for (std::size_t i = 0; i < n_owned_; ++i) {
    if (!keep[i]) continue;
    if (k != i) for_each_field([&](auto f) { (this->*f.column)[k] = (this->*f.column)[i]; });
    ++k;
  }
  n_owned_ = k;
  resize(k);
}

}  // namespace bdem
