#pragma once
// The exact twin of the grid: every pair by brute force, O(n²), written independently of the
// grid code (no cells, no sorting).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

namespace cascade::testing {

using Pair = std::pair<std::uint32_t, std::uint32_t>;

/// Minimum-image difference along an axis of period L (L = 0: open axis).
inline double min_image(double d, double L) { return L > 0.0 ? d - L * std::nearbyint(d / L) : d; }

/// Pairs (i < j, sorted) with squared distance <= reach(i, j)², periods per axis (0 = open).
template <class Reach>
std::vector<Pair> brute_force_pairs(std::span<const double> x, std::span<const double> y,
                                    std::span<const double> z, std::array<double, 3> period,
                                    Reach&& reach) {
  std::vector<Pair> pairs;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = i + 1; j < x.size(); ++j) {
      const double dx = min_image(x[j] - x[i], period[0]);
      const double dy = min_image(y[j] - y[i], period[1]);
      const double dz = min_image(z[j] - z[i], period[2]);
      const double r = reach(i, j);
      if (dx * dx + dy * dy + dz * dz <= r * r)
        pairs.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j));
    }
  return pairs;
}

inline std::vector<Pair> brute_force_pairs(std::span<const double> x, std::span<const double> y,
                                           std::span<const double> z, double cutoff,
                                           std::array<double, 3> period = {0, 0, 0}) {
  return brute_force_pairs(x, y, z, period, [cutoff](std::size_t, std::size_t) { return cutoff; });
}

}  // namespace cascade::testing
