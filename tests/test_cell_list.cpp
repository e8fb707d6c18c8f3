// The cell list finds exactly the pairs a brute-force search finds (random polydisperse sets),
// in key order.
#include <algorithm>
#include <catch2/catch.hpp>
#include <random>
#include <vector>

#include "core/cell_list.hpp"

using namespace bdem;

TEST_CASE("cell list equals brute force on random polydisperse disks", "[cells]") {
  for (const unsigned seed : {1u, 2u, 3u}) {
    for (const double ratio : {1.5, 10.0}) {  // d_max/d_min
      std::mt19937_64 rng(seed);
      std::uniform_real_distribution<double> u(0.0, 1.0);
      ParticleStore p;
      const int n = 1500;
      const double rmin = 0.001, rmax = rmin * ratio;
      const double side = std::sqrt(n * 3.14 * (0.5 * (rmin + rmax)) * (0.5 * (rmin + rmax)) / 0.7);
      for (int k = 0; k < n; ++k) {
        const double r = rmin + (rmax - rmin) * u(rng);
        // ids shuffled against storage order
        p.add_owned(static_cast<Gid>((k * 7919) % n + 100), side * u(rng), side * u(rng), r, 1.0, Motion::Free);
      }
      const double skin = 0.3 * rmin;
      std::vector<std::pair<Index, Index>> got;
      CellList cl;
      cl.for_each_pair(p, skin, [&](Index a, Index b) { got.emplace_back(a, b); });
      std::vector<PairKey> want;
      for (int a = 0; a < n; ++a)
        for (int b = a + 1; b < n; ++b) {
          const double dx = p.x[b] - p.x[a], dy = p.y[b] - p.y[a], reach = p.r[a] + p.r[b] + skin;
          if (dx * dx + dy * dy < reach * reach) want.push_back(PairKey::of(p.id[a], p.id[b]));
        }
      std::sort(want.begin(), want.end());
      std::vector<PairKey> keys;
      for (const auto& [a, b] : got) {
        CHECK(p.id[a] < p.id[b]);  // oriented by global id
        keys.push_back({p.id[a], p.id[b]});
      }
      CAPTURE(seed, ratio);
      CHECK(std::adjacent_find(keys.begin(), keys.end(), [](const PairKey& u, const PairKey& v) { return !(u < v); }) ==
            keys.end());  // strictly increasing: in key order, each pair once
      CHECK(keys == want);
      CHECK(!want.empty());
    }
  }
}
