#include "core/engine.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <unordered_set>

#if BDEM_PAIR_SIMD
#include <immintrin.h>
#endif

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

#if BDEM_PAIR_SIMD
/// Cundall's damping of eight forces, as damped() does it lane by lane: f - alpha |f| sgn(v).
inline __m512d damped8(__m512d f, __m512d v, __m512d alpha) {
  const __m512d zero = _mm512_setzero_pd();
  const __m512d d = _mm512_mul_pd(alpha, _mm512_andnot_pd(_mm512_set1_pd(-0.0), f));
  __m512d sgn = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(v, zero, _CMP_LT_OQ), zero, _mm512_set1_pd(-1.0));
  sgn = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(v, zero, _CMP_GT_OQ), sgn, _mm512_set1_pd(1.0));
  return _mm512_sub_pd(f, _mm512_mul_pd(d, sgn));
}

/// The velocities of disks k..k+7 (lanes `valid`) after half_kick, lane by lane its operations;
/// stored for the free ones (lanes `free`), the others keep theirs.
struct Velocities8 {
  __m512d vx, vy, w;
};
template <bool kDamp, bool kFrame, bool kGlobal>
inline Velocities8 half_kick8(const KickArrays& q, std::size_t k, __mmask8 valid, __mmask8 free, double h, double spin,
                              double a, double c, const DampingFrame& fr) {
  Velocities8 v{_mm512_maskz_loadu_pd(valid, q.vx + k), _mm512_maskz_loadu_pd(valid, q.vy + k),
                _mm512_maskz_loadu_pd(valid, q.w + k)};
  if (!free) return v;
  const __m512d zero = _mm512_setzero_pd();
  __m512d fx = _mm512_maskz_loadu_pd(free, q.fx + k), fy = _mm512_maskz_loadu_pd(free, q.fy + k);
  __m512d tq = _mm512_maskz_loadu_pd(free, q.tq + k);
  __m512d rvx = zero, rvy = zero;  // velocity in the damping frame
  if constexpr (kDamp || kGlobal) {
    rvx = v.vx;
    rvy = v.vy;
    if constexpr (kFrame) {
      const __m512d x = _mm512_maskz_loadu_pd(free, q.x + k), y = _mm512_maskz_loadu_pd(free, q.y + k);
      rvx = _mm512_sub_pd(
          v.vx, _mm512_add_pd(_mm512_set1_pd(fr.vx0),
                              _mm512_mul_pd(_mm512_set1_pd(fr.exx), _mm512_sub_pd(x, _mm512_set1_pd(fr.x0)))));
      rvy = _mm512_sub_pd(
          v.vy, _mm512_add_pd(_mm512_set1_pd(fr.vy0),
                              _mm512_mul_pd(_mm512_set1_pd(fr.eyy), _mm512_sub_pd(y, _mm512_set1_pd(fr.y0)))));
    }
  }
  if constexpr (kDamp) {
    const __m512d alpha = _mm512_set1_pd(a);
    fx = damped8(fx, rvx, alpha);
    fy = damped8(fy, rvy, alpha);
    tq = damped8(tq, v.w, alpha);
  }
  const __m512d H = _mm512_set1_pd(h), S = _mm512_set1_pd(spin);
  const __m512d im = _mm512_maskz_loadu_pd(free, q.inv_m + k), ii = _mm512_maskz_loadu_pd(free, q.inv_I + k);
  __m512d dvx = _mm512_mul_pd(_mm512_mul_pd(H, fx), im), dvy = _mm512_mul_pd(_mm512_mul_pd(H, fy), im);
  __m512d dw = _mm512_mul_pd(_mm512_mul_pd(S, tq), ii);
  if constexpr (kGlobal) {
    const __m512d hc = _mm512_set1_pd(h * c);
    dvx = _mm512_sub_pd(dvx, _mm512_mul_pd(hc, rvx));
    dvy = _mm512_sub_pd(dvy, _mm512_mul_pd(hc, rvy));
    dw = _mm512_sub_pd(dw, spin > 0.0 ? _mm512_mul_pd(hc, v.w) : zero);
  }
  v.vx = _mm512_mask_add_pd(v.vx, free, v.vx, dvx);
  v.vy = _mm512_mask_add_pd(v.vy, free, v.vy, dvy);
  v.w = _mm512_mask_add_pd(v.w, free, v.w, dw);
  _mm512_mask_storeu_pd(q.vx + k, free, v.vx);
  _mm512_mask_storeu_pd(q.vy + k, free, v.vy);
  _mm512_mask_storeu_pd(q.w + k, free, v.w);
  return v;
}

