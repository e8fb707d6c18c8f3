// The pair loop: the contact laws of every row of the pair table, one row at a time or eight
// (Engine::simd, Engine::lane_backend), and the forces summed onto the disks in row order.
//
// One body, Engine::pair_lanes, evaluates rows over a lane type V (core/lanes.hpp): the
// kinematics (core/geometry.hpp), the frictional law and the intact bond (core/laws/), each lane
// the IEEE operations of one row in one order (no fused multiply-adds: the build has
// -ffp-contract=off). Bonded rows that may fail this evaluation (|F_s| not certainly under the
// envelope, or tension at R_t) are left to the one-row code, which evaluates the envelope and
// records the failure and its event.
//
// The laws are chosen once per evaluation (Engine::OneType, Engine::TypePairs): with one type the
// engine's frictional and bond laws, their constants hoisted out of the loop, at either width;
// with several (ModelParams::types) a second instantiation of the one-row body that takes each
// row's laws from the pair-of-types table by the two disks' types.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <type_traits>

#include "core/engine.hpp"
#include "core/geometry.hpp"
#include "core/lane_dispatch.hpp"

namespace bdem {

/// Constants of one force evaluation, the same for every row.
struct Engine::PairConsts {
  double dt_shear;
  std::int64_t step;
  std::size_t n_owned;
  bool clip;
  double two_beta_n, two_beta_s;  ///< twice the dashpots' critical-damping ratios
};

/// Rows of pair_lanes whose bond may fail, with what the exact law needs of them.
template <class V>
struct Engine::RowLanes {
  lane::MaskOf<V> hard;  ///< the rows
  typename lane::Lanes<V>::Idx i, j;
  V xi, yi, ri;  ///< disk i's centre and radius, m
  ContactFrameOf<V> frame;
  PairKinematicsOf<V> kin;
  V us;  ///< u_s with this evaluation's increment, m
  DashpotOf<V> dash;
};

template <class V, bool kBonds, bool kViscous, class T, class R, class Hard>
[[gnu::always_inline]] inline lane::MaskOf<V> Engine::pair_lanes(std::size_t k, lane::MaskOf<V> valid,
                                                                 const PairConsts& pc, Hard&& hard_rows) {
  using L = lane::Lanes<V>;
  using M = lane::MaskOf<V>;
  auto& p = particles;
  auto& c = contacts;
  double* const shear = c.history[ContactStore::kShear].data();
  const V zero(0.0);
  const auto i = L::load_index(c.i.data() + k, valid), j = L::load_index(c.j.data() + k, valid);
  const V xi = L::gather(p.x.data(), i, valid), xj = L::gather(p.x.data(), j, valid);
  const V yi = L::gather(p.y.data(), i, valid), yj = L::gather(p.y.data(), j, valid);
  const V ri = L::gather(p.r.data(), i, valid), rj = L::gather(p.r.data(), j, valid);
  const SeparationOf<V> sep = separation(xi, yi, xj, yj);
  const V rsum = ri + rj;
  M bonded = false;
  if constexpr (kBonds) bonded = L::test_bits(c.flags.data() + k, valid, ContactStore::kBonded);
  // Rows that carry force: touching (a NaN separation counts as touching) or bonded.
  const M act = (valid & !apart(sep, rsum)) | bonded;
  const M off = valid & !act;
  if (lane::any(off)) {
    L::store(shear + k, off, zero);
    L::store(c.fn.data() + k, off, zero);
    L::store(c.fs.data() + k, off, zero);
    L::store(c.fxj.data() + k, off, zero);
    L::store(c.fyj.data() + k, off, zero);
    if constexpr (R::on) {
      L::store(c.history[ContactStore::kRoll].data() + k, off, zero);
      L::store(c.mr.data() + k, off, zero);
    }
  }
  if (lane::none(act)) return act;
  // The row's laws: with one type the engine's own, constants of the loop; with several, the
  // pair of types' (one row at a time).
  const FrictionalLaw* fl = &friction_;
  const BondLaw* bl = &bond_law_;
  const RollingLaw* rl = &rolling_;
  if constexpr (std::is_same_v<T, TypePairs>) {
    static_assert(std::is_same_v<V, double>, "several types take the one-row loop");
    const PairLaws& q = pair_laws_[n_types_ * p.type[i] + p.type[j]];
    fl = &q.friction;
    bl = &q.bond;
    rl = &q.rolling;
  }
  const FrictionalLaw& friction = *fl;
  const BondLaw& bond_law = *bl;

  const ContactFrameOf<V> fr = contact_frame(sep, rsum);
  const RelativeMotionOf<V> rel{L::gather(p.vx.data(), j, act) - L::gather(p.vx.data(), i, act),
                                L::gather(p.vy.data(), j, act) - L::gather(p.vy.data(), i, act)};
  const V wi = L::gather(p.w.data(), i, act), wj = L::gather(p.w.data(), j, act);
  PairKinematicsOf<V> kin{fr.un, zero, shear_rate(fr, rel, wi, ri, wj, rj)};
  const V us = L::load(shear + k, act) + kin.vs * pc.dt_shear;
  // Without dashpots zeros, whose terms then add +0 to the springs' forces.
  DashpotOf<V> dash{zero, zero};
  if constexpr (kViscous) {
    dash = pair_dashpot(pc.two_beta_n, pc.two_beta_s,
                        L::gather(p.inv_m.data(), i, act) + L::gather(p.inv_m.data(), j, act));
    kin.vn = closing_rate(fr, rel);
  }

  PairForceOf<V> f{zero, zero};
  V u = us;
  const M fric = act & !bonded;
  if (lane::any(fric)) {
    V uf = us;
    const PairForceOf<V> ff = friction(fr.un, uf, friction.dashpot(dash, kin), pc.clip);
    f.fn = lane::select(fric, ff.fn, f.fn);
    f.fs = lane::select(fric, ff.fs, f.fs);
    u = lane::select(fric, uf, u);
  }
  // Rolling resistance of the unbonded rows: a couple on the two disks (core/laws/rolling.hpp);
  // zero on a bonded row, and reset with the contact when it opens (F_n = 0 there).
  V moment = zero;
  if constexpr (R::on) {
    double* const roll = c.history[ContactStore::kRoll].data();
    V theta = zero;
    if (lane::any(fric)) {
      theta = L::load(roll + k, fric) + (wj - wi) * pc.dt_shear;
      const V m = (*rl)(f.fn, theta, ri * rj / rsum);
      const lane::MaskOf<V> closed = fric & (fr.un > 0.0);
      moment = lane::select(closed, m, zero);
      theta = lane::select(closed, theta, zero);
    }
    L::store(roll + k, act, theta);
  }
  M hard = false;
  if constexpr (kBonds) {
    const M bd = act & bonded;
    if (lane::any(bd)) {
      const BondSpringsOf<V> s = bond_law.springs(fr.un, us);
      hard = bd & !bond_surely_intact(bond_law.bond, s.fn, s.fs);
      const PairForceOf<V> fb = bond_law.intact(s, kin, dash);
      f.fn = lane::select(bd, fb.fn, f.fn);
      f.fs = lane::select(bd, fb.fs, f.fs);
    }
  }
  const M done = act & !hard;
  const Force2Of<V> fj = force_on_j(f, fr);
  L::store(shear + k, done, u);
  L::store(c.fn.data() + k, done, f.fn);
  L::store(c.fs.data() + k, done, f.fs);
  L::store(c.fxj.data() + k, done, fj.x);
  L::store(c.fyj.data() + k, done, fj.y);
  if constexpr (R::on) L::store(c.mr.data() + k, act, moment);
  if (lane::any(hard)) hard_rows(RowLanes<V>{hard, i, j, xi, yi, ri, fr, kin, us, dash}, bond_law);
  return act;
}

[[gnu::noinline]] void Engine::bond_row_exact(std::size_t k, const RowLanes<double>& r, const PairConsts& pc,
                                              const BondLaw& law) {
  auto& p = particles;
  auto& c = contacts;
  double us = r.us;
  const BondLaw::Result res = law(r.kin, us, r.dash, pc.clip);
  if (res.broke != BreakMode::None) {
    c.flags[k] = static_cast<std::uint8_t>(c.flags[k] & ~ContactStore::kBonded);
    // Every rank that evaluates the pair records the failure in its registry; only the owner of
    // the lower id reports it, so that it is counted once.
    const PairKey key = ContactStore::key(p, r.i, r.j);
    broken_here_.push_back({key, res.broke});
    if (r.i < pc.n_owned) {
      const double cx = r.xi + r.frame.nx * (r.ri - 0.5 * r.kin.un);
      const double cy = r.yi + r.frame.ny * (r.ri - 0.5 * r.kin.un);
      events.push_back({pc.step, key, res.broke, res.at_failure.fn, res.at_failure.fs, cx, cy});
    }
  }
  const Force2Of<double> fj = force_on_j(res.force, r.frame);
  c.history[ContactStore::kShear][k] = us;
  c.fn[k] = res.force.fn;
  c.fs[k] = res.force.fs;
  c.fxj[k] = fj.x;
  c.fyj[k] = fj.y;
  if (!c.mr.empty()) {
    c.mr[k] = 0.0;
    c.history[ContactStore::kRoll][k] = 0.0;
  }
}

// Inlined into the one-row loop: no call per row.
template <bool kBonds, bool kViscous, class T, class R>
[[gnu::always_inline]] inline bool Engine::pair_row(std::size_t k, const PairConsts& pc) {
  return pair_lanes<double, kBonds, kViscous, T, R>(
      k, true, pc, [&](const RowLanes<double>& r, const BondLaw& law) { bond_row_exact(k, r, pc, law); });
}

template <bool kBonds, bool kViscous, class R>
[[gnu::noinline]] void Engine::pair_row_outline(std::size_t k, const PairConsts& pc) {
  pair_row<kBonds, kViscous, OneType, R>(k, pc);
}

namespace {
/// Adds row k's force to its two disks (the force on j, its opposite on i, and each disk's
/// torque F_s r about its centre), and with rolling resistance (R) its couple, -M on i, M on j.
template <class R>
inline void add_row_force(const ContactStore& c, const double* __restrict r, double* __restrict fx,
                          double* __restrict fy, double* __restrict tq, std::size_t k) {
  const Index i = c.i[k], j = c.j[k];
  const double fxj = c.fxj[k], fyj = c.fyj[k], fs = c.fs[k];
  fx[i] -= fxj;
  fy[i] -= fyj;
  tq[i] += fs * r[i];
  fx[j] += fxj;
  fy[j] += fyj;
  tq[j] += fs * r[j];
  if constexpr (R::on) {
    tq[i] -= c.mr[k];
    tq[j] += c.mr[k];
  }
}
}  // namespace

// Eight rows at a time; the bonded rows that may fail go to pair_row, one at a time. The
// forces are added to the disks afterwards, block by block, in row order as the one-row loop
// adds them.
template <class V, bool kBonds, bool kViscous, class R>
void Engine::pair_forces_lanes(const PairConsts& pc) {
  using L = lane::Lanes<V>;
  auto& p = particles;
  const std::size_t rows = contacts.size();
  const double* r = p.r.data();
  double *fx = p.fx.data(), *fy = p.fy.data(), *tq = p.tq.data();
  constexpr std::size_t kBlock = 512;
  alignas(64) std::uint32_t active[kBlock];
  for (std::size_t k0 = 0; k0 < rows; k0 += kBlock) {
    const std::size_t nb = std::min(kBlock, rows - k0);
    std::size_t na = 0;
    for (std::size_t b0 = 0; b0 < nb; b0 += L::width) {
      const std::size_t k = k0 + b0;
      const auto act = pair_lanes<V, kBonds, kViscous, OneType, R>(
          k, L::first(nb - b0), pc, [&](const RowLanes<V>& h, const BondLaw&) {
            lane::for_each_lane(h.hard, [&](std::size_t l) { pair_row_outline<kBonds, kViscous, R>(k + l, pc); });
          });
      na += L::append(active + na, act, static_cast<std::uint32_t>(k));
    }
    for (std::size_t a = 0; a < na; ++a) add_row_force<R>(contacts, r, fx, fy, tq, active[a]);
  }
}

template <bool kBonds, bool kViscous, class T, class R>
[[gnu::noinline]] void Engine::pair_forces_rows(const PairConsts& pc) {
  auto& p = particles;
  const std::size_t rows = contacts.size();
  const double* r = p.r.data();
  double *fx = p.fx.data(), *fy = p.fy.data(), *tq = p.tq.data();
  // Added to both disks in row (key) order: each disk's sum runs over its partners in increasing
  // global id, as its adjacency lists them (docs/determinism.md, point 3).
  for (std::size_t k = 0; k < rows; ++k)
    if (pair_row<kBonds, kViscous, T, R>(k, pc)) add_row_force<R>(contacts, r, fx, fy, tq, k);
}

template <bool kBonds, bool kViscous>
void Engine::pair_forces(double dt_shear, std::int64_t step) {
  if (model.material.rolling() != (contacts.history_width() > ContactStore::kRoll))
    throw std::logic_error("Engine: the pair table's history width does not match the rolling law (configure it)");
  if (model.material.rolling())
    pair_forces_with<kBonds, kViscous, Rolling>(dt_shear, step);
  else
    pair_forces_with<kBonds, kViscous, NoRolling>(dt_shear, step);
}

template <bool kBonds, bool kViscous, class R>
void Engine::pair_forces_with(double dt_shear, std::int64_t step) {
  auto& p = particles;
  const PairConsts pc{dt_shear,
                      step,
                      p.n_owned(),
                      model.damping.clip_normal,
                      2.0 * model.damping.normal_ratio,
                      2.0 * model.damping.shear_ratio};
  // The eight-row loop gathers with signed 32-bit indices and numbers its rows so: a rank beyond
  // 2^31 disks or rows takes the one-row loop.
  constexpr std::size_t kLanesMax = std::numeric_limits<std::int32_t>::max();
  // Several types take the one-row loop, which gathers each row's laws by type.
  const bool typed = n_types_ > 1;
  const bool eight = simd && !typed && p.size() <= kLanesMax && contacts.size() <= kLanesMax;
  with_lane_type(eight, lane_backend, [&](auto v) {
    using V = decltype(v);
    if constexpr (std::is_same_v<V, double>) {
      if (typed)
        pair_forces_rows<kBonds, kViscous, TypePairs, R>(pc);
      else
        pair_forces_rows<kBonds, kViscous, OneType, R>(pc);
    } else {
      pair_forces_lanes<V, kBonds, kViscous, R>(pc);
    }
  });
}

template void Engine::pair_forces<false, false>(double, std::int64_t);
template void Engine::pair_forces<false, true>(double, std::int64_t);
#ifndef BDEM_NO_BOND_KERNEL
template void Engine::pair_forces<true, false>(double, std::int64_t);
template void Engine::pair_forces<true, true>(double, std::int64_t);
#endif

}  // namespace bdem
