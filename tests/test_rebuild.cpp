// The neighbour-list rebuild criterion measured against a box's deformation (Engine::
// set_rebuild_box): it rebuilds when the closed-form bound says a pair may have closed the skin,
// never misses a contact (brute-force search every step), and changes nothing but the number
// of rebuilds (the same motion to the bit as the criterion measured from rest).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "core/engine.hpp"
#include "support.hpp"

using bdem::testing::kPi;

namespace {

struct BoxSpeeds {
  double left = 0, right = 0, bottom = 0, top = 0;  ///< wall velocities along their normals' axis, m/s
};

/// Four axis-aligned walls around [0, L]^2 at the given velocities.
void add_box(bdem::Engine& e, double L, const BoxSpeeds& v, double kn) {
  auto wall = [&](const char* name, double px, double py, double nx, double ny, double vx, double vy) {
    e.walls.push_back(bdem::plane_wall(name, px, py, nx, ny, vx, vy, kn));
  };
  wall("left", 0.0, 0.0, 1.0, 0.0, v.left, 0.0);
  wall("right", L, 0.0, -1.0, 0.0, v.right, 0.0);
  wall("bottom", 0.0, 0.0, 0.0, 1.0, 0.0, v.bottom);
  wall("top", 0.0, L, 0.0, -1.0, 0.0, v.top);
}

/// Velocity of the box's homogeneous deformation at (x, y), for a box [0, L]^2 at t = 0.
double affine_vx(const BoxSpeeds& v, double L, double x) { return v.left + (v.right - v.left) * x / L; }
double affine_vy(const BoxSpeeds& v, double L, double y) { return v.bottom + (v.top - v.bottom) * y / L; }

/// Touching pairs and wall contacts that the neighbour list does not hold.
int missed_contacts(const bdem::Engine& e) {
  const auto& p = e.particles;
  int missed = 0;
  for (std::size_t a = 0; a < p.n_owned(); ++a) {
    for (std::size_t b = a + 1; b < p.n_owned(); ++b) {
      const double dx = p.x[b] - p.x[a], dy = p.y[b] - p.y[a], rs = p.r[a] + p.r[b];
      if (dx * dx + dy * dy < rs * rs && e.contacts.find(p, bdem::PairKey::of(p.id[a], p.id[b])) < 0) ++missed;
    }
    for (const auto& w : e.walls) {
      const double ov = p.r[a] - ((p.x[a] - w.px) * w.nx + (p.y[a] - w.py) * w.ny);
      if (ov > 0.0 &&
          std::find(w.candidates.begin(), w.candidates.end(), static_cast<bdem::Index>(a)) == w.candidates.end())
        ++missed;
    }
  }
  return missed;
}

struct Outcome {
  std::vector<double> x, y, vx, vy, w;
  std::int64_t rebuilds = 0;
  int missed = 0;
  int contacts_max = 0;
};

/// Random polydisperse disks (r 2-6 mm) in [0, L]^2 at area fraction 0.6, moving with the box's
/// deformation plus a random velocity of up to `noise` m/s, compressed for `steps` steps.
Outcome compress(bool box_frame, const BoxSpeeds& v, double noise, int steps) {
  const double L = 0.12, rmin = 0.002, rmax = 0.006, density = 2650.0, kn = 2e7;
  bdem::Engine e;
  bdem::ModelParams mp;
  mp.material.kn = kn;
  mp.material.ks = 0.5 * kn;
  mp.material.mu = 0.3;
  mp.damping.local_alpha = 0.7;
  mp.skin = 0.2 * rmin;
  const double m_min = density * kPi * rmin * rmin;
  mp.dt = 0.1 * std::sqrt(m_min / kn);
  e.configure(mp);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> xs, ys, rs;
  double area = 0.0;
  for (int tries = 0; tries < 200000 && area < 0.6 * L * L; ++tries) {
    const double r = rmin + (rmax - rmin) * u(rng);
    const double x = r + (L - 2 * r) * u(rng), y = r + (L - 2 * r) * u(rng);
    bool free = true;
    for (std::size_t k = 0; k < xs.size() && free; ++k) free = std::hypot(x - xs[k], y - ys[k]) >= r + rs[k];
    if (!free) continue;
    xs.push_back(x);
    ys.push_back(y);
    rs.push_back(r);
    area += kPi * r * r;
  }
  for (std::size_t k = 0; k < xs.size(); ++k) {
    const double vx = affine_vx(v, L, xs[k]) + noise * (2 * u(rng) - 1);
    const double vy = affine_vy(v, L, ys[k]) + noise * (2 * u(rng) - 1);
    e.particles.add_owned(static_cast<bdem::Gid>(k + 1), xs[k], ys[k], rs[k], density * kPi * rs[k] * rs[k],
                          bdem::Motion::Free, vx, vy);
  }
  add_box(e, L, v, kn);
  if (box_frame) e.set_rebuild_box(bdem::find_wall_box(e.walls), rmax);
  e.rebuild();
  e.compute_forces(0.0, 0);
  Outcome out;
  // Local damping of the motion relative to the box's deformation (as a biaxial stage damps).
  auto set_frame = [&] {
    const auto& W = e.walls;
    e.frame.on = true;
    e.frame.x0 = 0.5 * (W[0].px + W[1].px);
    e.frame.y0 = 0.5 * (W[2].py + W[3].py);
    e.frame.vx0 = 0.5 * (W[0].vx + W[1].vx);
    e.frame.vy0 = 0.5 * (W[2].vy + W[3].vy);
    e.frame.exx = (W[1].vx - W[0].vx) / (W[1].px - W[0].px);
    e.frame.eyy = (W[3].vy - W[2].vy) / (W[3].py - W[2].py);
  };
  for (int n = 1; n <= steps; ++n) {
    // The frame of the walls as they move, before each half kick.
    set_frame();
    e.step_serial(n, [&](bdem::StepPhase phase) {
      if (phase == bdem::StepPhase::Forces) set_frame();
    });
    out.missed += missed_contacts(e);
    int touching = 0;
    for (std::size_t k = 0; k < e.contacts.size(); ++k) touching += e.contacts.fn[k] != 0.0 ? 1 : 0;
    out.contacts_max = std::max(out.contacts_max, touching);
  }
  const auto& p = e.particles;
  out.x = p.x;
  out.y = p.y;
  out.vx = p.vx;
  out.vy = p.vy;
  out.w = p.w;
  out.rebuilds = e.rebuilds();
  return out;
}

/// An engine of free disks (radius r, no contact between them) in the box [0, L]^2 moving at
/// `v`, its rebuild criterion measured against the box; `place` adds the disks.
template <class Place>
void free_disks_in_box(bdem::Engine& e, double L, const BoxSpeeds& v, double r, double skin, double dt, Place place) {
  bdem::ModelParams mp;
  mp.dt = dt;
  mp.skin = skin;
  mp.material.kn = 1e7;
  e.configure(mp);
  place(e.particles, 2650.0 * kPi * r * r);
  add_box(e, L, v, 1e7);
  e.set_rebuild_box(bdem::find_wall_box(e.walls), r);
  e.rebuild();
  e.compute_forces(0.0, 0);
}

/// Steps the engine until its criterion first asks for a rebuild; that step, or -1 after `max`.
std::int64_t first_rebuild(bdem::Engine& e, int max) {
  for (int n = 1; n <= max; ++n) {
    const double d2 = e.kick_drift();
    if (e.needs_rebuild(d2)) return n;
    e.compute_forces(e.model.dt, n);
    e.kick();
  }
  return -1;
}

}  // namespace

