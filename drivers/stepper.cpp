#include "drivers/stepper.hpp"

#include <chrono>
#include <cmath>

namespace bdem {

namespace {

/// The vote as bits of one integer, for one logical-or reduction over the ranks.
enum VoteBit : int { kRebuild = 1, kStop = 2, kCheckpoint = 4, kRanAway = 8, kTooFast = 16 };

int pack(const StepVote& v) {
  return (v.rebuild ? kRebuild : 0) | (v.stop ? kStop : 0) | (v.checkpoint_due ? kCheckpoint : 0) |
         (v.ran_away ? kRanAway : 0) | (v.too_fast ? kTooFast : 0);
}

StepVote unpack(int bits) {
  StepVote v;
  v.rebuild = (bits & kRebuild) != 0;
  v.stop = (bits & kStop) != 0;
  v.checkpoint_due = (bits & kCheckpoint) != 0;
  v.ran_away = (bits & kRanAway) != 0;
  v.too_fast = (bits & kTooFast) != 0;
  return v;
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

StepVote parallel_step(Engine& e, Domain& d, const Comm& comm, std::int64_t step, const StepHooks& hooks,
                       StepTimes* times) {
  if (hooks.before_kick) hooks.before_kick();
  const double d2 = e.kick_drift();
  const auto c0 = std::chrono::steady_clock::now();
  d.update_ghosts(e);
  const double reach2 = hooks.after_drift ? hooks.after_drift(d2) : d2;
  StepVote mine;
  mine.rebuild = e.needs_rebuild(reach2);
  mine.stop = hooks.stop;
  mine.ran_away = std::isnan(d2);
  mine.too_fast = hooks.max_step > 0 && e.max_step() > hooks.max_step;
  mine.checkpoint_due = hooks.checkpoint_due;
  const StepVote vote = unpack(comm.any_bits(pack(mine)));
  if (vote.ran_away || vote.too_fast) return vote;
  const auto c1 = std::chrono::steady_clock::now();
  if (vote.rebuild) d.rebuild(e);
  if (times) {
    times->ghosts += std::chrono::duration<double>(c1 - c0).count();
    times->rebuild += seconds_since(c1);
  }
  e.compute_forces(e.model.dt, step);
  if (hooks.before_kick) hooks.before_kick();
  e.kick();
  return vote;
}

}  // namespace bdem
