#pragma once
/// \file integrator.hpp
/// The half kick of velocity Verlet with its damping, written once over a lane type V
/// (core/lanes.hpp): one disk or eight at a time, the same IEEE operations in the same order.
///
/// A half kick of a free disk is v += h F / m and omega += h' T / I, with h = dt/2 and h' = h
/// (0 without rotation). Cundall's local damping replaces each component of F and T by
/// f - alpha |f| sign(v) (kLocal); global damping adds -h c v and -h c omega (kGlobal); with a
/// damping frame (DampingFrame) v is measured from its affine field. Disks of prescribed motion
/// keep their velocity. The drift and the loops over the disks are Engine::kick_drift and
/// Engine::kick (core/integrator.cpp).
#include <type_traits>

#include "core/lanes.hpp"
#include "core/params.hpp"
#include "core/particle_store.hpp"

namespace bdem {

struct DampingFrame;

/// Which damping terms the half kick applies, as an empty type per combination, so that each
/// loop is compiled once per case. The frame counts only where something damps.
template <bool kLocal, bool kGlobal, bool kFrame>
struct Damping {
  static constexpr bool local = kLocal;
  static constexpr bool global = kGlobal;
  static constexpr bool frame = kFrame && (kLocal || kGlobal);
};

/// Calls f(Damping<...>{}) for the damping of `d`, measured from the frame if `frame_on`.
template <class F>
decltype(auto) with_damping(const DampingParams& d, bool frame_on, F&& f) {
  const auto flag = [](bool b, auto&& g) -> decltype(auto) { return b ? g(std::true_type{}) : g(std::false_type{}); };
  return flag(d.local(), [&](auto local) -> decltype(auto) {
    return flag(d.global(), [&](auto global) -> decltype(auto) {
      return flag(frame_on && (d.local() || d.global()), [&](auto frame) -> decltype(auto) {
        return f(Damping<decltype(local)::value, decltype(global)::value, decltype(frame)::value>{});
      });
    });
  });
}

/// The arrays of the owned disks that the kicks and the drift touch.
struct KickArrays {
  double* __restrict x, * __restrict y, * __restrict vx, * __restrict vy, * __restrict w, * __restrict theta;
  const double* __restrict fx, * __restrict fy, * __restrict tq, * __restrict inv_m, * __restrict inv_I;
  const std::uint8_t* __restrict motion;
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
        motion(reinterpret_cast<const std::uint8_t*>(p.motion.data())) {}
};

/// Constants of one half kick.
struct KickConsts {
  double h;                           ///< dt/2, s
  double spin;                        ///< dt/2 with rotation, 0 without, s
  double alpha;                       ///< Cundall's coefficient
  double c;                           ///< global damping rate, 1/s
  double x0, y0, vx0, vy0, exx, eyy;  ///< the damping frame (DampingFrame)
};

/// Cundall's local damping: f - alpha |f| sign(v). Multiplying by the sign, +1, -1 or 0, is exact,
/// so the result is the same to the bit as choosing f - d, f + d or f.
template <class V>
V damped(const V& f, const V& v, double alpha) {
  const V d = alpha * lane::abs(f);
  return f - d * lane::sign(v);
}

/// Velocities of one disk or eight.
template <class V>
struct VelocitiesOf {
  V vx, vy;  ///< m/s
  V w;       ///< spin, rad/s (counter-clockwise)
};

/// The velocities of disks k.. (lanes `valid`) after the half kick: stored for the free ones
/// (lanes `free`), the others keep theirs.
template <class V, class D>
VelocitiesOf<V> half_kick(const KickArrays& q, std::size_t k, lane::MaskOf<V> valid, lane::MaskOf<V> free,
                          const KickConsts& kc) {
  using L = lane::Lanes<V>;
  VelocitiesOf<V> v{L::load(q.vx + k, valid), L::load(q.vy + k, valid), L::load(q.w + k, valid)};
  if (lane::none(free)) return v;
  V fx = L::load(q.fx + k, free), fy = L::load(q.fy + k, free), tq = L::load(q.tq + k, free);
  // The velocity in the damping frame.
  V rvx(0.0), rvy(0.0);
  if constexpr (D::local || D::global) {
    rvx = v.vx;
    rvy = v.vy;
    if constexpr (D::frame) {
      rvx = v.vx - (kc.vx0 + kc.exx * (L::load(q.x + k, free) - kc.x0));
      rvy = v.vy - (kc.vy0 + kc.eyy * (L::load(q.y + k, free) - kc.y0));
    }
  }
  if constexpr (D::local) {
    fx = damped(fx, rvx, kc.alpha);
    fy = damped(fy, rvy, kc.alpha);
    tq = damped(tq, v.w, kc.alpha);
  }
  const V im = L::load(q.inv_m + k, free), ii = L::load(q.inv_I + k, free);
  V dvx = kc.h * fx * im, dvy = kc.h * fy * im, dw = kc.spin * tq * ii;
  if constexpr (D::global) {
    const double hc = kc.h * kc.c;
    dvx = dvx - hc * rvx;
    dvy = dvy - hc * rvy;
    dw = dw - (kc.spin > 0.0 ? hc * v.w : V(0.0));
  }
  v.vx = lane::select(free, v.vx + dvx, v.vx);
  v.vy = lane::select(free, v.vy + dvy, v.vy);
  v.w = lane::select(free, v.w + dw, v.w);
  L::store(q.vx + k, free, v.vx);
  L::store(q.vy + k, free, v.vy);
  L::store(q.w + k, free, v.w);
  return v;
}

}  // namespace bdem
