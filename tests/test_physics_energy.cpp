// Energy conservation without damping, through the real command line: the total energy,
// kinetic (history.csv) plus the elastic energy of every spring (traced pairs and particles),
// stays constant up to the bounded O(dt^2) error of velocity Verlet, without drift.
#include <fmt/format.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "tests/support.hpp"

using bdem::testing::Csv;
using bdem::testing::num;
using bdem::testing::run_scene;

namespace {

constexpr double kDensity = 2650.0, kThickness = 1.0;

struct Disk {
  int id;
  double x, y, vx, vy, w;
};

std::string particle_list(const std::vector<Disk>& disks, double r) {
  std::string s = "particles = [\n";
  for (const auto& d : disks)
    s += fmt::format("  {{id = {}, x = {}, y = {}, r = {}, vx = {}, vy = {}, omega = {}}},\n", d.id, num(d.x), num(d.y),
                     num(r), num(d.vx), num(d.vy), num(d.w));
  return s + "]\n";
}

std::string pair_list(const std::vector<std::pair<int, int>>& pairs) {
  std::string s = "[";
  for (std::size_t k = 0; k < pairs.size(); ++k)
    s += fmt::format("{}[{}, {}]", k ? ", " : "", pairs[k].first, pairs[k].second);
  return s + "]";
}

/// Deterministic pseudo-random numbers in [-1, 1] (no library distribution, so that the scene is
/// the same with every standard library).
double wobble(int k, double a, double b) { return std::sin(a * k + b * k * k + 0.3); }

/// Summary of a total-energy series E_n: largest relative deviation from E_0 and the relative
/// difference of the means of its first and last fifths.
struct EnergyError {
  double max_dev = 0.0;
  double drift = 0.0;
};
EnergyError energy_error(const std::vector<double>& e) {
  EnergyError r;
  for (const double v : e) r.max_dev = std::max(r.max_dev, std::fabs(v - e[0]) / e[0]);
  const std::size_t n5 = e.size() / 5;
  double a = 0, b = 0;
  for (std::size_t k = 0; k < n5; ++k) {
    a += e[k];
    b += e[e.size() - 1 - k];
  }
  r.drift = std::fabs(b - a) / (static_cast<double>(n5) * e[0]);
  return r;
}

/// A bonded hexagonal cluster of 5 x 5 disks, slightly overlapping, with random velocities and
/// spins, run for a fixed duration at dt_factor; every bonded pair is traced.
struct Cluster {
  static constexpr double kR = 0.004, kKnc = 2.1e8, kKsb = 6e7;
  double knt;
  std::vector<std::pair<int, int>> bonds;
  std::string scene;

  /// The neighbour list's skin: 0.2 r, or (soft tension, knt = 8e7) 1.1 Rt/knt, so that a bond
  /// may open as far as Rt/knt = 1.25 mm inside the list.
  [[nodiscard]] double skin() const { return std::max(0.2 * kR, 1.1 * (1e5 / knt)); }

  Cluster(double dt_factor, int every, double knt_) : knt(knt_) {
    const double a = 2 * kR * (1 - 1e-4);
    std::vector<Disk> disks;
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 5; ++i) {
        const int k = static_cast<int>(disks.size()) + 1;
        disks.push_back({k, (i + 0.5 * (j % 2)) * a, j * a * std::sqrt(3.0) / 2, 0.05 * wobble(k, 1.3, 0.7),
                         0.05 * wobble(k, 2.1, 0.11), 10.0 * wobble(k, 0.37, 0.5)});
      }
    for (std::size_t p = 0; p < disks.size(); ++p)
      for (std::size_t q = p + 1; q < disks.size(); ++q)
        if (std::hypot(disks[q].x - disks[p].x, disks[q].y - disks[p].y) < 2 * kR)
          bonds.emplace_back(static_cast<int>(p + 1), static_cast<int>(q + 1));
    scene = fmt::format(
        "{}{}"
        "[bond]\nknc = {}\nknt = {}\nks = {}\nRt = 1e5\nRs = 1.75e5\npairs = {}\n"
        "[run]\nduration = 5e-3\ndt_factor = {}\nskin = {}\n"
        "[output]\nevery = {}\ntrace_pairs = {}\n",
        particle_list(disks, kR), bdem::testing::material_table(kDensity, kThickness, kKnc, kKsb, 0.2), num(kKnc),
        num(knt), num(kKsb), pair_list(bonds), num(dt_factor), num(skin()), every, pair_list(bonds));
  }

