#include "point_sets.hpp"

#include <cmath>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/core/random.hpp"

namespace cascade::bench {

namespace {
PointCloud with_side(std::size_t n, double cutoff, double density) {
  PointCloud c;
  c.side = std::cbrt(static_cast<double>(n) / density) * cutoff;
  c.x.resize(n);
  c.y.resize(n);
  c.z.resize(n);
  return c;
}
}  // namespace

PointCloud uniform_points(std::size_t n, double cutoff, double density, std::uint64_t seed) {
  PointCloud c = with_side(n, cutoff, density);
  Random rng(seed);
  for (std::size_t i = 0; i < n; ++i) {
    c.x[i] = rng.uniform(0.0, c.side);
    c.y[i] = rng.uniform(0.0, c.side);
    c.z[i] = rng.uniform(0.0, c.side);
  }
  return c;
}

PointCloud clustered_points(std::size_t n, double cutoff, double density, std::uint64_t seed) {
  PointCloud c = with_side(n, cutoff, density);
  Random rng(seed);
  constexpr std::size_t kPerBlob = 5000;
  const std::size_t blobs = std::max<std::size_t>(1, (n + kPerBlob - 1) / kPerBlob);
  const double sigma = 3.0 * cutoff;
  std::vector<double> centre(3 * blobs);
  for (double& v : centre) v = rng.uniform(0.0, c.side);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t b = static_cast<std::size_t>(rng.next() % blobs);
    c.x[i] = centre[3 * b] + sigma * rng.normal();
    c.y[i] = centre[3 * b + 1] + sigma * rng.normal();
    c.z[i] = centre[3 * b + 2] + sigma * rng.normal();
  }
  return c;
}

PointCloud make_points(std::string_view distribution, std::size_t n, double cutoff,
                       double density, std::uint64_t seed) {
  if (distribution == "uniform") return uniform_points(n, cutoff, density, seed);
  if (distribution == "clustered") return clustered_points(n, cutoff, density, seed);
  throw Error("unknown distribution '" + std::string(distribution) +
              "' (expected uniform or clustered)");
}

}  // namespace cascade::bench