/// Lanes of disks k..k+7 (of n) that exist, and those of them that are free.
inline void lanes8(const KickArrays& q, std::size_t k, std::size_t n, __mmask8& valid, __mmask8& free) {
  valid = static_cast<__mmask8>(n - k >= 8 ? 0xFFu : (1u << (n - k)) - 1u);
  static_assert(static_cast<int>(Motion::Free) == 0);
  const __m128i motion = _mm_maskz_loadu_epi8(valid, reinterpret_cast<const void*>(q.motion + k));
  free = static_cast<__mmask8>(_mm_mask_cmpeq_epi8_mask(valid, motion, _mm_setzero_si128()));
}
#endif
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
#if BDEM_PAIR_SIMD
  if (simd) {
    // Eight disks at a time, lane by lane the loop below. The largest squares are exact in any
    // order (the maximum ignores a NaN as std::max does here); the sum only says whether every
    // drift is finite.
    const __m512d DT = _mm512_set1_pd(dt), SX = _mm512_set1_pd(mp.sx), BX = _mm512_set1_pd(mp.bx);
    const __m512d SY = _mm512_set1_pd(mp.sy), BY = _mm512_set1_pd(mp.by);
    __m512d vmax_d2 = _mm512_setzero_pd(), vsum_d2 = _mm512_setzero_pd(), vmax_v2 = _mm512_setzero_pd();
    for (std::size_t k = 0; k < n; k += 8) {
      __mmask8 valid, free;
      lanes8(q, k, n, valid, free);
      const Velocities8 v = half_kick8<kDamp, kFrame, kGlobal>(q, k, valid, free, h, spin, a, c, fr);
      const __m512d x = _mm512_add_pd(_mm512_maskz_loadu_pd(valid, q.x + k), _mm512_mul_pd(DT, v.vx));
      const __m512d y = _mm512_add_pd(_mm512_maskz_loadu_pd(valid, q.y + k), _mm512_mul_pd(DT, v.vy));
      _mm512_mask_storeu_pd(q.x + k, valid, x);
      _mm512_mask_storeu_pd(q.y + k, valid, y);
      _mm512_mask_storeu_pd(q.theta + k, valid,
                            _mm512_add_pd(_mm512_maskz_loadu_pd(valid, q.theta + k), _mm512_mul_pd(DT, v.w)));
      const __m512d v2 = _mm512_add_pd(_mm512_mul_pd(v.vx, v.vx), _mm512_mul_pd(v.vy, v.vy));
      vmax_v2 = _mm512_mask_max_pd(vmax_v2, valid, v2, vmax_v2);
      const __m512d dx =
          _mm512_sub_pd(x, _mm512_add_pd(_mm512_mul_pd(SX, _mm512_maskz_loadu_pd(valid, x_ref + k)), BX));
      const __m512d dy =
          _mm512_sub_pd(y, _mm512_add_pd(_mm512_mul_pd(SY, _mm512_maskz_loadu_pd(valid, y_ref + k)), BY));
      const __m512d d2 = _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy));
      vmax_d2 = _mm512_mask_max_pd(vmax_d2, valid, d2, vmax_d2);
      vsum_d2 = _mm512_mask_add_pd(vsum_d2, valid, vsum_d2, d2);
    }
    alignas(64) double l_d2[8], l_v2[8], l_sum[8];
    _mm512_store_pd(l_d2, vmax_d2);
    _mm512_store_pd(l_v2, vmax_v2);
    _mm512_store_pd(l_sum, vsum_d2);
    for (int l = 0; l < 8; ++l) {
      max_d2 = std::max(max_d2, l_d2[l]);
      max_v2 = std::max(max_v2, l_v2[l]);
      sum_d2 += l_sum[l];
    }
  } else
