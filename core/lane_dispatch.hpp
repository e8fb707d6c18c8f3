#pragma once
/// \file lane_dispatch.hpp
/// The choice of lane type for a loop (core/lanes.hpp), for the engine's sources: the AVX-512
/// type where the build has it and the eight-lane loops are asked for, the portable one where
/// asked for by name, else one lane.
#include "core/lanes.hpp"

namespace bdem {

/// Calls f(V{}) with the lane type V of the loops: eight lanes if `eight` (in `backend`), else
/// one (double).
template <class F>
decltype(auto) with_lane_type(bool eight, LaneBackend backend, F&& f) {
#if BDEM_PAIR_SIMD
  if (eight && backend == LaneBackend::Native) return f(lane::Avx8{});
#endif
  if (eight && backend == LaneBackend::Portable) return f(lane::Portable8{});
  return f(double{});
}

}  // namespace bdem
