#pragma once
/// \file Timing helpers shared by the benchmark drivers.

#include <algorithm>
#include <chrono>
#include <vector>

namespace cascade::bench {

/// Wall-clock seconds one call of f takes.
template <class F>
double seconds_of(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The median of the timings (the upper one for an even count).
inline double median(std::vector<double> t) {
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

}  // namespace cascade::bench