#endif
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
#if BDEM_PAIR_SIMD
  if (simd) {
    for (std::size_t k = 0; k < n; k += 8) {
      __mmask8 valid, free;
      lanes8(q, k, n, valid, free);
      half_kick8<kDamp, kFrame, kGlobal>(q, k, valid, free, h, spin, a, c, fr);
    }
    return;
  }
#endif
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

/// Constants of one force evaluation, the same for every row.
struct Engine::PairConsts {
  double dt_shear;
  std::int64_t step;
  std::size_t n_owned;
  bool clip;
  double bn, bs;      ///< twice the dashpot ratios
  double sqkn, sqks;  ///< sqrt of the material's kn and ks
};

// Inlined into the one-row loop: no call per row.
template <bool kBonds, bool kViscous>
[[gnu::always_inline]] inline bool Engine::pair_row(std::size_t k, const PairConsts& pc) {
  auto& p = particles;
  auto& c = contacts;
  const Index i = c.i[k], j = c.j[k];
  const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i];
  const double d2 = dx * dx + dy * dy;
  const double rsum = p.r[i] + p.r[j];
  const bool bonded = kBonds && (c.flags[k] & ContactStore::kBonded);
  if (!bonded && d2 >= rsum * rsum) {
    c.us[k] = 0.0;
    c.fn[k] = c.fs[k] = c.fxj[k] = c.fyj[k] = 0.0;
    return false;
  }
  const double d = std::sqrt(d2);
  const double nx = dx / d, ny = dy / d;
  const double un = rsum - d;
  const double dvx = p.vx[j] - p.vx[i], dvy = p.vy[j] - p.vy[i];
  const double vs = -dvx * ny + dvy * nx - (p.w[i] * p.r[i] + p.w[j] * p.r[j]);
  c.us[k] += vs * pc.dt_shear;
  double cn = 0.0, cs = 0.0, un_rate = 0.0;
  if constexpr (kViscous) {
    const double im = p.inv_m[i] + p.inv_m[j];
    const double sq_meff = im > 0.0 ? std::sqrt(1.0 / im) : 0.0;
    cn = pc.bn * sq_meff;
    cs = pc.bs * sq_meff;
    un_rate = -(dvx * nx + dvy * ny);
  }
  PairForce f;
  if (bonded) {
    const auto res = bond_law_(un, c.us[k], un_rate, vs, cn, cs, pc.clip);
    f = res.force;
    if (res.broke != BreakMode::None) {
      c.flags[k] = static_cast<std::uint8_t>(c.flags[k] & ~ContactStore::kBonded);
      // Every rank that evaluates the pair records the failure in its registry; only the
      // owner of the lower id reports it, so that it is counted once.
      const PairKey key = ContactStore::key(p, i, j);
      broken_here_.push_back({key, res.broke});
      if (i < pc.n_owned) {
        const double cx = p.x[i] + nx * (p.r[i] - 0.5 * un), cy = p.y[i] + ny * (p.r[i] - 0.5 * un);
        events.push_back({pc.step, key, res.broke, res.at_failure.fn, res.at_failure.fs, cx, cy});
      }
    }
  } else {
    f = friction_(un, c.us[k], cn * pc.sqkn * un_rate, cs * pc.sqks * vs, pc.clip);
  }
  c.fn[k] = f.fn;
  c.fs[k] = f.fs;
  c.fxj[k] = f.fn * nx + f.fs * ny;
  c.fyj[k] = f.fn * ny - f.fs * nx;
  return true;
}

namespace {
/// Adds row k's force to its two disks (the force on j, its opposite on i, and each disk's
/// torque F_s r about its centre).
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
}
}  // namespace

