#pragma once
/// \file Benchmark and test point sets: uniform and clustered points at a known density.

#include <cstdint>
#include <string_view>
#include <vector>

namespace cascade::bench {

/// Points in structure-of-arrays form with the cube they were drawn for.
struct PointCloud {
  std::vector<double> x, y, z;
  double side = 0.0;  ///< edge of the cube [0, side)^3 the points were generated in
  [[nodiscard]] std::size_t size() const { return x.size(); }
};

/// Points per cutoff³ in the standard benchmark: about 6 neighbours within the cutoff.
inline constexpr double kBenchDensity = 1.43;

/// n points uniform in a cube sized for `density` points per cutoff³.
[[nodiscard]] PointCloud uniform_points(std::size_t n, double cutoff, double density,
                                        std::uint64_t seed);

/// n points in Gaussian blobs (about 5,000 points each, σ = 3 cutoffs) whose centres are
/// uniform in the same cube as uniform_points: dense clumps, empty space between them, and
/// some points outside the cube.
[[nodiscard]] PointCloud clustered_points(std::size_t n, double cutoff, double density,
                                          std::uint64_t seed);

/// uniform_points or clustered_points by name ("uniform" | "clustered"); throws cascade::Error
/// for another name.
[[nodiscard]] PointCloud make_points(std::string_view distribution, std::size_t n, double cutoff,
                                     double density, std::uint64_t seed);

}  // namespace cascade::bench
