#pragma once
/// \file `cascade bench grid`: the uniform grid against its peers, side by side on the same
/// points in one run. Times are medians over the repetitions.

#include <cstdint>
#include <map>
#include <string>

#include "peers.hpp"

namespace cascade::bench {

struct GridBenchOptions {
  std::size_t n = 1'000'000;
  std::string distribution = "uniform";  ///< "uniform" | "clustered" | "polydisperse" | "powerlaw"
  int threads = 0;                       ///< 0: all hardware threads
  int repeat = 5;                        ///< repetitions of every grid timing (median)
  std::uint64_t seed = 1;
  bool peers = true;                     ///< run nanoflann and the simple cell list
  std::size_t brute_force_max_n = 20'000;  ///< brute force only up to this many points
  double ratio = 10.0;                   ///< polydisperse/powerlaw: largest over smallest radius
  std::string broadphase = "uniform";    ///< polydisperse/powerlaw: "uniform" | "multilevel"
  /// >= 0: also time a rebuild after this fraction of the (sorted) points moved to random
  /// places, by repairing the previous order and by a full counting sort.
  double movers = -1.0;
};

struct GridBenchResult {
  std::size_t n = 0;
  int threads = 0;
  std::string distribution;
  double cutoff = 1.0;
  std::size_t cells = 0;
  std::uint64_t pairs = 0;
  double build_s = 0;    ///< keys + counting sort + reorder, points in generation order
  double rebuild_s = 0;  ///< the same on points already in grid order (a simulation's steady state)
  double movers = -1;        ///< fraction of moved points for the next two (< 0: not measured)
  double repair_s = 0;       ///< rebuild repairing the previous order (GridSpec::previous_order)
  double full_sort_s = 0;    ///< the same rebuild by the full counting sort
  double pairs_s = 0;    ///< visiting every pair once through the force-loop callback
  double copy_s = 0;     ///< copying positions and velocities once (bandwidth floor of a build)
  double one_thread_total_s = 0;  ///< build + pairs on one thread, same rounds (threads > 1)
  std::string broadphase;         ///< set for spheres with radii (polydisperse, powerlaw)
  double ratio = 0;
  std::uint64_t candidates = 0;   ///< pairs returned by the grid(s) before the per-pair test
  double bytes_per_particle = 0;
  std::map<std::string, PeerTiming> peers;  ///< by name: nanoflann, nanoflann_sorted, ...
  [[nodiscard]] bool pairs_agree() const;
};

/// Runs the benchmark; throws cascade::Error for invalid options. Polydisperse distributions
/// go to run_sphere_bench.
[[nodiscard]] GridBenchResult run_grid_bench(const GridBenchOptions& options);

/// Spheres with radii, pairs within r_i + r_j: "polydisperse" (a few spheres `ratio` times
/// larger in a sea of small ones, about 10 % of the volume) or "powerlaw" (radii with a
/// power-law density r^-3 between r and ratio·r), through the uniform or the multilevel grid.
[[nodiscard]] GridBenchResult run_sphere_bench(const GridBenchOptions& options);

/// One JSON object (keys documented in docs/benchmarks.md).
[[nodiscard]] std::string to_json(const GridBenchResult& result);

/// A human-readable table.
[[nodiscard]] std::string to_text(const GridBenchResult& result);

}  // namespace cascade::bench
