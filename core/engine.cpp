// The engine's set-up, neighbour rebuilds and force evaluation (gravity, pairs, walls). The
// integrator is core/integrator.cpp, the pair loop core/pair_forces.cpp, the network bound
// core/network_bound.cpp and bonding core/bonding.cpp.
#include "core/engine.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_set>

#include "core/geometry.hpp"
#include "core/laws/wall.hpp"

namespace bdem {

double ModelParams::disk_mass(TypeId t, double r) const { return density(t) * M_PI * r * r * material.thickness; }

PairParams ModelParams::stiffest() const {
  PairParams s = pair(0, 0);
  for (std::size_t a = 0; a < n_types(); ++a)
    for (std::size_t b = a; b < n_types(); ++b) {
      const PairParams q = pair(static_cast<TypeId>(a), static_cast<TypeId>(b));
      s.kn = std::max(s.kn, q.kn);
      s.ks = std::max(s.ks, q.ks);
      s.bond.knc = std::max(s.bond.knc, q.bond.knc);
      s.bond.knt = std::max(s.bond.knt, q.bond.knt);
      s.bond.ks = std::max(s.bond.ks, q.bond.ks);
    }
  return s;
}

double ModelParams::min_density() const {
  double rho = density(0);
  for (std::size_t t = 1; t < n_types(); ++t) rho = std::min(rho, density(static_cast<TypeId>(t)));
  return rho;
}

void Engine::configure(const ModelParams& m) {
  model = m;
  friction_ = FrictionalLaw{m.material.kn, m.material.ks, m.material.mu};
  bond_law_ = BondLaw{m.bond, friction_};
  rolling_ = RollingLaw{m.material.mu_roll, m.material.beta_roll, m.material.ks};
  // The rolling spring's relative rotation is kept only where rolling resistance acts.
  contacts.set_history_width(m.material.rolling() ? ContactStore::kRoll + 1 : ContactStore::kShear + 1);
  n_types_ = m.n_types();
  pair_laws_.clear();
  if (m.types.several()) {
    if (m.types.pairs.n_types() != n_types_ || n_types_ > 256)
      throw std::invalid_argument("ModelParams::types: a density and a row of pairs per type, at most 256 types");
    // A pair's bond strengths are the run's (model.bond: a bond stage sets them for every pair).
    for (const PairParams& q : m.types.pairs.entries()) {
      const FrictionalLaw f{q.kn, q.ks, q.mu};
      BondParams b = q.bond;
      b.Rt = m.bond.Rt;
      b.Rs = m.bond.Rs;
      b.n = m.bond.n;
      pair_laws_.push_back({f, BondLaw{b, f}, RollingLaw{m.material.mu_roll, m.material.beta_roll, q.ks}});
    }
  }
}

Engine::BoxMap Engine::box_map() const {
  if (!box_ref_set_) return {};
  const auto& W = walls;
  const double xl = W[static_cast<std::size_t>(rebuild_box_.left)].px;
  const double xr = W[static_cast<std::size_t>(rebuild_box_.right)].px;
  const double yb = W[static_cast<std::size_t>(rebuild_box_.bottom)].py;
  const double yt = W[static_cast<std::size_t>(rebuild_box_.top)].py;
  BoxMap m;
  m.sx = (xr - xl) / (box_ref_[1] - box_ref_[0]);
  m.sy = (yt - yb) / (box_ref_[3] - box_ref_[2]);
  // The centre goes to the centre: b = c - s c_ref.
  m.bx = 0.5 * (xl + xr) - m.sx * (0.5 * (box_ref_[0] + box_ref_[1]));
  m.by = 0.5 * (yb + yt) - m.sy * (0.5 * (box_ref_[2] + box_ref_[3]));
  return m;
}

void Engine::set_rebuild_box(const WallBox& box, double r_max) {
  rebuild_box_ = box.complete() ? box : WallBox{};
  rebuild_rmax_ = r_max;
  box_ref_set_ = false;  // from the next rebuild on
}

bool Engine::needs_rebuild(double max_disp2) const {
  const double half = 0.5 * model.skin;
  double room = half;  // the largest drift the list allows
  if (box_ref_set_) {
    // What the box's shortening takes of the skin (its lengthening only separates disks).
    const double shrink = std::max(0.0, 1.0 - std::min(map_.sx, map_.sy));
    room = 0.5 * (model.skin - shrink * (2.0 * rebuild_rmax_ + model.skin));
    if (!(room > 0.0)) return true;
  }
  if (max_disp2 > room * room) return true;
  for (std::size_t k = 0; k < walls.size(); ++k) {
    const int w = static_cast<int>(k);
    const bool in_box = box_ref_set_ && (w == rebuild_box_.left || w == rebuild_box_.right ||
                                         w == rebuild_box_.bottom || w == rebuild_box_.top);
    if (!in_box && walls[k].moved > half) return true;
  }
  return false;
}

void Engine::rebuild() {
  auto& p = particles;
  std::vector<PairKey> lost;
  contacts.rebuild(p, model.skin, &lost);
  // A bond row may leave this rank with its particles; it is lost only if one of them is still
  // owned here (its gap then exceeds the skin, which the scene check rules out).
  if (!lost.empty()) {
    // The disks the lost bonds name that are owned here (one pass over the owned ids).
    std::unordered_set<Gid> named, owned;
    for (const auto& k : lost) named.insert({k.lo, k.hi});
    for (std::size_t k = 0; k < p.n_owned(); ++k)
      if (named.count(p.id[k])) owned.insert(p.id[k]);
    for (const auto& k : lost)
      if (owned.count(k.lo) || owned.count(k.hi))
        throw InstabilityError("intact bond " + std::to_string(k.lo) + "-" + std::to_string(k.hi) +
                               " left the neighbour list, stretched beyond the skin (" + std::to_string(model.skin) +
                               " m) although its law breaks it sooner: the motion is unstable (is the time step "
                               "too large?)");
  }
  const std::size_t n = p.n_owned();
  for (std::size_t k = 0; k < n; ++k) {
    p.x_ref[k] = p.x[k];
    p.y_ref[k] = p.y[k];
  }
  box_ref_set_ = rebuild_box_.complete();
  if (box_ref_set_) {
    box_ref_[0] = walls[static_cast<std::size_t>(rebuild_box_.left)].px;
    box_ref_[1] = walls[static_cast<std::size_t>(rebuild_box_.right)].px;
    box_ref_[2] = walls[static_cast<std::size_t>(rebuild_box_.bottom)].py;
    box_ref_[3] = walls[static_cast<std::size_t>(rebuild_box_.top)].py;
  }
  map_ = BoxMap{};
  for (std::size_t wi = 0; wi < walls.size(); ++wi) {
    auto& w = walls[wi];
    w.candidates.clear();
    for (std::size_t k = 0; k < n; ++k) {
      const double gap = wall_distance(w, p.x[k], p.y[k]) - p.r[k];
      if (gap < model.skin)
        w.candidates.push_back(static_cast<Index>(k));
      else if (w.frictional())
        p.release_wall_slot(k, wi);  // out of reach: its contact has opened
    }
    w.moved = 0.0;
  }
  ++rebuilds_;
}

void Engine::start_forces() {
  auto& p = particles;
  const std::size_t n = p.size();
  const double gx = model.gx, gy = model.gy;
  for (std::size_t k = 0; k < n; ++k) {
    p.fx[k] = p.m[k] * gx;
    p.fy[k] = p.m[k] * gy;
    p.tq[k] = 0.0;
  }
}

void Engine::wall_forces(double dt_shear) {
  auto& p = particles;
  for (std::size_t wi = 0; wi < walls.size(); ++wi) {
    auto& w = walls[wi];
    w.force_x = ExactSum{};
    w.force_y = ExactSum{};
    w.dashpot = ExactSum{};
    w.contact_speed = ExactSum{};
    w.contacts = 0;
    double max_ov = -std::numeric_limits<double>::infinity();
    const WallLaw law(w, model.damping);
    const bool frictional = w.frictional();
    for (const Index k : w.candidates) {
      const double ov = wall_overlap(w, p.x[k], p.y[k], p.r[k]);
      max_ov = std::max(max_ov, ov);
      if (ov <= 0.0) {
        if (frictional) p.release_wall_slot(k, wi);
        continue;
      }
      const WallForce f = law(ov, wall_closing_rate(w, p.vx[k], p.vy[k]), p.m[k], p.inv_m[k]);
      if (f.damped) w.dashpot.add(f.c);
      w.contact_speed.add(p.vx[k] * w.nx + p.vy[k] * w.ny);
      double fx = f.f * w.nx, fy = f.f * w.ny;
      if (frictional) {
        double* us = p.take_wall_slot(k, wi);
        if (!us)
          throw InstabilityError("disk " + std::to_string(p.id[k]) + " touches frictional wall " + w.name +
                                 " and two other frictional walls at once; a disk holds at most two frictional wall "
                                 "contacts (is a corner narrower than the disk?)");
        const double vs = wall_shear_rate(w, p.vx[k], p.vy[k], p.w[k], p.r[k]);
        *us += vs * dt_shear;
        const double fs = law.shear(f.f, *us, vs, p.m[k], p.inv_m[k]);
        // The force on the disk is F_n n - F_s s, s = (-n_y, n_x) (core/laws/wall.hpp).
        fx += fs * w.ny;
        fy -= fs * w.nx;
        p.tq[k] += fs * p.r[k];
      }
      p.fx[k] += fx;
      p.fy[k] += fy;
      w.force_x.add(-fx);
      w.force_y.add(-fy);
      ++w.contacts;
    }
    w.min_gap = -max_ov;
  }
}

void Engine::compute_forces(double dt_shear, std::int64_t step) {
  events.clear();
  broken_here_.clear();
  const bool has_bonds = bonds.size() > 0;
  const bool viscous = model.damping.viscous();
  start_forces();
#ifdef BDEM_NO_BOND_KERNEL
  // Benchmark build only (benchmarks/RESULTS.md, "A scene pays only for what it uses"): the
  // bonded kernels are not compiled at all, to measure what their presence costs a scene
  // without bonds. Such a build refuses bonds.
  if (has_bonds) throw std::logic_error("bdem was built with BDEM_NO_BOND_KERNEL: no bond law");
  const bool bonded = false;
#else
  const bool bonded = has_bonds;
  if (bonded) viscous ? pair_forces<true, true>(dt_shear, step) : pair_forces<true, false>(dt_shear, step);
#endif
  if (!bonded) viscous ? pair_forces<false, true>(dt_shear, step) : pair_forces<false, false>(dt_shear, step);
  wall_forces(dt_shear);
  for (const auto& [key, mode] : broken_here_) bonds.mark_broken(key, mode);
  for (const auto& ev : events) ++counts.broken[static_cast<int>(ev.mode)];
}

double Engine::step_serial(std::int64_t step) {
  return step_serial(step, [](StepPhase) {});
}

}  // namespace bdem
