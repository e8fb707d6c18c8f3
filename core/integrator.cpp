// Velocity Verlet's kicks and drift over the owned disks (core/integrator.hpp), one disk at a
// time or eight (Engine::simd, Engine::lane_backend).
#include "core/integrator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/engine.hpp"
#include "core/lane_dispatch.hpp"

namespace bdem {

namespace {
KickConsts kick_consts(const ModelParams& m, const DampingFrame& fr) {
  const double h = 0.5 * m.dt;
  return {
      h,     m.rotation ? h : 0.0, m.damping.local_alpha, m.damping.global_rate, fr.x0, fr.y0, fr.vx0, fr.vy0, fr.exx,
      fr.eyy};
}
static_assert(static_cast<int>(Motion::Free) == 0);
}  // namespace

template <class V, class D>
double Engine::kick_drift_loop() {
  using L = lane::Lanes<V>;
  using M = lane::MaskOf<V>;
  constexpr std::size_t W = L::width;
  const double dt = model.dt;
  auto& p = particles;
  const KickArrays q(p);
  const KickConsts kc = kick_consts(model, frame);
  const double* __restrict x_ref = p.x_ref.data();
  const double* __restrict y_ref = p.y_ref.data();
  const std::size_t n = p.n_owned();
  for (auto& w : walls) {
    w.px += dt * w.vx;
    w.py += dt * w.vy;
    w.moved += dt * std::hypot(w.vx, w.vy);
  }
  // Drift from the box's map (the identity without a rebuild box: s = 1 and b = 0 give
  // x - x_ref exactly).
  map_ = box_map();
  const BoxMap mp = map_;
  // The largest squares are exact in any order of the disks (the maximum ignores a NaN, as
  // lane::max does); the sum, per lane and then over the lanes, only says whether every drift
  // is finite.
  V max_d2(0.0), sum_d2(0.0), max_v2(0.0);
  for (std::size_t k = 0; k < n; k += W) {
    const M valid = L::first(n - k);
    const M free = L::equal_byte(q.motion + k, valid, static_cast<std::uint8_t>(Motion::Free));
    const VelocitiesOf<V> v = half_kick<V, D>(q, k, valid, free, kc);
    const V x = L::load(q.x + k, valid) + dt * v.vx;
    const V y = L::load(q.y + k, valid) + dt * v.vy;
    L::store(q.x + k, valid, x);
    L::store(q.y + k, valid, y);
    L::store(q.theta + k, valid, L::load(q.theta + k, valid) + dt * v.w);
    const V v2 = v.vx * v.vx + v.vy * v.vy;
    max_v2 = lane::select(valid, lane::max(max_v2, v2), max_v2);
    const V dx = x - (mp.sx * L::load(x_ref + k, valid) + mp.bx);
    const V dy = y - (mp.sy * L::load(y_ref + k, valid) + mp.by);
    const V d2 = dx * dx + dy * dy;
    max_d2 = lane::select(valid, lane::max(max_d2, d2), max_d2);
    sum_d2 = lane::select(valid, sum_d2 + d2, sum_d2);
  }
  max_step_ = dt * std::sqrt(L::reduce_max(max_v2));
  return std::isfinite(L::reduce_sum(sum_d2)) ? L::reduce_max(max_d2) : std::numeric_limits<double>::quiet_NaN();
}

template <class V, class D>
void Engine::kick_loop() {
  using L = lane::Lanes<V>;
  using M = lane::MaskOf<V>;
  const KickArrays q(particles);
  const KickConsts kc = kick_consts(model, frame);
  const std::size_t n = particles.n_owned();
  for (std::size_t k = 0; k < n; k += L::width) {
    const M valid = L::first(n - k);
    const M free = L::equal_byte(q.motion + k, valid, static_cast<std::uint8_t>(Motion::Free));
    half_kick<V, D>(q, k, valid, free, kc);
  }
}

double Engine::kick_drift() {
  return with_lane_type(simd, lane_backend, [this](auto v) {
    return with_damping(model.damping, frame.on,
                        [this](auto d) { return this->template kick_drift_loop<decltype(v), decltype(d)>(); });
  });
}

void Engine::kick() {
  with_lane_type(simd, lane_backend, [this](auto v) {
    with_damping(model.damping, frame.on, [this](auto d) { this->template kick_loop<decltype(v), decltype(d)>(); });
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

}  // namespace bdem
