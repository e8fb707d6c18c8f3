// The cell list finds exactly the pairs a brute-force search finds (random polydisperse sets),
// in key order; the pair table carries its history through a rebuild and a merge of rows
// received from other ranks.
#include <algorithm>
#include <bit>
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <random>
#include <vector>

#include "core/cell_list.hpp"
#include "core/contact_store.hpp"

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
      std::vector<std::uint32_t> scratch;
      CellList cl;
      cl.for_each_pair(p, skin, scratch, [&](Index a, Index b) { got.emplace_back(a, b); });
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

TEST_CASE("pair history survives a rebuild and merges rows from elsewhere", "[cells][history]") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  ParticleStore p;
  const int n = 400;
  for (int k = 0; k < n; ++k)  // ids against storage order, with gaps
    p.add_owned(static_cast<Gid>(3 * ((k * 211) % n) + 10), 0.1 * u(rng), 0.1 * u(rng), 0.003 + 0.002 * u(rng), 1.0,
                Motion::Free);
  const double skin = 0.001;
  ContactStore c;
  c.rebuild(p, skin, nullptr);
  REQUIRE(c.size() > 100);
  // History on most rows (one a -0, which must keep its sign), none on some.
  struct State {
    double us;
    std::uint8_t flags;
  };
  std::map<PairKey, State> want;
  for (std::size_t k = 0; k < c.size(); ++k) {
    c.history[ContactStore::kShear][k] = k % 5 == 0 ? 0.0 : k == 7 ? -0.0 : 1e-6 * static_cast<double>(k);
    c.flags[k] = k % 3 == 0 ? ContactStore::kBonded : 0;
    want[c.key(p, k)] = {c.history[ContactStore::kShear][k], c.flags[k]};
  }
  c.to_history(p);
  CHECK(c.size() == 0);
  // Rows from elsewhere: rows with history here (kept as they are here; a real copy is the
  // same), pairs that are no neighbours here (dropped at the rebuild; the bonded ones reported),
  // each twice.
  std::vector<PairKey> with_state;
  for (const auto& [key, s] : want)
    if (s.flags != 0 || s.us != 0.0 || std::signbit(s.us)) with_state.push_back(key);
  REQUIRE(with_state.size() > 150);
  std::vector<ContactStore::HistoryRow> rows;
  std::vector<PairKey> far_bonded;
  for (std::size_t k = 0; k < 30; ++k) {
    rows.push_back({with_state[5 * k], {99.0}, 0});
    const PairKey far{1 + k, 100000 + 3 * k};
    rows.push_back({far, {1.0}, static_cast<std::uint8_t>(k % 2 ? ContactStore::kBonded : 0)});
    rows.push_back(rows.back());
    if (k % 2) far_bonded.push_back(far);
  }
  c.import_history(rows);
  std::vector<PairKey> dropped;
  c.rebuild(p, skin, &dropped);
  CHECK(dropped == far_bonded);
  REQUIRE(c.size() == want.size());
  bool same = true;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const State& s = want.at(c.key(p, k));
    same = same &&
           std::bit_cast<std::uint64_t>(c.history[ContactStore::kShear][k]) == std::bit_cast<std::uint64_t>(s.us) &&
           c.flags[k] == s.flags;
  }
  CHECK(same);
}