template <bool kBonds, bool kViscous>
void Engine::pair_forces(double dt_shear, std::int64_t step) {
  auto& p = particles;
  const PairConsts pc{dt_shear,
                      step,
                      p.n_owned(),
                      model.damping.clip_normal,
                      2.0 * model.damping.normal_ratio,
                      2.0 * model.damping.shear_ratio,
                      std::sqrt(model.material.kn),
                      std::sqrt(model.material.ks)};
#if BDEM_PAIR_SIMD
  // The eight-row loop gathers with signed 32-bit indices and numbers its rows so: a rank beyond
  // 2^31 disks or rows takes the one-row loop.
  constexpr std::size_t kLanesMax = std::numeric_limits<std::int32_t>::max();
  if (simd && p.size() <= kLanesMax && contacts.size() <= kLanesMax) {
    pair_forces_simd<kBonds, kViscous>(pc);
    return;
  }
#endif
  const std::size_t rows = contacts.size();
  const double* r = p.r.data();
  double *fx = p.fx.data(), *fy = p.fy.data(), *tq = p.tq.data();
  // Added to both disks in row (key) order: each disk's sum runs over its partners in
  // increasing global id, as its adjacency lists them (docs/determinism.md, point 3).
  for (std::size_t k = 0; k < rows; ++k)
    if (pair_row<kBonds, kViscous>(k, pc)) add_row_force(contacts, r, fx, fy, tq, k);
}

#if BDEM_PAIR_SIMD
template <bool kBonds, bool kViscous>
[[gnu::noinline]] void Engine::pair_row_outline(std::size_t k, const PairConsts& pc) {
  pair_row<kBonds, kViscous>(k, pc);
}

namespace {
inline __m512d v_abs(__m512d a, __m512d sign) { return _mm512_andnot_pd(sign, a); }
/// copysign(mag, s) for mag >= 0 (the sign bit of s on |mag|).
inline __m512d v_copysign(__m512d mag, __m512d s, __m512d sign) {
  return _mm512_or_pd(_mm512_andnot_pd(sign, mag), _mm512_and_pd(sign, s));
}
}  // namespace

