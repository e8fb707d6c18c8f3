#include "drivers/progress.hpp"

#include <fmt/format.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cstdio>

namespace bdem {

bool on_terminal() {
  // A terminal has a width. Open MPI gives every rank a pseudo-terminal of width 0 for its
  // output, whether mpirun's own output is a terminal or a file (open-mpi/ompi#7868), so under
  // mpirun this is false and the progress line needs --progress.
  winsize w{};
  return isatty(fileno(stdout)) != 0 && ioctl(fileno(stdout), TIOCGWINSZ, &w) == 0 && w.ws_col > 0;
}

void ProgressLine::start(bool on) {
  on_ = on;
  last_ = std::chrono::steady_clock::now();
}

void ProgressLine::restart(std::string task) {
  clear();
  last_steps_ = 0;
  task_ = std::move(task);
}

void ProgressLine::show(const std::string& where, std::int64_t steps) {
  if (!on_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  // The first line at once (a generation says what it does from its start), then once a second.
  if (since < 1.0 && last_steps_ != 0) return;
  const double rate = static_cast<double>(steps - last_steps_) / since;
  last_ = now;
  last_steps_ = steps;
  write(where, rate, "");
}

void ProgressLine::show_step(std::int64_t step, bool boundary, double p, double q, double eps_a, double strain_rate,
                             double dt) {
  if (!on_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  if (since < 1.0) return;
  const double rate = static_cast<double>(step - last_steps_) / since;
  last_ = now;
  last_steps_ = step;
  std::string where = fmt::format("step {}", step);
  std::string left;
  if (boundary) {
    where += fmt::format(", p {:.4g} kPa, q {:.4g} kPa, eps_a {:.4f}", 1e-3 * p, 1e-3 * q, eps_a);
    if (strain_rate > 0 && target_strain_ > eps_a && rate > 0)
      left = fmt::format(", {:.0f} s left in this stage", (target_strain_ - eps_a) / (strain_rate * dt) / rate);
  }
  write(where, rate, left);
}

void ProgressLine::write(const std::string& where, double rate, const std::string& left) const {
  std::fprintf(stdout, "\r%-100s", fmt::format("bdem: {}: {}, {:.0f} steps/s{}", task_, where, rate, left).c_str());
  std::fflush(stdout);
}

void ProgressLine::clear() const {
  if (on_) std::fprintf(stdout, "\r%-100s\r", "");
}

}  // namespace bdem
