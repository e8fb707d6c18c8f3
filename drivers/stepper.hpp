#pragma once
/// \file stepper.hpp
/// The parallel time step: velocity Verlet of each rank's engine with its domain of the
/// decomposition (core/engine.hpp for the phases, parallel/domain.hpp for the communication).
///
///   before_kick(); kick_drift();  update_ghosts();  [after_drift()]  vote;  [rebuild]
///   compute_forces();  before_kick(); kick()
///
/// The vote is one reduction over the ranks that carries every decision the ranks must take
/// together at this step (StepVote), so that every rank rebuilds, stops or checkpoints at the same
/// step.
#include <cstdint>
#include <functional>

#include "core/engine.hpp"
#include "parallel/comm.hpp"
#include "parallel/domain.hpp"

namespace bdem {

/// The decisions of one step, the same on every rank (reduced as a logical or).
struct StepVote {
  bool rebuild = false;         ///< a disk may have met one that is not in the neighbour list
  bool stop = false;            ///< a rank received SIGTERM or SIGINT
  bool checkpoint_due = false;  ///< rank 0's wall clock says a timed checkpoint is due
  bool ran_away = false;        ///< a disk's position is not finite (or beyond any bound)
  bool too_fast = false;        ///< a disk moved more than the step's limit (half the skin)
};

/// What a caller adds to a step.
struct StepHooks {
  /// Called before each of the two half kicks (sets the damping frame, for instance); may be empty.
  std::function<void()> before_kick;
  /// Called after the drift and the ghost refresh with the largest squared drift of an owned disk
  /// (Engine::kick_drift, NaN for a disk that ran away); returns the squared distance the rebuild
  /// test takes (the drift, or more where the disks also grow). Empty: the drift itself.
  std::function<double(double)> after_drift;
  /// A disk that moves further than this in one step votes too_fast (m); 0: no such test.
  double max_step = 0;
  /// This rank votes for a timed checkpoint (rank 0 reads its clock; the others pass false).
  bool checkpoint_due = false;
  /// This rank votes to stop (a signal it received).
  bool stop = false;
};

/// Time spent communicating, rank 0's view (summary.json).
struct StepTimes {
  double ghosts = 0;   ///< ghost refreshes and the vote, s
  double rebuild = 0;  ///< rebuilds: migration, ghost lists, pair table, s
};

/// Advances `e` by one step of e.model.dt on the decomposition `d`; `step` is the step number the
/// force evaluation stamps on break events.
/// \pre every rank calls it with the same step, the same hooks' decisions where they must agree
///      (max_step), and engines in the state the previous step left
/// \post the vote is the same on every rank. If it says a disk ran away or moved too fast, the
///       step ends there, after the drift (no rebuild, no forces: the caller stops the run);
///       otherwise a rebuild has been done where it asked for one and the forces and velocities
///       are at the end of the step. Stopping and checkpoints are the caller's.
StepVote parallel_step(Engine& e, Domain& d, const Comm& comm, std::int64_t step, const StepHooks& hooks,
                       StepTimes* times = nullptr);

}  // namespace bdem