TEST_CASE(
    "measured against the box's deformation, the rebuild criterion misses no contact and changes only the "
    "number of rebuilds",
    "[cells][rebuild]") {
  // Top and bottom walls in at 1 m/s, side walls out at 0.1 m/s, 5,000 steps (30 % axial strain):
  // the disks start with the affine field plus random motion, come into contact and push on the
  // walls. Every step a brute-force search looks for a touching pair or wall contact outside the list.
  const BoxSpeeds v{-0.1, 0.1, 1.0, -1.0};
  const int steps = 5000;
  const Outcome box = compress(true, v, 0.02, steps);
  const Outcome abs = compress(false, v, 0.02, steps);
  CAPTURE(box.rebuilds, abs.rebuilds, box.contacts_max);
  CHECK(box.contacts_max > 100);  // the test exercises contacts
  CHECK(box.missed == 0);
  CHECK(abs.missed == 0);
  // Pairs apart and pairs in the list but not touching carry no force: the schedule of rebuilds
  // leaves the motion unchanged to the bit.
  CHECK(box.x == abs.x);
  CHECK(box.y == abs.y);
  CHECK(box.vx == abs.vx);
  CHECK(box.vy == abs.vy);
  CHECK(box.w == abs.w);
  // The top and bottom walls cover half the skin every 49 steps: the criterion measured from rest
  // rebuilds for that, the box's only for the disks' motion relative to the box and the box's
  // shortening. In this small box compressed fast (a strain rate of 16 1/s) the disks' own
  // motion is close to the walls' speed, so the saving is small here (98 rebuilds against 140);
  // it grows with the specimen, whose walls move at its strain rate times its size
  // (benchmarks/RESULTS.md).
  CHECK(box.rebuilds < abs.rebuilds);
}