  /// Total energy at every output step: kinetic plus 0.5 Fn^2/k (k = knc or knt by the sign of
  /// u_n) plus 0.5 Fs^2/ks over the bonds.
  [[nodiscard]] std::vector<double> energy(const bdem::testing::Run& run) const {
    REQUIRE(bonds.size() == 56);  // 5 x 4 in rows, 2 x 4 x 4 between rows
    REQUIRE(run.exit_code == 0);
    const Csv hist = Csv::read(run.out_dir / "history.csv");
    const Csv pairs = Csv::read(run.out_dir / "pairs.csv");
    const std::size_t nb = bonds.size();
    REQUIRE(pairs.rows() == hist.rows() * nb);
    std::vector<double> e;
    for (std::size_t s = 0; s < hist.rows(); ++s) {
      double elastic = 0;
      std::int64_t loaded = 0;
      for (std::size_t k = s * nb; k < (s + 1) * nb; ++k) {
        REQUIRE(pairs["step"][k] == hist["step"][s]);
        REQUIRE(pairs["bonded"][k] == 1);
        const double fn = pairs["fn"][k], fs = pairs["fs"][k];
        elastic += 0.5 * fn * fn / (pairs["un"][k] >= 0 ? kKnc : knt) + 0.5 * fs * fs / kKsb;
        loaded += (fn != 0 || fs != 0) ? 1 : 0;
      }
      // No untraced pair carries a force (so no spring energy is missed).
      REQUIRE(hist["contacts"][s] == loaded);
      e.push_back(hist["ke"][s] + elastic);
    }
    return e;
  }
};

}  // namespace

TEST_CASE("energy is conserved in an undamped bonded cluster, with a bounded O(dt^2) Verlet error",
          "[physics][energy]") {
  // Linear bonds (knt = knc): halving dt divides the error by four, and the mean energy of the
  // last fifth of the run equals that of the first fifth (bounded, no drift). The study's
  // bilinear bond (knt = 8e7 < knc) still has a potential, so its energy is conserved as well;
  // the kinks at u_n = 0 make the error fluctuate more, but it does not drift.
  const Cluster coarse_c(0.04, 10, 2.1e8), fine_c(0.02, 20, 2.1e8), bilinear_c(0.01, 40, 8e7);
  const auto runs = bdem::testing::run_scenes({{"physics/energy_bonded_coarse", coarse_c.scene},
                                               {"physics/energy_bonded_fine", fine_c.scene},
                                               {"physics/energy_bonded_bilinear", bilinear_c.scene}});
  const auto coarse = energy_error(coarse_c.energy(runs[0]));
  const auto fine = energy_error(fine_c.energy(runs[1]));
  const auto bilinear = energy_error(bilinear_c.energy(runs[2]));
  CAPTURE(coarse.max_dev, coarse.drift, fine.max_dev, fine.drift, bilinear.max_dev, bilinear.drift);
  CHECK(fine.max_dev < 5e-4);
  CHECK(coarse.max_dev / fine.max_dev > 3.0);
  CHECK(coarse.max_dev / fine.max_dev < 5.5);
  CHECK(fine.drift < 0.05 * fine.max_dev);
  CHECK(coarse.drift < 0.05 * coarse.max_dev);
  CHECK(bilinear.max_dev < 2e-4);
  CHECK(bilinear.drift < 0.5 * bilinear.max_dev);
}

