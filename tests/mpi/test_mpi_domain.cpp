// Domain decomposition at several rank counts: ghosts, forces and balance against a serial oracle.
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "mpi_support.hpp"

using namespace bdem;
using namespace bdem::test;

namespace {
ModelParams model_for(double skin) {
  ModelParams m;
  m.dt = 1e-6;
  m.skin = skin;
  m.damping.normal_ratio = 0.1;
  m.bond.Rt = 2e4;
  m.bond.Rs = 3.5e4;
  return m;
}

// Distributes the disk set over the ranks of `comm` and rebuilds.
void distribute(const std::vector<Disk>& disks, Domain& dom, Engine& e, const ModelParams& m) {
  e.configure(m);
  std::vector<double> xs, ys;
  double rmax = 0;
  for (const auto& d : disks) {
    xs.push_back(d.x);
    ys.push_back(d.y);
    rmax = std::max(rmax, d.r);
  }
  dom.initial_partition(xs, ys, 2 * rmax + m.skin);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  for (const auto& d : disks)
    if (dom.owner(d.x, d.y) == rank)
      e.particles.add_owned(d.id, d.x, d.y, d.r, mass_of(d.r), Motion::Free, d.vx, d.vy, d.w);
  dom.rebuild(e);
}
}  // namespace

TEST_CASE("ghosts hold every partner within reach, and forward exchange copies owners exactly", "[mpi][ghost]") {
  const auto disks = disk_set(40, 30, 11);
  const auto m = model_for(0.0008);
  const Comm comm;
  Domain dom(comm, DomainOptions{});
  Engine e;
  distribute(disks, dom, e, m);
  const auto& p = e.particles;
  std::unordered_map<Gid, std::size_t> local;
  for (std::size_t k = 0; k < p.size(); ++k) local[p.id[k]] = k;
  // Every particle is owned by exactly one rank.
  std::int64_t owned = static_cast<std::int64_t>(p.n_owned());
  comm.sum(&owned, 1);
  CHECK(owned == static_cast<std::int64_t>(disks.size()));
  // Oracle: for each owned disk, every disk of the full set within r_a + r_b + skin is local.
  bool complete = true;
  for (std::size_t a = 0; a < p.n_owned(); ++a)
    for (const auto& d : disks) {
      const double dx = d.x - p.x[a], dy = d.y - p.y[a], reach = d.r + p.r[a] + m.skin;
      if (dx * dx + dy * dy < reach * reach && !local.count(d.id)) complete = false;
    }
  CHECK(all_ranks(complete));
  // No ghost is also owned here, and ghosts are byte-exact copies of the full set's state.
  bool exact = true;
  std::unordered_map<Gid, const Disk*> full;
  for (const auto& d : disks) full[d.id] = &d;
  for (std::size_t g = p.n_owned(); g < p.size(); ++g) {
    const Disk& d = *full.at(p.id[g]);
    exact = exact && p.x[g] == d.x && p.y[g] == d.y && p.r[g] == d.r && p.vx[g] == d.vx && p.w[g] == d.w;
  }
  CHECK(all_ranks(exact));
  // Owners change their kinematics; after a forward exchange every ghost shows the new values.
  for (std::size_t k = 0; k < p.n_owned(); ++k) {
    e.particles.vx[k] = static_cast<double>(p.id[k]) * 1e-3;
    e.particles.x[k] += 1e-6 * static_cast<double>(p.id[k] % 7);
  }
  dom.update_ghosts(e);
  bool fresh = true;
  for (std::size_t g = p.n_owned(); g < p.size(); ++g) {
    const Disk& d = *full.at(p.id[g]);
    fresh = fresh && p.vx[g] == static_cast<double>(p.id[g]) * 1e-3 &&
            p.x[g] == d.x + 1e-6 * static_cast<double>(p.id[g] % 7);
  }
  CHECK(all_ranks(fresh));
}

TEST_CASE("forces on owned disks equal the one-rank forces bit for bit", "[mpi][force]") {
  const auto disks = disk_set(40, 30, 12);
  auto m = model_for(0.0008);
  const Comm world;
  Domain dom(world, DomainOptions{});
  Engine e;
  distribute(disks, dom, e, m);
  e.form_bonds(e.touching_pairs());
  e.compute_forces(m.dt, 1);
  // Reference: every rank runs the whole set alone.
  const Comm self(MPI_COMM_SELF);
  Domain dom1(self, DomainOptions{});
  Engine ref;
  ref.configure(m);
  for (const auto& d : disks) ref.particles.add_owned(d.id, d.x, d.y, d.r, mass_of(d.r), Motion::Free, d.vx, d.vy, d.w);
  dom1.rebuild(ref);
  ref.form_bonds(ref.touching_pairs());
  ref.compute_forces(m.dt, 1);
  std::unordered_map<Gid, std::size_t> at;
  for (std::size_t k = 0; k < ref.particles.n_owned(); ++k) at[ref.particles.id[k]] = k;
  bool same = true;
  const auto& p = e.particles;
  for (std::size_t k = 0; k < p.n_owned(); ++k) {
    const std::size_t r = at.at(p.id[k]);
    same = same && p.fx[k] == ref.particles.fx[r] && p.fy[k] == ref.particles.fy[r] && p.tq[k] == ref.particles.tq[r];
  }
  CHECK(all_ranks(same));
  // The bonds formed on all ranks together are the one-rank bonds, each counted once.
  std::int64_t formed = e.counts.bonds_formed;
  world.sum(&formed, 1);
  CHECK(formed == ref.counts.bonds_formed);
  CHECK(formed > 100);  // the set is loose: a few overlaps per hundred disks
}

TEST_CASE("re-partitioning balances a half-empty packing to within 5 %", "[mpi][balance]") {
  const Comm comm;
  // 2,000 disks packed into the left half of a box that walls make twice as wide.
  const auto disks = disk_set(50, 40, 13, 1.0);
  const auto m = model_for(0.0008);
  DomainOptions opt;
  opt.imbalance = 1.0;  // re-partition at every rebuild
  Domain dom(comm, opt);
  Engine e;
  // Lay the grid over a box twice as wide as the packing: an empty half.
  std::vector<Disk> with_far = disks;
  with_far.push_back({999999, 0.75, 0.15, 0.003, 0, 0, 0});
  e.configure(m);
  std::vector<double> xs, ys;
  for (const auto& d : with_far) {
    xs.push_back(d.x);
    ys.push_back(d.y);
  }
  dom.initial_partition(xs, ys, 2 * 0.0039 + m.skin);
  for (const auto& d : with_far)
    if (dom.owner(d.x, d.y) == comm.rank())
      e.particles.add_owned(d.id, d.x, d.y, d.r, mass_of(d.r), Motion::Free, d.vx, d.vy, d.w);
  dom.rebuild(e);  // imbalance measured, re-partitioned, migrated
  dom.rebuild(e);  // measured again after migration
  std::int64_t n = static_cast<std::int64_t>(e.particles.n_owned()), tot = n;
  comm.sum(&tot, 1);
  const double mx = comm.max(static_cast<double>(n));
  const double ratio = mx * comm.size() / static_cast<double>(tot);
  CAPTURE(ratio, comm.size());
  CHECK(tot == static_cast<std::int64_t>(with_far.size()));
  CHECK(ratio <= 1.05);
  CHECK(dom.last_imbalance() == Approx(ratio));
}
