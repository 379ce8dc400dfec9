#pragma once
/// \file The innermost loop of every grid traversal: one particle against a contiguous run of
/// sorted candidates. Candidates within the cutoff are appended to a hit buffer without
/// branching (about one candidate in six is a hit, so a branch per candidate would mispredict
/// constantly); the caller's callback then runs over the buffer. The kernel and the cell visit
/// around it are compiled once per SIMD target (pair_kernel.inl: AVX-512 compress, AVX2 with a
/// permutation table, scalar); they perform the same operations in the same order, so they find
/// the same pairs with the same rounding, and pairs leave in the order of a plain double loop.

#include <cmath>
#include <cstdint>

#include "cascade/core/simd.hpp"
#include "cascade/core/simd_targets.hpp"

namespace cascade {

/// The cell visit and candidate scan of one SIMD target (pair_kernel.inl specialises it per
/// target); UniformGrid calls the active target's.
template <simd::Target T>
struct GridKernels;

}  // namespace cascade

namespace cascade::detail {

/// Hits of one particle: partner slot, separation and squared distance (structure of arrays).
struct HitBuffer {
  static constexpr std::uint32_t kCapacity = 256;  ///< flushed when fewer than kLanes remain
  static constexpr std::uint32_t kLanes = 8;       ///< a vector step writes 8 entries
  alignas(64) std::uint32_t j[kCapacity + kLanes];
  alignas(64) double dx[kCapacity + kLanes];
  alignas(64) double dy[kCapacity + kLanes];
  alignas(64) double dz[kCapacity + kLanes];
  alignas(64) double r2[kCapacity + kLanes];
};

/// Minimum image on periodic axes: period and its inverse, 0 on open axes.
struct PeriodicImage {
  double period[3];
  double inverse[3];
};

}  // namespace cascade::detail
