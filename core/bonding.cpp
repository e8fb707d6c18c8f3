// Forming cement bonds on pairs of the pair table (Engine::form_bonds, form_touching_bonds).
#include <stdexcept>
#include <string>
#include <vector>

#include "core/engine.hpp"
#include "core/geometry.hpp"

namespace bdem {

std::int64_t Engine::form_bonds(const std::vector<PairKey>& keys) {
  const auto& p = particles;
  std::vector<PairKey> local;
  local.reserve(keys.size());
  for (const auto& k : keys)
    if (contacts.find(p, k) >= 0) local.push_back(k);
  const auto added = bonds.add(std::move(local));
  std::int64_t owned = 0;
  const std::size_t n_owned = p.n_owned();
  for (const auto& k : added) {
    const auto row = contacts.find(p, k);
    if (row < 0)
      throw std::runtime_error("bond " + std::to_string(k.lo) + "-" + std::to_string(k.hi) +
                               ": the two particles are not within reach of each other");
    contacts.flags[static_cast<std::size_t>(row)] |= ContactStore::kBonded;
    if (contacts.i[static_cast<std::size_t>(row)] < n_owned) ++owned;
  }
  counts.bonds_formed += owned;
  return owned;
}

namespace {
/// Whether row k's disks touch (core/geometry.hpp, touching).
bool row_touching(const ParticleStore& p, const ContactStore& c, std::size_t k) {
  const Index i = c.i[k], j = c.j[k];
  return touching(separation(p.x[i], p.y[i], p.x[j], p.y[j]), p.r[i] + p.r[j]);
}
}  // namespace

std::int64_t Engine::form_touching_bonds() {
  const auto& p = particles;
  auto& c = contacts;
  // Rows are in key order, so the new keys come sorted and unique.
  std::size_t m = 0;
  for (std::size_t k = 0; k < c.size(); ++k)
    if (row_touching(p, c, k) && !bonds.known(c.key(p, k))) ++m;
  std::vector<PairKey> added;
  added.reserve(m);
  std::int64_t owned = 0;
  const std::size_t n_owned = p.n_owned();
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (!row_touching(p, c, k)) continue;
    const PairKey key = c.key(p, k);
    if (bonds.known(key)) continue;
    added.push_back(key);
    c.flags[k] |= ContactStore::kBonded;
    if (c.i[k] < n_owned) ++owned;
  }
  bonds.add_sorted(std::move(added));
  counts.bonds_formed += owned;
  return owned;
}

std::vector<PairKey> Engine::touching_pairs() const {
  std::vector<PairKey> out;
  const auto& p = particles;
  const auto& c = contacts;
  for (std::size_t k = 0; k < c.size(); ++k)
    if (row_touching(p, c, k)) out.push_back(c.key(p, k));
  return out;
}

}  // namespace bdem
