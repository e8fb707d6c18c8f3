// The contact network's time-step bound (Engine::network_bound, docs/model.md "Integration and
// time step") against the eigenvalues of the assembled stiffness and mass matrices (Eigen), and
// those eigenvalues against the engine's own stability limit.
#include <Eigen/Dense>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "core/engine.hpp"
#include "core/timestep.hpp"

namespace {

constexpr double kRho = 2650.0;
constexpr double kPi = 3.14159265358979323846;
double mass(double r) { return kRho * kPi * r * r; }

/// Largest eigenvalue of M^-1/2 K M^-1/2 over the free degrees of freedom of the engine's owned
/// disks (x, y and, with rotation, theta), K assembled from the same contacts network_bound
/// counts, from the contact geometry alone (no prestress term).
double assembled_omega2(const bdem::Engine& e) {
  const auto& p = e.particles;
  const auto& c = e.contacts;
  const auto n = static_cast<Eigen::Index>(p.n_owned());
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(3 * n, 3 * n);
  const double kn_bond = std::max(e.model.bond.knc, e.model.bond.knt);
  for (std::size_t k = 0; k < c.size(); ++k) {
    const auto i = c.i[k], j = c.j[k];
    const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i], d = std::hypot(dx, dy);
    const bool bonded = (c.flags[k] & bdem::ContactStore::kBonded) != 0;
    if (!bonded && !(d < p.r[i] + p.r[j])) continue;
    const double nx = dx / d, ny = dy / d, tx = -ny, ty = nx;
    const double kn = bonded ? kn_bond : e.model.material.kn, ks = bonded ? e.model.bond.ks : e.model.material.ks;
    const Eigen::Index a = 3 * static_cast<Eigen::Index>(i), b = 3 * static_cast<Eigen::Index>(j);
    Eigen::VectorXd bn = Eigen::VectorXd::Zero(3 * n), bs = Eigen::VectorXd::Zero(3 * n);
    bn(a) = -nx, bn(a + 1) = -ny, bn(b) = nx, bn(b + 1) = ny;
    bs(a) = -tx, bs(a + 1) = -ty, bs(a + 2) = -p.r[i], bs(b) = tx, bs(b + 1) = ty, bs(b + 2) = -p.r[j];
    K += kn * bn * bn.transpose() + ks * bs * bs.transpose();
  }
  for (const auto& w : e.walls)
    for (std::size_t k = 0; k < p.n_owned(); ++k) {
      const double ov = p.r[k] - ((p.x[k] - w.px) * w.nx + (p.y[k] - w.py) * w.ny);
      if (!(ov > 0.0)) continue;
      const Eigen::Index a = 3 * static_cast<Eigen::Index>(k);
      K(a, a) += w.kn * w.nx * w.nx;
      K(a, a + 1) += w.kn * w.nx * w.ny;
      K(a + 1, a) += w.kn * w.nx * w.ny;
      K(a + 1, a + 1) += w.kn * w.ny * w.ny;
    }
  // Keep the free degrees of freedom, scaled by M^-1/2.
  std::vector<Eigen::Index> dof;
  std::vector<double> s;
  for (Eigen::Index k = 0; k < n; ++k) {
    const auto u = static_cast<std::size_t>(k);
    if (p.motion[u] != bdem::Motion::Free) continue;
    for (int q = 0; q < (e.model.rotation ? 3 : 2); ++q) {
      dof.push_back(3 * k + q);
      s.push_back(q < 2 ? std::sqrt(p.inv_m[u]) : std::sqrt(p.inv_I[u]));
    }
  }
  const auto m = static_cast<Eigen::Index>(dof.size());
  Eigen::MatrixXd A(m, m);
  for (Eigen::Index r = 0; r < m; ++r)
    for (Eigen::Index q = 0; q < m; ++q)
      A(r, q) = s[static_cast<std::size_t>(r)] * K(dof[static_cast<std::size_t>(r)], dof[static_cast<std::size_t>(q)]) *
                s[static_cast<std::size_t>(q)];
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(A, Eigen::EigenvaluesOnly);
  REQUIRE(eig.info() == Eigen::Success);
  return eig.eigenvalues().maxCoeff();
}

bdem::ModelParams model(bool rotation) {
  bdem::ModelParams m;
  m.dt = 1e-7;
  m.skin = 5e-4;
  m.rotation = rotation;
  m.bond.Rt = 1e12;  // the bonds hold whatever the test does to them
  m.bond.Rs = 1e12;
  return m;
}

/// Bonds every pair of the table whose gap is under `gap`.
void bond_close_pairs(bdem::Engine& e, double gap) {
  const auto& p = e.particles;
  const auto& c = e.contacts;
  std::vector<bdem::PairKey> keys;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const auto i = c.i[k], j = c.j[k];
    if (std::hypot(p.x[j] - p.x[i], p.y[j] - p.y[i]) - p.r[i] - p.r[j] < gap) keys.push_back(c.key(p, k));
  }
  std::sort(keys.begin(), keys.end());
  e.form_bonds(keys);
}

}  // namespace

