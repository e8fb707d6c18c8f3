#pragma once
/// \file boundary.hpp
/// The specimen's boundary as the run sees it: what it measures of the specimen (its size, the
/// stresses it exerts, its centre), the homogeneous deformation it imposes (from which local
/// damping and the kinetic energy split are measured), and how the stages load it (a stress servo
/// per axis, the platens closing at a given speed). The run, its statistics, its outputs and its
/// stages know the boundary only through this interface: a flexible membrane or a periodic cell is
/// another implementation of it. WallBoundary, the box of four rigid walls, is the one there is.
///
/// Sign conventions: stresses > 0 in compression, Pa; x is the lateral axis (the side walls), y
/// the axial one (the platens); velocities in m/s along +x, +y.
#include <array>
#include <cstdint>
#include <string>

#include "core/engine.hpp"
#include "core/walls.hpp"
#include "drivers/servo.hpp"
#include "parallel/comm.hpp"

namespace bdem {

class StateArchive;

/// A specimen boundary (see the file comment). Every call that measures is collective: every rank
/// makes it at the same step and gets the same result, whatever the decomposition.
class Boundary {
 public:
  Boundary() = default;
  Boundary(const Boundary&) = delete;
  Boundary& operator=(const Boundary&) = delete;
  virtual ~Boundary() = default;

  /// Measures the boundary's state from the last force evaluation (the values below). Collective.
  /// \pre every rank calls it after the same force evaluation
  /// \post width(), height(), sxx(), syy() are the same on every rank, whatever the decomposition
  virtual void measure() = 0;
  /// Width (x) and height (y) of the specimen inside the boundary at the last measure(), m.
  [[nodiscard]] virtual double width() const = 0;
  [[nodiscard]] virtual double height() const = 0;
  /// Mean normal stress the boundary exerts along x and along y at the last measure(), Pa.
  [[nodiscard]] virtual double sxx() const = 0;
  [[nodiscard]] virtual double syy() const = 0;
  /// Area inside the boundary at the last measure(), m^2.
  [[nodiscard]] virtual double area() const = 0;
  /// The boundary's centre now, m. Like extent() and affine_field(), the same on every rank
  /// without a reduction (every rank holds the whole boundary: the walls).
  [[nodiscard]] virtual std::array<double, 2> centre() const = 0;
  /// The box the boundary spans now: x_min, y_min, x_max, y_max, m.
  [[nodiscard]] virtual std::array<double, 4> extent() const = 0;
  /// The homogeneous deformation the boundary imposes as it moves now (a DampingFrame that is on).
  [[nodiscard]] virtual DampingFrame affine_field() const = 0;

  /// Every part of the boundary holds its axis' target within tol: |sigma - target| <= tol target
  /// (targets: x, y; Pa) at the last measure().
  [[nodiscard]] virtual bool stresses_within(const double target[2], double tol) const = 0;
  /// The largest |sigma - target| / target of the boundary's parts at the last measure() (targets:
  /// x, y; Pa).
  [[nodiscard]] virtual double largest_stress_error(const double target[2]) const = 0;

  /// Moves the boundary along each active axis (x, y) so that its stress meets the axis' target
  /// (Pa), from the last measure(): each axis' two sides as a pair about the axis' centre
  /// (paired) or each on its own (drivers/servo.hpp). The other axis keeps its motion. `gain` is
  /// the servo's alpha, `vmax` the cap of a side's speed, m/s.
  virtual void servo(const double target[2], const bool active[2], bool paired, double gain, double vmax) = 0;
  /// The platens (the y sides) close at `v` each (m/s, > 0 closing), without sideways motion.
  virtual void close_platens(double v) = 0;
  /// The boundary at rest (and every wall of the scene with it), the servo's memory cleared.
  virtual void stop() = 0;

  /// Saves or restores the boundary's part of a checkpoint: the strain reference, the measured
  /// state and the servo's.
  void archive(StateArchive& a);

  /// Takes the size at the last measure() as the strain reference.
  void set_strain_reference() {
    width0_ = width();
    height0_ = height();
  }
  /// Axial strain eps_a = (h0 - h) / h0 (> 0 shortening) and volumetric strain
  /// eps_v = (A0 - A) / A0 (> 0 contraction) from the strain reference, at the last measure().
  [[nodiscard]] double eps_a() const { return (height0_ - height()) / height0_; }
  [[nodiscard]] double eps_v() const {
    const double a0 = reference_area();
    return (a0 - area()) / a0;
  }
  /// Height at the strain reference, m.
  [[nodiscard]] double reference_height() const { return height0_; }
  /// Mean stress p = (syy + sxx) / 2 and deviator q = (syy - sxx) / 2, Pa.
  [[nodiscard]] double p() const { return 0.5 * (syy() + sxx()); }
  [[nodiscard]] double q() const { return 0.5 * (syy() - sxx()); }

