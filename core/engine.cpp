#include "core/engine.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <unordered_set>

namespace bdem {

namespace {
/// Cundall's local damping: f - alpha |f| sign(v). Without branches: in a quasi-static packing the
/// signs of the velocities are random, and a branch on each mispredicts about half the time
/// (measured: the two kicks took half of a specimen generation's time). Multiplying by the sign,
/// +1, -1 or 0, is exact, so the result is the same to the bit as choosing f - d, f + d or f.
inline double damped(double f, double v, double alpha) {
  const double d = alpha * std::fabs(f);
  return f - d * static_cast<double>((v > 0.0) - (v < 0.0));
}
}  // namespace

void Engine::configure(const ModelParams& m) {
  model = m;
  friction_ = FrictionalLaw{m.material.kn, m.material.ks, m.material.mu};
  bond_law_ = BondLaw{m.bond, friction_};
}

namespace {
/// The arrays of the owned disks that the kicks and the drift touch.
struct KickArrays {
  double* __restrict x, * __restrict y, * __restrict vx, * __restrict vy, * __restrict w, * __restrict theta;
  const double* __restrict fx, * __restrict fy, * __restrict tq, * __restrict inv_m, * __restrict inv_I;
  const Motion* __restrict motion;
  explicit KickArrays(ParticleStore& p)
      : x(p.x.data()),
        y(p.y.data()),
        vx(p.vx.data()),
        vy(p.vy.data()),
        w(p.w.data()),
        theta(p.theta.data()),
        fx(p.fx.data()),
        fy(p.fy.data()),
        tq(p.tq.data()),
        inv_m(p.inv_m.data()),
        inv_I(p.inv_I.data()),
        motion(p.motion.data()) {}
};

/// Half kick of disk k: v += h F / m with F locally damped against the velocity (kDamp), and the
/// global damping's -h c v (kGlobal), velocities relative to the damping frame if kFrame;
/// prescribed disks keep their velocity.
template <bool kDamp, bool kFrame, bool kGlobal>
inline void half_kick(const KickArrays& q, std::size_t k, double h, double spin, double a, double c,
                      const DampingFrame& fr) {
  if (q.motion[k] != Motion::Free) return;
  double fx = q.fx[k], fy = q.fy[k], tq = q.tq[k];
  double vx = 0.0, vy = 0.0;
  if constexpr (kDamp || kGlobal) {
    vx = kFrame ? q.vx[k] - (fr.vx0 + fr.exx * (q.x[k] - fr.x0)) : q.vx[k];
    vy = kFrame ? q.vy[k] - (fr.vy0 + fr.eyy * (q.y[k] - fr.y0)) : q.vy[k];
  }
  if constexpr (kDamp) {
    fx = damped(fx, vx, a);
    fy = damped(fy, vy, a);
    tq = damped(tq, q.w[k], a);
  }
  if constexpr (kGlobal) {
    const double hc = h * c;
    q.vx[k] += h * fx * q.inv_m[k] - hc * vx;
    q.vy[k] += h * fy * q.inv_m[k] - hc * vy;
    q.w[k] += spin * tq * q.inv_I[k] - (spin > 0.0 ? hc * q.w[k] : 0.0);
  } else {
    q.vx[k] += h * fx * q.inv_m[k];
    q.vy[k] += h * fy * q.inv_m[k];
    q.w[k] += spin * tq * q.inv_I[k];
  }
}
}  // namespace

template <bool kDamp, bool kFrame, bool kGlobal>
double Engine::kick_drift_loop() {
  const double dt = model.dt, h = 0.5 * dt;
  const double spin = model.rotation ? h : 0.0;
  const double a = model.damping.local_alpha, c = model.damping.global_rate;
  auto& p = particles;
  const KickArrays q(p);
  const double* __restrict x_ref = p.x_ref.data(), * __restrict y_ref = p.y_ref.data();
  const std::size_t n = p.n_owned();
  double max_d2 = 0.0, sum_d2 = 0.0;  // the sum turns NaN or infinite if any position does
  double max_v2 = 0.0;
  const DampingFrame fr = frame;
  for (auto& w : walls) {
    w.px += dt * w.vx;
    w.py += dt * w.vy;
    w.moved += dt * std::hypot(w.vx, w.vy);
  }
  // Drift from the box's map (the identity without a rebuild box: s = 1 and b = 0 give
  // x - x_ref exactly).
  map_ = box_map();
  const BoxMap mp = map_;
  for (std::size_t k = 0; k < n; ++k) {
    half_kick<kDamp, kFrame, kGlobal>(q, k, h, spin, a, c, fr);
    q.x[k] += dt * q.vx[k];
    q.y[k] += dt * q.vy[k];
    q.theta[k] += dt * q.w[k];
    max_v2 = std::max(max_v2, q.vx[k] * q.vx[k] + q.vy[k] * q.vy[k]);
    const double dx = q.x[k] - (mp.sx * x_ref[k] + mp.bx), dy = q.y[k] - (mp.sy * y_ref[k] + mp.by);
    const double d2 = dx * dx + dy * dy;
    max_d2 = std::max(max_d2, d2);
    sum_d2 += d2;
  }
  max_step_ = dt * std::sqrt(max_v2);
  return std::isfinite(sum_d2) ? max_d2 : std::numeric_limits<double>::quiet_NaN();
}

namespace {
/// Calls f(kDamp, kFrame, kGlobal), each a std::bool_constant, for the damping case of `d`, so
/// that the kick loops are compiled once per case; the frame counts only where something damps.
template <class F>
decltype(auto) with_damping_case(const DampingParams& d, bool frame_on, F&& f) {
  using Y = std::true_type;
  using N = std::false_type;
  if (!d.global()) {
    if (!d.local()) return f(N{}, N{}, N{});
    return frame_on ? f(Y{}, Y{}, N{}) : f(Y{}, N{}, N{});
  }
  if (!d.local()) return frame_on ? f(N{}, Y{}, Y{}) : f(N{}, N{}, Y{});
  return frame_on ? f(Y{}, Y{}, Y{}) : f(Y{}, N{}, Y{});
}
}  // namespace

double Engine::kick_drift() {
  return with_damping_case(model.damping, frame.on, [this](auto d, auto f, auto g) {
    return this->template kick_drift_loop<decltype(d)::value, decltype(f)::value, decltype(g)::value>();
  });
}

std::vector<Gid> Engine::runaway(double max_step) const {
  const auto& p = particles;
  std::vector<Gid> bad;
  const double dt = model.dt;
  for (std::size_t k = 0; k < p.n_owned(); ++k) {
    const double dx = p.x[k] - p.x_ref[k], dy = p.y[k] - p.y_ref[k];
    const double step = dt * std::sqrt(p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k]);
    if (!std::isfinite(dx * dx + dy * dy) || !std::isfinite(p.w[k]) || !(step <= max_step)) bad.push_back(p.id[k]);
  }
  std::sort(bad.begin(), bad.end());
  return bad;
}

