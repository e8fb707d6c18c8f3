#pragma once
/// \file progress.hpp
/// The progress line rank 0 writes to a terminal: what the run does, where it is, its steps per
/// second and, in a strain-controlled stage, the time left; rewritten in place at most once a
/// second, cleared before any other line.
#include <chrono>
#include <cstdint>
#include <string>
#include <utility>

namespace bdem {

/// When rank 0 writes its progress line.
enum class Progress {
  Auto,  ///< when stdout is a terminal with a width (on_terminal())
  On     ///< always (under mpirun, whose ranks cannot tell a terminal from a file)
};

/// True if stdout is a terminal of non-zero width: a user's terminal, not a file, a pipe, or the
/// zero-width pseudo-terminal Open MPI gives its ranks.
bool on_terminal();

class ProgressLine {
 public:
  /// Writes lines from now on if `on` (rank 0 of a run that shows one), else never.
  void start(bool on);
  [[nodiscard]] bool on() const { return on_; }
  /// What the run does now ("specimen", "stage 3/5 shear"), and the axial strain at which it ends
  /// (0: not a strain-controlled stage).
  void set_task(std::string task, double target_strain = 0) {
    task_ = std::move(task);
    target_strain_ = target_strain;
  }
  /// Clears the line and starts `task` with its steps counted from 0 (the run after a generation).
  void restart(std::string task);
  /// A line "`where`, R steps/s" with R from `steps` done so far; the first of a task at once,
  /// then once a second.
  void show(const std::string& where, std::int64_t steps);
  /// A line of the run at `step` (once a second), with the stresses p and q (Pa) and the axial
  /// strain eps_a of a boundary if `boundary` (and the time left of a stage that ends at its
  /// target strain, at `strain_rate` 1/s and `dt` s a step).
  void show_step(std::int64_t step, bool boundary, double p, double q, double eps_a, double strain_rate, double dt);
  /// Clears the line (before another line is written).
  void clear() const;

 private:
  void write(const std::string& where, double rate, const std::string& left) const;
  bool on_ = false;
  std::string task_ = "run";
  double target_strain_ = 0;
  std::chrono::steady_clock::time_point last_;
  std::int64_t last_steps_ = 0;
};

}  // namespace bdem
