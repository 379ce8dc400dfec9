#pragma once
/// \file Contiguous chunks of an index range whose boundaries follow the measured cost: for loops
/// whose work per index is uneven (DEM forces: contacts sit where the pile is dense) and whose
/// results do not depend on which worker computes an index.

#include <cstddef>
#include <vector>

#include "cascade/core/parallel.hpp"

namespace cascade {

/// Each worker times its chunk; rebalance() then moves the boundaries part of the way towards
/// those that would have given every worker the same time, the cost taken as evenly spread
/// within each chunk. Use only where the partition cannot change results.
class BalancedChunks {
 public:
  /// Chunks of [0, n) for `workers`: the current ones, scaled if n changed; equal ones when the
  /// worker count changed (and at first).
  void prepare(std::size_t n, int workers);
  [[nodiscard]] IndexRange chunk(int w) const {
    const auto i = static_cast<std::size_t>(w);
    return {bounds_[i], bounds_[i + 1]};
  }
  /// Worker w's time on its chunk of this round (each worker writes only its own slot).
  void record(int w, double seconds) { seconds_[static_cast<std::size_t>(w)] = seconds; }
  /// After every worker recorded: the next round's boundaries.
  void rebalance();

 private:
  std::size_t n_ = 0;
  int workers_ = 0;
  std::vector<std::size_t> bounds_{0, 0};  // workers_ + 1 boundaries
  std::vector<double> seconds_;
  std::vector<std::size_t> target_;  // scratch: the equal-time boundaries
};

}  // namespace cascade