TEST_CASE("the network bound of two disks head-on is the two-disk normal mode", "[physics][core]") {
  bdem::Engine e;
  e.configure(model(false));
  const double r = 0.003, m = mass(r);
  e.particles.add_owned(1, 0.0, 0.0, r, m, bdem::Motion::Free);
  e.particles.add_owned(2, 2.0 * r - 1e-6, 0.0, r, m, bdem::Motion::Free);
  e.rebuild();
  e.compute_forces(0.0, 0);
  const auto nb = e.network_bound();
  // omega^2 = k (1/m + 1/m) for the normal mode; the shear spring gives the same along y.
  const double kn = e.model.material.kn, ks = e.model.material.ks;
  CHECK(nb.omega2 == Approx(2.0 * std::max(kn, ks) / m).epsilon(1e-12));
  CHECK(bdem::network_critical_step(nb.omega2) == Approx(std::sqrt(2.0 * m / kn)).epsilon(1e-12));
  CHECK(assembled_omega2(e) == Approx(2.0 * kn / m).epsilon(1e-9));
}

TEST_CASE("the network bound is above every eigenvalue of random packings and within 2.5 times the largest",
          "[physics][core]") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 12; ++trial) {
    const bool rotation = trial % 2 == 0, bonds = trial % 3 != 0, walls = trial % 4 < 2;
    bdem::Engine e;
    e.configure(model(rotation));
    // A jittered 7 x 7 lattice of 3-4.5 mm disks at a pitch that makes most neighbours touch.
    bdem::Gid id = 1;
    for (int a = 0; a < 7; ++a)
      for (int b = 0; b < 7; ++b) {
        const double r = 0.003 + 0.0015 * u(rng);
        const double x = 0.0075 * a + 0.0008 * (u(rng) - 0.5), y = 0.0075 * b + 0.0008 * (u(rng) - 0.5);
        const auto mot = id == 25 ? bdem::Motion::Prescribed : bdem::Motion::Free;  // one held disk
        e.particles.add_owned(id++, x, y, r, mass(r), mot);
      }
    if (walls) {
      bdem::Wall w;
      w.name = "bottom";
      w.px = 0.0, w.py = -0.0035, w.nx = 0.0, w.ny = 1.0, w.kn = 4e8;
      e.walls.push_back(w);
      w.name = "left";
      w.px = -0.0035, w.py = 0.0, w.nx = 1.0, w.ny = 0.0, w.kn = 2.1e8;
      e.walls.push_back(w);
    }
    e.rebuild();
    if (bonds) bond_close_pairs(e, 2e-4);  // some bonded pairs do not touch
    e.compute_forces(0.0, 0);
    const auto nb = e.network_bound();
    const double exact = assembled_omega2(e);
    CAPTURE(trial, rotation, bonds, walls, nb.omega2, exact, nb.disk);
    REQUIRE(exact > 0.0);
    CHECK(nb.omega2 >= exact * (1.0 - 1e-12));
    CHECK(nb.omega2 <= 2.5 * exact);
    CHECK(nb.disk != 25);
  }
}

TEST_CASE(
    "a bonded triangular lattice is stable just below the critical step of its assembled matrices and "
    "diverges just above it, far below the two-disk estimate",
    "[physics][core]") {
  // Equal disks bonded to their six neighbours, knc = knt so that the law is linear; no damping.
  auto run = [](double dt_over_crit, double* crit_out, double* two_disk_out) {
    bdem::ModelParams m = model(true);
    m.bond.knt = m.bond.knc;
    bdem::Engine e;
    e.configure(m);
    const double r = 0.003, pitch = 2.0 * r;
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    bdem::Gid id = 1;
    for (int b = 0; b < 8; ++b)
      for (int a = 0; a < 8; ++a)
        e.particles.add_owned(id++, pitch * (a + 0.5 * (b % 2)), pitch * std::sqrt(3.0) / 2.0 * b, r, mass(r),
                              bdem::Motion::Free, 1e-5 * u(rng), 1e-5 * u(rng), 1e-2 * u(rng));
    e.rebuild();
    bond_close_pairs(e, 1e-9);
    e.compute_forces(0.0, 0);
    const double crit = 2.0 / std::sqrt(assembled_omega2(e));
    *crit_out = crit;
    *two_disk_out = bdem::critical_step(mass(r), m.bond.knc, m.bond.ks, 0.0).dt;
    REQUIRE(bdem::network_critical_step(e.network_bound().omega2) <= crit);
    e.model.dt = dt_over_crit * crit;
    e.configure(e.model);
    auto energy = [&] {
      const auto& p = e.particles;
      double ke = 0.0;
      for (std::size_t k = 0; k < p.n_owned(); ++k)
        ke += 0.5 * p.m[k] * (p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k]) + 0.25 * p.m[k] * r * r * p.w[k] * p.w[k];
      return ke;
    };
    const double e0 = energy();
    double ke_max = e0;
    for (int s = 1; s <= 3000; ++s) {
      e.step_serial(s);
      ke_max = std::max(ke_max, energy());
      if (!(ke_max < 1e6 * e0)) break;
    }
    return ke_max / e0;
  };
  double crit = 0.0, two_disk = 0.0;
  const double below = run(0.97, &crit, &two_disk);
  const double above = run(1.03, &crit, &two_disk);
  CAPTURE(crit, two_disk, below, above);
  CHECK(below < 2.0);
  CHECK(above > 1e6);
  // The lattice's limit lies well under the two-disk estimate (0.58 of it for normal springs
  // alone; the shear springs and spins lower it further).
  CHECK(crit < 0.6 * two_disk);
}
