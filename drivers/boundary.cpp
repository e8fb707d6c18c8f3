/// \file boundary.cpp
/// The box of four rigid walls as a Boundary: its measures reduced over ranks, its servo.
#include "drivers/boundary.hpp"

#include <algorithm>
#include <cmath>

#include "core/measures.hpp"
#include "drivers/run_state.hpp"

namespace bdem {

void WallBoundary::measure() {
  BoxState& b = state_;
  const int idx[4] = {box_.left, box_.right, box_.bottom, box_.top};
  // Exact sums of the forces the particles exert on each wall, reduced over ranks before they
  // are rounded, so that the result does not depend on the decomposition.
  // With a normal dashpot the servo needs the walls' dashpot sums as well.
  const bool viscous = model_.damping.normal_ratio > 0.0;
  ExactSum f[16];
  std::int64_t contacts[4];
  double neg_gap[4];
  for (int k = 0; k < 4; ++k) {
    const auto& w = wall(idx[k]);
    f[2 * k] = w.force_x;
    f[2 * k + 1] = w.force_y;
    f[8 + k] = w.dashpot;
    f[12 + k] = w.contact_speed;
    contacts[k] = w.contacts;
    neg_gap[k] = -w.min_gap;
  }
  comm_.sum(f, 16);
  comm_.sum(contacts, 4);
  // The gaps only steer a wall that touches nothing (servo): reduced only then.
  if (contacts[0] == 0 || contacts[1] == 0 || contacts[2] == 0 || contacts[3] == 0) comm_.max(neg_gap, 4);
  b.valid = true;
  b.lx = wall(box_.right).px - wall(box_.left).px;
  b.ly = wall(box_.top).py - wall(box_.bottom).py;
  const double t = model_.material.thickness;
  for (int k = 0; k < 4; ++k) {
    const auto& w = wall(idx[k]);
    // Outward push on the wall, -(F . n) with n the inward unit normal (+-x or +-y exactly).
    const double push = w.nx != 0.0 ? -w.nx * f[2 * k].value() : -w.ny * f[2 * k + 1].value();
    b.sigma[k] = push / ((k < 2 ? b.ly : b.lx) * t);
    b.contacts[k] = contacts[k];
    b.gap[k] = -neg_gap[k];
    b.dashpot[k] = viscous ? f[8 + k].value() : 0.0;
    b.contact_speed[k] = contacts[k] > 0 ? f[12 + k].value() / static_cast<double>(contacts[k]) : 0.0;
  }
}

std::array<double, 2> WallBoundary::centre() const {
  return {0.5 * (wall(box_.left).px + wall(box_.right).px), 0.5 * (wall(box_.bottom).py + wall(box_.top).py)};
}

std::array<double, 4> WallBoundary::extent() const {
  return {wall(box_.left).px, wall(box_.bottom).py, wall(box_.right).px, wall(box_.top).py};
}

DampingFrame WallBoundary::affine_field() const { return box_affine_field(engine_.walls, box_); }

bool WallBoundary::stresses_within(const double target[2], double tol) const {
  bool ok = true;
  for (int k = 0; k < 4; ++k) {
    const double t = target[k / 2];
    ok = ok && std::fabs(state_.sigma[k] - t) <= tol * t;
  }
  return ok;
}

double WallBoundary::largest_stress_error(const double target[2]) const {
  double worst = 0;
  for (int k = 0; k < 4; ++k) {
    const double t = target[k / 2];
    worst = std::max(worst, std::fabs(state_.sigma[k] - t) / t);
  }
  return worst;
}

void WallBoundary::servo(const double target[2], const bool active[2], bool paired, double gain, double vmax) {
  const BoxState& b = state_;
  const double t = model_.material.thickness, dt = model_.dt;
  auto reading = [&](int k, int w) {
    return ServoWallReading{b.sigma[k], b.contacts[k], wall(w).kn, b.dashpot[k], b.gap[k], b.contact_speed[k]};
  };
  // Each wall moves at u along its inward normal; the two walls of a pair by opposite velocities,
  // exactly, so that the pair's centre stays put.
  auto move = [&](int w, double u) {
    wall(w).vx = u * wall(w).nx;
    wall(w).vy = u * wall(w).ny;
  };
  auto axis = [&](ServoPair& pair, ServoPair& one, ServoPair& two, int k1, int w1, int w2, double target, double len) {
    const ServoWallReading a = reading(k1, w1), c = reading(k1 + 1, w2);
    if (paired) {
      const double u = pair.speed(a, c, target, len, t, gain, vmax, dt);
      move(w1, u);
      move(w2, u);
    } else {
      move(w1, one.speed(a, a, target, len, t, gain, vmax, dt));
      move(w2, two.speed(c, c, target, len, t, gain, vmax, dt));
    }
  };
  if (active[0]) axis(servo_.sides, servo_.left, servo_.right, 0, box_.left, box_.right, target[0], b.ly);
  if (active[1]) axis(servo_.platens, servo_.bottom, servo_.top, 2, box_.bottom, box_.top, target[1], b.lx);
}

void WallBoundary::close_platens(double v) {
  Wall& top = wall(box_.top);
  Wall& bottom = wall(box_.bottom);
  top.vx = bottom.vx = 0.0;
  top.vy = -v;
  bottom.vy = v;
}

void WallBoundary::stop() {
  servo_.reset();
  for (auto& w : engine_.walls) w.vx = w.vy = 0.0;
}

void Boundary::archive(StateArchive& a) {
  archive_reference(a, width0_, height0_);
  archive_state(a);
}

void Boundary::archive_reference(StateArchive& a, double& width0, double& height0) {
  a.field("strain_reference.lx", width0);
  a.field("strain_reference.ly", height0);
}

void WallBoundary::archive_state(StateArchive& a) {
  state_.archive(a, "box.");
  servo_.archive(a, "servo.");
}

void WallBoundary::archive_at_rest(StateArchive& a) {
  double width0 = 0, height0 = 0;
  archive_reference(a, width0, height0);
  BoxState state;
  state.archive(a, "box.");
  BoxServo servo;
  servo.archive(a, "servo.");
}

void BoxState::archive(StateArchive& a, const std::string& prefix) {
  a.field(prefix + "valid", valid);
  a.field(prefix + "lx", lx);
  a.field(prefix + "ly", ly);
  static const char* const kWalls[4] = {"left", "right", "bottom", "top"};
  for (int k = 0; k < 4; ++k) {
    const std::string w = prefix + kWalls[k] + ".";
    a.field(w + "sigma", sigma[k]);
    a.field(w + "contacts", contacts[k]);
    a.field(w + "gap", gap[k]);
    a.field(w + "dashpot", dashpot[k]);
    a.field(w + "contact_speed", contact_speed[k]);
  }
}

void BoxServo::archive(StateArchive& a, const std::string& prefix) {
  left.archive(a, prefix + "left.");
  right.archive(a, prefix + "right.");
  bottom.archive(a, prefix + "bottom.");
  top.archive(a, prefix + "top.");
  sides.archive(a, prefix + "sides.");
  platens.archive(a, prefix + "platens.");
}

}  // namespace bdem