template <bool kDamp, bool kFrame, bool kGlobal>
void Engine::kick_loop() {
  const double h = 0.5 * model.dt;
  const double spin = model.rotation ? h : 0.0;
  const double a = model.damping.local_alpha, c = model.damping.global_rate;
  const KickArrays q(particles);
  const std::size_t n = particles.n_owned();
  const DampingFrame fr = frame;
  for (std::size_t k = 0; k < n; ++k) half_kick<kDamp, kFrame, kGlobal>(q, k, h, spin, a, c, fr);
}

void Engine::kick() {
  with_damping_case(model.damping, frame.on, [this](auto d, auto f, auto g) {
    this->template kick_loop<decltype(d)::value, decltype(f)::value, decltype(g)::value>();
  });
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
  for (auto& w : walls) {
    w.candidates.clear();
    for (std::size_t k = 0; k < n; ++k) {
      const double gap = (p.x[k] - w.px) * w.nx + (p.y[k] - w.py) * w.ny - p.r[k];
      if (gap < model.skin) w.candidates.push_back(static_cast<Index>(k));
    }
    w.moved = 0.0;
  }
  ++rebuilds_;
}

template <bool kBonds, bool kViscous>
void Engine::pair_forces(double dt_shear, std::int64_t step) {
  auto& p = particles;
  auto& c = contacts;
  const std::size_t rows = c.size();
  const std::size_t n_owned = p.n_owned();
  const bool clip = model.damping.clip_normal;
  const double bn = 2.0 * model.damping.normal_ratio, bs = 2.0 * model.damping.shear_ratio;
  const double sqkn = std::sqrt(model.material.kn), sqks = std::sqrt(model.material.ks);
  double *pfx = p.fx.data(), *pfy = p.fy.data(), *ptq = p.tq.data();
  for (std::size_t k = 0; k < rows; ++k) {
    const Index i = c.i[k], j = c.j[k];
    const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i];
    const double d2 = dx * dx + dy * dy;
    const double rsum = p.r[i] + p.r[j];
    const bool bonded = kBonds && (c.flags[k] & ContactStore::kBonded);
    if (!bonded && d2 >= rsum * rsum) {
      c.us[k] = 0.0;
      c.fn[k] = c.fs[k] = c.fxj[k] = c.fyj[k] = 0.0;
      continue;
    }
    const double d = std::sqrt(d2);
    const double nx = dx / d, ny = dy / d;
    const double un = rsum - d;
    const double dvx = p.vx[j] - p.vx[i], dvy = p.vy[j] - p.vy[i];
    const double vs = -dvx * ny + dvy * nx - (p.w[i] * p.r[i] + p.w[j] * p.r[j]);
    c.us[k] += vs * dt_shear;
    double cn = 0.0, cs = 0.0, un_rate = 0.0;
    if constexpr (kViscous) {
      const double im = p.inv_m[i] + p.inv_m[j];
      const double sq_meff = im > 0.0 ? std::sqrt(1.0 / im) : 0.0;
      cn = bn * sq_meff;
      cs = bs * sq_meff;
      un_rate = -(dvx * nx + dvy * ny);
    }
    PairForce f;
    if (bonded) {
      const auto res = bond_law_(un, c.us[k], un_rate, vs, cn, cs, clip);
      f = res.force;
      if (res.broke != BreakMode::None) {
        c.flags[k] = static_cast<std::uint8_t>(c.flags[k] & ~ContactStore::kBonded);
        // Every rank that evaluates the pair records the failure in its registry; only the
        // owner of the lower id reports it, so that it is counted once.
        const PairKey key = ContactStore::key(p, i, j);
        broken_here_.push_back({key, res.broke});
        if (i < n_owned) {
          const double cx = p.x[i] + nx * (p.r[i] - 0.5 * un), cy = p.y[i] + ny * (p.r[i] - 0.5 * un);
          events.push_back({step, key, res.broke, res.at_failure.fn, res.at_failure.fs, cx, cy});
        }
      }
    } else {
      f = friction_(un, c.us[k], cn * sqkn * un_rate, cs * sqks * vs, clip);
    }
    const double fxj = f.fn * nx + f.fs * ny, fyj = f.fn * ny - f.fs * nx;
    c.fn[k] = f.fn;
    c.fs[k] = f.fs;
    c.fxj[k] = fxj;
    c.fyj[k] = fyj;
    // Added to both disks in row (key) order: each disk's sum runs over its partners in
    // increasing global id, as its adjacency lists them (docs/determinism.md, point 3).
    pfx[i] -= fxj;
    pfy[i] -= fyj;
    ptq[i] += f.fs * p.r[i];
    pfx[j] += fxj;
    pfy[j] += fyj;
    ptq[j] += f.fs * p.r[j];
  }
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