 protected:
  /// Area at the strain reference, m^2 (w0 h0: the area of a rectangle).
  [[nodiscard]] virtual double reference_area() const { return width0_ * height0_; }
  /// Saves or restores the measured state and the servo's (archive()).
  virtual void archive_state(StateArchive& a) = 0;
  /// Saves or restores the strain reference, named as every checkpoint names it.
  static void archive_reference(StateArchive& a, double& width0, double& height0);

 private:
  double width0_ = 0, height0_ = 0;  ///< size at the strain reference, m
};

/// State of the box of four walls, reduced over ranks (identical on every rank).
struct BoxState {
  bool valid = false;
  double lx = 0, ly = 0;           ///< width and height inside the walls, m
  double sigma[4] = {0, 0, 0, 0};  ///< normal stress on left, right, bottom, top, Pa (> 0 compression)
  std::int64_t contacts[4] = {0, 0, 0, 0};
  double gap[4] = {0, 0, 0, 0};  ///< smallest gap between each wall and a disk, m (< 0: overlap)
  /// Sum of the normal dashpot coefficients of each wall's contacts, N s/m (Wall::dashpot).
  double dashpot[4] = {0, 0, 0, 0};
  /// Mean velocity of each wall's contacts along its inward normal, m/s (Wall::contact_speed).
  double contact_speed[4] = {0, 0, 0, 0};
  /// Saves or restores every field, named PREFIX + field (walls by name).
  void archive(StateArchive& a, const std::string& prefix);
  [[nodiscard]] double sxx() const { return 0.5 * (sigma[0] + sigma[1]); }
  [[nodiscard]] double syy() const { return 0.5 * (sigma[2] + sigma[3]); }
};

/// The stress controllers of a box: each wall's on its own (ServoWalls "each"), and each pair's.
struct BoxServo {
  ServoPair left, right, bottom, top;  ///< each wall on its own
  ServoPair sides, platens;            ///< left and right together; bottom and top together
  void reset() {
    for (ServoPair* s : {&left, &right, &bottom, &top, &sides, &platens}) s->reset();
  }
  void archive(StateArchive& a, const std::string& prefix);
};

/// The box of four rigid, frictionless walls of the engine (normals +x, -x, +y, -y: left, right,
/// bottom, top), each pushed by its contacts with the wall law (core/laws/wall.hpp).
class WallBoundary final : public Boundary {
 public:
  /// `model` gives the disks' thickness, the time step and whether contacts have a normal dashpot.
  /// \pre box.complete(), its walls those of `engine`; engine, comm and model outlive the boundary
  WallBoundary(Engine& engine, const Comm& comm, const ModelParams& model, const WallBox& box)
      : engine_(engine), comm_(comm), model_(model), box_(box) {}

  void measure() override;
  [[nodiscard]] double width() const override { return state_.lx; }
  [[nodiscard]] double height() const override { return state_.ly; }
  [[nodiscard]] double sxx() const override { return state_.sxx(); }
  [[nodiscard]] double syy() const override { return state_.syy(); }
  [[nodiscard]] double area() const override { return state_.lx * state_.ly; }
  [[nodiscard]] std::array<double, 2> centre() const override;
  [[nodiscard]] std::array<double, 4> extent() const override;
  [[nodiscard]] DampingFrame affine_field() const override;
  [[nodiscard]] bool stresses_within(const double target[2], double tol) const override;
  [[nodiscard]] double largest_stress_error(const double target[2]) const override;
  void servo(const double target[2], const bool active[2], bool paired, double gain, double vmax) override;
  void close_platens(double v) override;
  void stop() override;

  [[nodiscard]] const BoxState& state() const { return state_; }
  /// The fields of archive() for a run without a boundary: every checkpoint has the same fields.
  static void archive_at_rest(StateArchive& a);

 protected:
  void archive_state(StateArchive& a) override;

 private:
  [[nodiscard]] Wall& wall(int k) { return engine_.walls[static_cast<std::size_t>(k)]; }
  [[nodiscard]] const Wall& wall(int k) const { return engine_.walls[static_cast<std::size_t>(k)]; }
  Engine& engine_;
  const Comm& comm_;
  const ModelParams& model_;
  WallBox box_;
  BoxState state_;
  BoxServo servo_;
};

}  // namespace bdem
