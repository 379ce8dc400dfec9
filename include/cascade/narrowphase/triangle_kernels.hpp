#pragma once
/// \file The triangle-to-triangle distance kernels, written once over a lane type V: `double`
/// (the scalar code) or `simd::Vec` (kLanes pairs at once). Every inner loop is branch-free:
/// all candidates are computed and the best is kept with selects, so the SIMD and the scalar
/// instantiation perform the same operations in the same order and agree bit for bit.
/// docs/narrowphase.md derives the methods and states the flop model.

#include "cascade/core/simd.hpp"

namespace cascade::narrowphase::kernel {
/// Tolerances of the penalty method (relative to the triangles' size).
struct PenaltyParameters {
  int iterations = 6;        ///< Newton steps, fixed (branch-free over a batch)
  double penalty = 1e9;      ///< ρ relative to the mean diagonal of JᵀJ
  double relative_gap = 1e-6;  ///< accept when d_upper − d_lower ≤ this · d_upper
  double touching = 1e-9;    ///< accept d_upper ≤ this · size as touching (d ≤ d_upper)
  double regularisation = 1e-6;  ///< added to JᵀJ's diagonal, relative to its mean
};

}  // namespace cascade::narrowphase::kernel

namespace cascade {
#include "cascade/narrowphase/triangle_kernels.inl"
}  // namespace cascade