void Engine::wall_forces() {
  auto& p = particles;
  const double beta2 = 2.0 * model.damping.normal_ratio;
  const bool clip = model.damping.clip_normal;
  for (auto& w : walls) {
    w.force_x = ExactSum{};
    w.force_y = ExactSum{};
    w.contacts = 0;
    double max_ov = -std::numeric_limits<double>::infinity();
    const double sqk = std::sqrt(w.kn);
    for (const Index k : w.candidates) {
      const double ov = p.r[k] - ((p.x[k] - w.px) * w.nx + (p.y[k] - w.py) * w.ny);
      max_ov = std::max(max_ov, ov);
      if (ov <= 0.0) continue;
      double f = w.kn * ov;
      if (beta2 > 0.0 && p.inv_m[k] > 0.0) {
        const double rate = -((p.vx[k] - w.vx) * w.nx + (p.vy[k] - w.vy) * w.ny);
        f += beta2 * sqk * std::sqrt(p.m[k]) * rate;
        if (clip && f < 0.0) f = 0.0;
      }
      const double fx = f * w.nx, fy = f * w.ny;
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
  wall_forces();
  for (const auto& [key, mode] : broken_here_) bonds.mark_broken(key, mode);
  for (const auto& ev : events) ++counts.broken[static_cast<int>(ev.mode)];
}

NetworkBound Engine::network_bound() const {
  // Each contact adds k b b^T to the stiffness matrix K over (x, y, theta) of its two disks, with
  // b = (-n, 0 | n, 0) for the normal spring and b = (-t, -r_i | t, -r_j) for the shear spring,
  // t = (-n_y, n_x) (the shear sense of Engine::pair_forces). In A = M^-1/2 K M^-1/2 the term is
  // k c c^T with c = M^-1/2 b, whose row r has absolute sum k |c_r| |c|_1; Gershgorin bounds the
  // largest eigenvalue of A by the largest row sum of |A|, and |A| by the sum of the terms.
  const auto& p = particles;
  const auto& c = contacts;
  const std::size_t n = p.n_owned();
  const double kn_bond = std::max(model.bond.knc, model.bond.knt);
  std::vector<std::vector<Index>> cand;  // the walls' candidates in storage order
  for (const auto& w : walls) {
    cand.push_back(w.candidates);
    std::sort(cand.back().begin(), cand.back().end());
  }
  std::vector<std::size_t> at(walls.size(), 0);
  NetworkBound best;
  for (std::size_t k = 0; k < n; ++k) {
    const double smk = std::sqrt(p.inv_m[k]), sik = model.rotation ? std::sqrt(p.inv_I[k]) : 0.0;
    double rx = 0.0, ry = 0.0, rt = 0.0;
    for (std::uint32_t e = c.adj_start[k]; e < c.adj_start[k + 1]; ++e) {
      const std::uint32_t row = c.adj[e] >> 1;
      const Index o = (c.adj[e] & 1u) ? c.i[row] : c.j[row];
      const double dx = p.x[o] - p.x[k], dy = p.y[o] - p.y[k];
      const double d2 = dx * dx + dy * dy, rs = p.r[k] + p.r[o];
      const bool bonded = (c.flags[row] & ContactStore::kBonded) != 0;
      if (!bonded && !(d2 < rs * rs)) continue;
      const double d = std::sqrt(d2);
      if (!(d > 0.0)) continue;
      const double ax = std::fabs(dx / d), ay = std::fabs(dy / d);
      const double kn = bonded ? kn_bond : model.material.kn, ks = bonded ? model.bond.ks : model.material.ks;
      const double smo = std::sqrt(p.inv_m[o]), sio = model.rotation ? std::sqrt(p.inv_I[o]) : 0.0;
      const double ln = (ax + ay) * (smk + smo);           // |c|_1, normal spring
      const double ls = ln + p.r[k] * sik + p.r[o] * sio;  // |c|_1, shear spring
      rx += kn * ax * smk * ln + ks * ay * smk * ls;
      ry += kn * ay * smk * ln + ks * ax * smk * ls;
      rt += ks * p.r[k] * sik * ls;
    }
    for (std::size_t w = 0; w < walls.size(); ++w) {
      auto& a = at[w];
      while (a < cand[w].size() && cand[w][a] < k) ++a;
      if (a == cand[w].size() || cand[w][a] != k) continue;
      const Wall& W = walls[w];
      const double ov = p.r[k] - ((p.x[k] - W.px) * W.nx + (p.y[k] - W.py) * W.ny);
      if (!(ov > 0.0)) continue;
      const double ax = std::fabs(W.nx), ay = std::fabs(W.ny);
      rx += W.kn * ax * (ax + ay) * p.inv_m[k];
      ry += W.kn * ay * (ax + ay) * p.inv_m[k];
    }
    const double row = std::max({rx, ry, rt});
    if (row > best.omega2 || (row == best.omega2 && row > 0.0 && p.id[k] < best.disk)) best = {row, p.id[k]};
  }
  return best;
}

std::int64_t Engine::form_bonds(const std::vector<PairKey>& keys) {
  const auto& p = particles;
  std::vector<PairKey> local;
  local.reserve(keys.size());
  for (const auto& k : keys)
    if (contacts.find(p, k) >= 0) local.push_back(k);
  const auto added = bonds.add(std::move(local));
  std::int64_t owned = 0;
  const std::size_t n_owned = p.n_owned();
  for (const auto& k : added) {
    const auto row = contacts.find(p, k);
    if (row < 0)
      throw std::runtime_error("bond " + std::to_string(k.lo) + "-" + std::to_string(k.hi) +
                               ": the two particles are not within reach of each other");
    contacts.flags[static_cast<std::size_t>(row)] |= ContactStore::kBonded;
    if (contacts.i[static_cast<std::size_t>(row)] < n_owned) ++owned;
  }
  counts.bonds_formed += owned;
  return owned;
}

namespace {
bool touching(const ParticleStore& p, Index i, Index j) {
  const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i], rs = p.r[i] + p.r[j];
  return dx * dx + dy * dy < rs * rs;
}
}  // namespace

std::int64_t Engine::form_touching_bonds() {
  const auto& p = particles;
  auto& c = contacts;
  // Rows are in key order, so the new keys come sorted and unique.
  std::size_t m = 0;
  for (std::size_t k = 0; k < c.size(); ++k)
    if (touching(p, c.i[k], c.j[k]) && !bonds.known(c.key(p, k))) ++m;
  std::vector<PairKey> added;
  added.reserve(m);
  std::int64_t owned = 0;
  const std::size_t n_owned = p.n_owned();
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (!touching(p, c.i[k], c.j[k])) continue;
    const PairKey key = c.key(p, k);
    if (bonds.known(key)) continue;
    added.push_back(key);
    c.flags[k] |= ContactStore::kBonded;
    if (c.i[k] < n_owned) ++owned;
  }
  bonds.add_sorted(std::move(added));
  counts.bonds_formed += owned;
  return owned;
}

std::vector<PairKey> Engine::touching_pairs() const {
  std::vector<PairKey> out;
  const auto& p = particles;
  const auto& c = contacts;
  for (std::size_t k = 0; k < c.size(); ++k)
    if (touching(p, c.i[k], c.j[k])) out.push_back(c.key(p, k));
  return out;
}

}  // namespace bdem
