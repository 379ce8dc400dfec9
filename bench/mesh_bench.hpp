#pragma once
/// \file `cascade bench mesh`: mesh-particle DEM on the seed's hopper — N granulates (convex
/// hulls of `points` random points, about 2·points − 4 triangles, radius 6 mm, margin 0.5 mm)
/// filling a square hopper (a mesh wall: a 45° funnel and a column), discharging under gravity.
/// Reports particle-steps per second and where contact detection spends its time.

#include <cstdint>
#include <string>

namespace cascade::bench {

struct MeshBenchOptions {
  std::size_t n = 1000;
  int points = 12;                  ///< 12: about 20 triangles; 22: about 40
  std::uint64_t steps = 500;
  std::uint64_t settle_steps = 5000;  ///< untimed (0.1 s): the packing settles and the discharge starts
  int threads = 0;
  std::string method = "exact";
};

struct MeshBenchResult {
  std::size_t n = 0;
  std::uint64_t steps = 0;
  int threads = 0;
  double triangles_per_particle = 0;
  double dt = 0;
  double seconds = 0;
  double particle_steps_per_s = 0;
  std::size_t contacts = 0;
  double broad_phase_s = 0, pre_check_s = 0, triangles_s = 0;  ///< summed over the timed steps
  double triangle_pairs_per_step = 0;
  double body_pairs_per_step = 0;
  std::string method;
};

[[nodiscard]] MeshBenchResult run_mesh_bench(const MeshBenchOptions& options);
[[nodiscard]] std::string to_json(const MeshBenchResult& result);
[[nodiscard]] std::string to_text(const MeshBenchResult& result);

}  // namespace cascade::bench
