#pragma once
/// \file errors.hpp
/// The errors the engine throws.
#include <stdexcept>

namespace bdem {

/// A numerical check failed: the motion is unstable (non-finite values, or a bond stretched far
/// beyond anything its law allows). The run stops.
class InstabilityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An instability every rank has learnt of at the same step (through a reduction): the run can
/// stop on all ranks together, with its outputs up to that step written. The engine never throws
/// it; the parallel driver does (drivers/simulation.cpp), and it is declared here, beside the
/// error it refines, for the drivers and bdem's main.
class DivergedError : public InstabilityError {
 public:
  using InstabilityError::InstabilityError;
};

}  // namespace bdem