TEST_CASE("energy is conserved by frictionless disks colliding with each other and with walls", "[physics][energy]") {
  const double r = 0.004, kn = 2.1e8, spacing = 0.0095, side = 4 * spacing;
  std::vector<Disk> disks;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) {
      const int k = static_cast<int>(disks.size()) + 1;
      disks.push_back(
          {k, (i + 0.5) * spacing, (j + 0.5) * spacing, 0.7 * wobble(k, 1.7, 0.3), 0.7 * wobble(k, 0.9, 0.23), 0.0});
    }
  std::vector<std::pair<int, int>> all;
  std::vector<int> ids;
  for (int p = 1; p <= 16; ++p) {
    ids.push_back(p);
    for (int q = p + 1; q <= 16; ++q) all.emplace_back(p, q);
  }
  std::string id_list = "[";
  for (const int i : ids) id_list += fmt::format("{}{}", i > 1 ? ", " : "", i);
  id_list += "]";
  const int every = 80;
  const std::string scene = fmt::format(
      "{}{}"
      "[box]\nxmin = 0.0\nxmax = {}\nymin = 0.0\nymax = {}\nkn = {}\n"
      "[run]\nduration = 0.02\ndt_factor = 0.01\n"
      "[output]\nevery = {}\ntrace_particles = {}\ntrace_pairs = {}\n",
      particle_list(disks, r), bdem::testing::material_table(kDensity, kThickness, kn, 6e7, 0.0), num(side), num(side),
      num(kn), every, id_list, pair_list(all));
  const auto run = run_scene("physics/energy_gas", scene);
  REQUIRE(run.exit_code == 0);
  const Csv hist = Csv::read(run.out_dir / "history.csv");
  const Csv pairs = Csv::read(run.out_dir / "pairs.csv");
  const Csv parts = Csv::read(run.out_dir / "particles.csv");
  REQUIRE(pairs.rows() == hist.rows() * all.size());
  REQUIRE(parts.rows() == hist.rows() * ids.size());
  std::vector<double> e;
  std::int64_t pair_contacts = 0, wall_contacts = 0;
  for (std::size_t s = 0; s < hist.rows(); ++s) {
    double elastic = 0;
    std::int64_t loaded = 0;
    for (std::size_t k = s * all.size(); k < (s + 1) * all.size(); ++k) {
      const double fn = pairs["fn"][k];
      REQUIRE(pairs["fs"][k] == 0.0);  // mu = 0
      if (pairs["un"][k] > 0) REQUIRE(fn == Approx(kn * pairs["un"][k]).epsilon(1e-12));
      elastic += 0.5 * fn * fn / kn;
      loaded += fn != 0 ? 1 : 0;
    }
    REQUIRE(hist["contacts"][s] == loaded);
    pair_contacts += loaded;
    for (std::size_t k = s * ids.size(); k < (s + 1) * ids.size(); ++k) {
      REQUIRE(parts["omega"][k] == 0.0);  // frictionless: nothing spins the disks
      const double x = parts["x"][k], y = parts["y"][k];
      for (const double gap : {x, side - x, y, side - y}) {
        const double ov = r - gap;
        if (ov > 0) {
          elastic += 0.5 * kn * ov * ov;
          ++wall_contacts;
        }
      }
    }
    e.push_back(hist["ke"][s] + elastic);
  }
  const auto err = energy_error(e);
  CAPTURE(err.max_dev, err.drift, pair_contacts, wall_contacts);
  CHECK(pair_contacts > 20);  // the samples caught disks in contact with each other
  CHECK(wall_contacts > 20);  // and with the walls
  // The force has a kink where a contact opens or closes, so each collision leaves a small
  // O(dt^2) error of random sign; they add up, but stay far below this bound.
  CHECK(err.max_dev < 2e-4);
  CHECK(err.drift < 2e-4);
}