TEST_CASE(
    "with disks moving exactly with the box, a rebuild comes when the box's shortening alone could close the "
    "skin",
    "[cells][rebuild]") {
  // Nine disks of radius r far apart (no contact), with the velocity of a box whose top and
  // bottom walls close in at V each: the disks' drift from the box's map is only rounding, and
  // the list can last until the shortening (1 - s_y) (2 r_max + skin) reaches the skin, s_y =
  // (L - 2 V t) / L: at t* = skin L / (2 V (2 r_max + skin)).
  const double L = 1.0, r = 0.004, V = 5.0, skin = 0.001, dt = 1e-5;
  const BoxSpeeds v{0.0, 0.0, V, -V};
  bdem::Engine e;
  free_disks_in_box(e, L, v, r, skin, dt, [&](bdem::ParticleStore& p, double m) {
    int id = 0;
    for (const double x : {0.3, 0.5, 0.7})
      for (const double y : {0.3, 0.5, 0.7}) p.add_owned(++id, x, y, r, m, bdem::Motion::Free, 0.0, affine_vy(v, L, y));
  });
  const std::int64_t first = first_rebuild(e, 2000);
  const double t_star = skin * L / (2.0 * V * (2.0 * r + skin));
  CAPTURE(first, t_star / dt);
  REQUIRE(first > 0);
  CHECK(std::abs(static_cast<double>(first) - std::ceil(t_star / dt)) <= 1.0);
  // Measured from rest, the walls' travel (V t > skin/2) would have asked for one after 10 steps.
  CHECK(static_cast<double>(first) > 5.0 * (0.5 * skin / V) / dt);
}

TEST_CASE("a disk drifting from the box's deformation by half the skin triggers a rebuild", "[cells][rebuild]") {
  // The box is still (s = 1): the criterion is the drift from rest, skin/2, for a disk moving at
  // u through empty space: the first rebuild at the step where u n dt exceeds skin/2.
  const double L = 1.0, r = 0.004, u = 0.2, skin = 0.001, dt = 1e-5;
  bdem::Engine e;
  free_disks_in_box(e, L, BoxSpeeds{}, r, skin, dt, [&](bdem::ParticleStore& p, double m) {
    p.add_owned(1, 0.5, 0.5, r, m, bdem::Motion::Free, u, 0.0);
  });
  const std::int64_t first = first_rebuild(e, 1000);
  CAPTURE(first);
  CHECK(std::abs(static_cast<double>(first) - std::floor(0.5 * skin / (u * dt)) - 1.0) <= 1.0);
}
