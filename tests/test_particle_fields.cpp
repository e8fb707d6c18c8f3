// The particle store's records follow the field declarations (core/particle_fields.hpp): a disk's
// full state goes out and comes back bit for bit, a ghost is built from its ghost fields with the
// rest zero or derived, the per-step refresh touches the kinematics only, and a compaction moves
// every column alike.
#include <bit>
#include <catch2/catch.hpp>
#include <cstdint>
#include <vector>

#include "core/particle_store.hpp"

using namespace bdem;

namespace {

/// Disk k's value of every column, as bits, in declaration order.
std::vector<std::uint64_t> column_bits(const ParticleStore& p, std::size_t k) {
  std::vector<std::uint64_t> bits;
  for_each_field([&](auto f) {
    const auto v = (p.*f.column)[k];
    if constexpr (std::is_same_v<decltype(v), const double>)
      bits.push_back(std::bit_cast<std::uint64_t>(v));
    else
      bits.push_back(static_cast<std::uint64_t>(v));
  });
  return bits;
}

ParticleStore three_disks() {
  ParticleStore p;
  p.add_owned(7, 0.1, 0.2, 0.003, 2.5e-4, Motion::Free, 0.5, -0.25, 3.0, -0.0);
  p.add_owned(3, 0.4, 0.1, 0.002, 1.1e-4, Motion::Prescribed, 0.0, 1.0, 0.0, 1.5);
  p.add_owned(9, 0.7, 0.3, 0.004, 4.4e-4, Motion::Free);
  for (std::size_t k = 0; k < p.size(); ++k) {
    p.fx[k] = 1.0 + static_cast<double>(k);
    p.fy[k] = -2.0;
    p.tq[k] = 1e-3 * static_cast<double>(k);
  }
  return p;
}

}  // namespace

TEST_CASE("a disk's record carries every state field and comes back bit for bit", "[cells][fields]") {
  const ParticleStore p = three_disks();
  ParticleStore q;
  for (std::size_t k = 0; k < p.size(); ++k) q.add_owned(p.record(k));
  REQUIRE(q.n_owned() == 3);
  for (std::size_t k = 0; k < p.size(); ++k) CHECK(column_bits(q, k) == column_bits(p, k));
  // The derived columns: 1/m and 1/I of a free disk, 0 for prescribed motion; the reference
  // position of the skin criterion at the centre.
  CHECK(q.inv_m[0] == 1.0 / 2.5e-4);
  CHECK(q.inv_I[0] == 2.0 / (2.5e-4 * 0.003 * 0.003));
  CHECK(q.inv_m[1] == 0.0);
  CHECK(q.inv_I[1] == 0.0);
  CHECK(q.x_ref[2] == q.x[2]);
  CHECK(q.y_ref[2] == q.y[2]);
  CHECK(std::signbit(q.theta[0]));  // a -0 rotation keeps its sign
}

TEST_CASE("a ghost holds its ghost fields; the refresh sets its kinematics only", "[cells][fields]") {
  ParticleStore p = three_disks();
  p.add_ghost(p.record<kGhost>(0));
  REQUIRE(p.n_ghost() == 1);
  const std::size_t g = 3;
  CHECK(p.id[g] == 7);
  CHECK(p.r[g] == p.r[0]);
  CHECK(p.m[g] == p.m[0]);
  CHECK(p.inv_I[g] == p.inv_I[0]);
  CHECK(p.vx[g] == p.vx[0]);
  CHECK(p.w[g] == p.w[0]);
  CHECK(p.fx[g] == 0.0);  // no force and no rotation travel with a ghost
  CHECK(p.tq[g] == 0.0);
  CHECK(!std::signbit(p.theta[g]));
  // Kinematics from disk 1 (as if its owner had moved it): x, y, vx, vy, w change; the rest not.
  p.assign(g, p.record<kKinematics>(1));
  CHECK(p.x[g] == p.x[1]);
  CHECK(p.y[g] == p.y[1]);
  CHECK(p.vy[g] == p.vy[1]);
  CHECK(p.w[g] == p.w[1]);
  CHECK(p.id[g] == 7);
  CHECK(p.r[g] == p.r[0]);
  CHECK(p.x_ref[g] == p.x[0]);
}

TEST_CASE("compacting the owned disks moves every column alike", "[cells][fields]") {
  ParticleStore p = three_disks();
  const auto last = column_bits(p, 2);
  p.compact_owned({1, 0, 1});
  REQUIRE(p.n_owned() == 2);
  CHECK(p.id[0] == 7);
  CHECK(column_bits(p, 1) == last);
}
