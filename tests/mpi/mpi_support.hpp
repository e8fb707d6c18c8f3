#pragma once
// Helpers for MPI tests: collective-safe checks and small particle sets.
#include <mpi.h>

#include <catch2/catch.hpp>
#include <random>
#include <vector>

#include "core/engine.hpp"
#include "parallel/comm.hpp"
#include "parallel/domain.hpp"

namespace bdem::test {

/// True on every rank iff `ok` is true on every rank.
inline bool all_ranks(bool ok) {
  int v = ok ? 1 : 0, all = 0;
  MPI_Allreduce(&v, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  return all == 1;
}

struct Disk {
  Gid id;
  double x, y, r, vx, vy, w;
};

/// Random polydisperse disks on a jittered grid with small overlaps; ids shuffled against
/// position. `dense_fraction` < 1 squeezes every disk into the left part of the box.
inline std::vector<Disk> disk_set(int nx, int ny, unsigned seed, double dense_fraction = 1.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Disk> d;
  const double s = 0.0075;
  const int n = nx * ny;
  std::vector<Gid> ids(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) ids[static_cast<std::size_t>(k)] = static_cast<Gid>(1000 + 3 * k);
  std::shuffle(ids.begin(), ids.end(), rng);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double r = 0.003 + 0.0009 * u(rng);
      const double x = (i + 0.5) * s * dense_fraction + 0.0004 * (u(rng) - 0.5);
      const double y = (j + 0.5) * s + 0.0004 * (u(rng) - 0.5);
      d.push_back({ids[static_cast<std::size_t>(j * nx + i)], x, y, r, 0.1 * (u(rng) - 0.5), 0.1 * (u(rng) - 0.5),
                   10.0 * (u(rng) - 0.5)});
    }
  return d;
}

inline double mass_of(double r) { return 2650.0 * 3.141592653589793 * r * r; }

}  // namespace bdem::test