// Eight rows at a time, each lane the same IEEE operations in the same order as pair_row (no
// fused multiply-adds: the build has -ffp-contract=off), so every lane gives pair_row's bits.
// Bonded rows that may fail this step (|F_s| not certainly under the envelope, or tension at
// R_t) are left to pair_row, which handles the failure and its event. The forces are added to
// the disks afterwards, block by block, in row order as the scalar loop adds them.
template <bool kBonds, bool kViscous>
void Engine::pair_forces_simd(const PairConsts& pc) {
  auto& p = particles;
  auto& c = contacts;
  const std::size_t rows = c.size();
  if (rows == 0) return;
  const double *x = p.x.data(), *y = p.y.data(), *r = p.r.data();
  const double *vx = p.vx.data(), *vy = p.vy.data(), *w = p.w.data(), *inv_m = p.inv_m.data();
  double *fx = p.fx.data(), *fy = p.fy.data(), *tq = p.tq.data();
  const Index *ci = c.i.data(), *cj = c.j.data();
  const std::uint8_t* flags = c.flags.data();
  double *us = c.us.data(), *fn = c.fn.data(), *fs = c.fs.data(), *fxj = c.fxj.data(), *fyj = c.fyj.data();

  const __m512d zero = _mm512_setzero_pd(), sign = _mm512_set1_pd(-0.0), one = _mm512_set1_pd(1.0);
  const __m512d dts = _mm512_set1_pd(pc.dt_shear);
  // Frictional law.
  const __m512d kn = _mm512_set1_pd(friction_.kn), ks = _mm512_set1_pd(friction_.ks);
  const __m512d mu = _mm512_set1_pd(friction_.mu);
  const __m512d sqkn = _mm512_set1_pd(pc.sqkn), sqks = _mm512_set1_pd(pc.sqks);
  const __m512d bn = _mm512_set1_pd(pc.bn), bs = _mm512_set1_pd(pc.bs);
  // Bond law and the cheap sufficient test of bond_failure.
  const BondParams& bp = bond_law_.bond;
  const __m512d knc = _mm512_set1_pd(bp.knc), knt = _mm512_set1_pd(bp.knt), bks = _mm512_set1_pd(bp.ks);
  const __m512d sq_knc = _mm512_set1_pd(bond_law_.sq_knc), sq_knt = _mm512_set1_pd(bond_law_.sq_knt);
  const __m512d sq_bks = _mm512_set1_pd(bond_law_.sq_ks);
  const __m512d rt = _mm512_set1_pd(bp.Rt), neg_rt = _mm512_set1_pd(-bp.Rt), rs = _mm512_set1_pd(bp.Rs);
  const __m512d margin = _mm512_set1_pd(1.0 - 1e-12);
  const __m128i bonded_bit = _mm_set1_epi8(static_cast<char>(ContactStore::kBonded));
  const __m256i lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const bool clip = pc.clip;

  constexpr std::size_t kBlock = 512;
  alignas(64) std::uint32_t active[kBlock];
  for (std::size_t k0 = 0; k0 < rows; k0 += kBlock) {
    const std::size_t nb = std::min(kBlock, rows - k0);
    std::size_t na = 0;
    for (std::size_t b0 = 0; b0 < nb; b0 += 8) {
      const std::size_t k = k0 + b0;
      const std::size_t left = nb - b0;
      const auto mv = static_cast<__mmask8>(left >= 8 ? 0xFFu : (1u << left) - 1u);
      const __m256i ii = _mm256_maskz_loadu_epi32(mv, ci + k), jj = _mm256_maskz_loadu_epi32(mv, cj + k);
      const __m512d xi = _mm512_mask_i32gather_pd(zero, mv, ii, x, 8),
                    xj = _mm512_mask_i32gather_pd(zero, mv, jj, x, 8);
      const __m512d yi = _mm512_mask_i32gather_pd(zero, mv, ii, y, 8),
                    yj = _mm512_mask_i32gather_pd(zero, mv, jj, y, 8);
      const __m512d ri = _mm512_mask_i32gather_pd(zero, mv, ii, r, 8),
                    rj = _mm512_mask_i32gather_pd(zero, mv, jj, r, 8);
      const __m512d dx = _mm512_sub_pd(xj, xi), dy = _mm512_sub_pd(yj, yi);
      const __m512d d2 = _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy));
      const __m512d rsum = _mm512_add_pd(ri, rj);
      // Apart: not d2 >= rsum^2 (a NaN separation counts as touching, as in pair_row).
      const __mmask8 touch = _mm512_mask_cmp_pd_mask(mv, d2, _mm512_mul_pd(rsum, rsum), _CMP_NGE_UQ);
      __mmask8 bonded = 0;
      if constexpr (kBonds)
        bonded = static_cast<__mmask8>(_mm_mask_test_epi8_mask(mv, _mm_maskz_loadu_epi8(mv, flags + k), bonded_bit));
      const auto act = static_cast<__mmask8>(touch | bonded);
      const auto apart = static_cast<__mmask8>(mv & ~act);
      if (apart) {
        _mm512_mask_storeu_pd(us + k, apart, zero);
        _mm512_mask_storeu_pd(fn + k, apart, zero);
        _mm512_mask_storeu_pd(fs + k, apart, zero);
        _mm512_mask_storeu_pd(fxj + k, apart, zero);
        _mm512_mask_storeu_pd(fyj + k, apart, zero);
      }
      if (!act) continue;
      const __m512d d = _mm512_maskz_sqrt_pd(act, d2);
      const __m512d nx = _mm512_maskz_div_pd(act, dx, d), ny = _mm512_maskz_div_pd(act, dy, d);
      const __m512d un = _mm512_sub_pd(rsum, d);
      const __m512d vxi = _mm512_mask_i32gather_pd(zero, act, ii, vx, 8);
      const __m512d vxj = _mm512_mask_i32gather_pd(zero, act, jj, vx, 8);
      const __m512d vyi = _mm512_mask_i32gather_pd(zero, act, ii, vy, 8);
      const __m512d vyj = _mm512_mask_i32gather_pd(zero, act, jj, vy, 8);
      const __m512d wi = _mm512_mask_i32gather_pd(zero, act, ii, w, 8);
      const __m512d wj = _mm512_mask_i32gather_pd(zero, act, jj, w, 8);
      const __m512d dvx = _mm512_sub_pd(vxj, vxi), dvy = _mm512_sub_pd(vyj, vyi);
      // -dvx ny + dvy nx - (w_i r_i + w_j r_j)
      const __m512d vs =
          _mm512_sub_pd(_mm512_add_pd(_mm512_mul_pd(_mm512_xor_pd(dvx, sign), ny), _mm512_mul_pd(dvy, nx)),
                        _mm512_add_pd(_mm512_mul_pd(wi, ri), _mm512_mul_pd(wj, rj)));
      const __m512d us_new = _mm512_add_pd(_mm512_maskz_loadu_pd(act, us + k), _mm512_mul_pd(vs, dts));
      // Dashpot coefficients over sqrt(k), 2 beta sqrt(m_eff), and the closing rate; without
      // dashpots pair_row's zeros, so that its sums come out alike (cn sqrt(kn) u_n' is +0).
      __m512d cn = zero, cs = zero, un_rate = zero;
      if constexpr (kViscous) {
        const __m512d im = _mm512_add_pd(_mm512_mask_i32gather_pd(zero, act, ii, inv_m, 8),
                                         _mm512_mask_i32gather_pd(zero, act, jj, inv_m, 8));
        const __mmask8 has_mass = _mm512_mask_cmp_pd_mask(act, im, zero, _CMP_GT_OQ);
        const __m512d sq_meff = _mm512_maskz_sqrt_pd(has_mass, _mm512_maskz_div_pd(has_mass, one, im));
        cn = _mm512_mul_pd(bn, sq_meff);
        cs = _mm512_mul_pd(bs, sq_meff);
        un_rate = _mm512_xor_pd(_mm512_add_pd(_mm512_mul_pd(dvx, nx), _mm512_mul_pd(dvy, ny)), sign);
      }

      __m512d f_n = zero, f_s = zero, u_s = us_new;
      const auto fric = static_cast<__mmask8>(act & ~bonded);
      if (fric) {
        // FrictionalLaw: no force and u_s = 0 while u_n <= 0.
        const __mmask8 open = _mm512_mask_cmp_pd_mask(fric, un, zero, _CMP_LE_OQ);
        const __m512d fn_visc = _mm512_mul_pd(_mm512_mul_pd(cn, sqkn), un_rate);
        __m512d n_f = _mm512_add_pd(_mm512_mul_pd(kn, un), fn_visc);
        if (clip) n_f = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(n_f, zero, _CMP_LT_OQ), n_f, zero);
        const __m512d limit = _mm512_mul_pd(mu, _mm512_maskz_mov_pd(_mm512_cmp_pd_mask(n_f, zero, _CMP_GT_OQ), n_f));
        const __m512d fs_el = _mm512_mul_pd(ks, us_new);
        const __mmask8 slide = _mm512_mask_cmp_pd_mask(fric, v_abs(fs_el, sign), limit, _CMP_GT_OQ);
        const __m512d fs_slide = v_copysign(limit, fs_el, sign);
        __m512d fs_stick = _mm512_add_pd(fs_el, _mm512_mul_pd(_mm512_mul_pd(cs, sqks), vs));
        fs_stick = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(v_abs(fs_stick, sign), limit, _CMP_GT_OQ), fs_stick,
                                        v_copysign(limit, fs_stick, sign));
        const __m512d s_f = _mm512_mask_blend_pd(slide, fs_stick, fs_slide);
        const __m512d u_f = _mm512_mask_blend_pd(slide, us_new, _mm512_maskz_div_pd(slide, fs_slide, ks));
        f_n = _mm512_mask_blend_pd(fric, f_n, _mm512_mask_blend_pd(open, n_f, zero));
        f_s = _mm512_mask_blend_pd(fric, f_s, _mm512_mask_blend_pd(open, s_f, zero));
        u_s = _mm512_mask_blend_pd(fric, u_s, _mm512_mask_blend_pd(open, u_f, zero));
      }
      __mmask8 hard = 0;
      if constexpr (kBonds) {
        const auto bd = static_cast<__mmask8>(act & bonded);
        if (bd) {
          // BondLaw while intact: F_n = k_n u_n (knc in compression, knt in tension), F_s = k_s u_s,
          // each plus a zero dashpot term.
          const __mmask8 compressed = _mm512_cmp_pd_mask(un, zero, _CMP_GE_OQ);
          const __m512d kb = _mm512_mask_blend_pd(compressed, knt, knc);
          const __m512d fn_el = _mm512_mul_pd(kb, un), fs_el = _mm512_mul_pd(bks, us_new);
          const __mmask8 tension = _mm512_mask_cmp_pd_mask(bd, fn_el, neg_rt, _CMP_LE_OQ);
          const __m512d xr = _mm512_maskz_div_pd(bd, fn_el, rt);
          const __m512d t = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(xr, zero, _CMP_LT_OQ), one, _mm512_add_pd(one, xr));
          const __m512d safe = _mm512_mul_pd(_mm512_mul_pd(rs, t), margin);
          const __mmask8 sure = _mm512_mask_cmp_pd_mask(bd, v_abs(fs_el, sign), safe, _CMP_LT_OQ);
          hard = static_cast<__mmask8>(bd & ~(sure & ~tension));
          // Each dashpot at its branch's stiffness, or + 0.0 where its ratio is zero.
          const __m512d sq_kb = _mm512_mask_blend_pd(compressed, sq_knt, sq_knc);
          const __m512d n_visc = _mm512_maskz_mov_pd(_mm512_cmp_pd_mask(cn, zero, _CMP_NEQ_UQ),
                                                     _mm512_mul_pd(_mm512_mul_pd(cn, sq_kb), un_rate));
          const __m512d s_visc = _mm512_maskz_mov_pd(_mm512_cmp_pd_mask(cs, zero, _CMP_NEQ_UQ),
                                                     _mm512_mul_pd(_mm512_mul_pd(cs, sq_bks), vs));
          f_n = _mm512_mask_blend_pd(bd, f_n, _mm512_add_pd(fn_el, n_visc));
          f_s = _mm512_mask_blend_pd(bd, f_s, _mm512_add_pd(fs_el, s_visc));
        }
      }
      const auto done = static_cast<__mmask8>(act & ~hard);
      _mm512_mask_storeu_pd(us + k, done, u_s);
      _mm512_mask_storeu_pd(fn + k, done, f_n);
      _mm512_mask_storeu_pd(fs + k, done, f_s);
      _mm512_mask_storeu_pd(fxj + k, done, _mm512_add_pd(_mm512_mul_pd(f_n, nx), _mm512_mul_pd(f_s, ny)));
      _mm512_mask_storeu_pd(fyj + k, done, _mm512_sub_pd(_mm512_mul_pd(f_n, ny), _mm512_mul_pd(f_s, nx)));
      for (unsigned h = hard; h != 0; h &= h - 1)
        pair_row_outline<kBonds, kViscous>(k + static_cast<std::size_t>(__builtin_ctz(h)), pc);
      _mm256_mask_compressstoreu_epi32(active + na, act,
                                       _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(k)), lanes));
      na += static_cast<std::size_t>(__builtin_popcount(act));
    }
    // Added to both disks in row (key) order, as the scalar loop adds them.
    for (std::size_t a = 0; a < na; ++a) add_row_force(c, r, fx, fy, tq, active[a]);
  }
}
#endif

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
    w.dashpot = ExactSum{};
    w.contact_speed = ExactSum{};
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
        const double c = beta2 * sqk * std::sqrt(p.m[k]);
        f += c * rate;
        w.dashpot.add(c);
        if (clip && f < 0.0) f = 0.0;
      }
      w.contact_speed.add(p.vx[k] * w.nx + p.vy[k] * w.ny);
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
