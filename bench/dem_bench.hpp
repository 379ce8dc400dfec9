#pragma once
/// \file `cascade bench dem`: the standard DEM benchmark scene (docs/benchmarks.md) — N spheres
/// of radius 1 mm, Hertz–Mindlin, e = 0.5, μ = 0.5, a dense box settling under gravity.

#include <cstdint>
#include <string>

#include "cascade/dem/dem_system.hpp"

namespace cascade::bench {

struct DemBenchOptions {
  std::size_t n = 100'000;
  std::uint64_t steps = 1000;
  std::uint64_t settle_steps = 1000;  ///< untimed steps first, so that the box is in contact
  int threads = 0;
  /// > 1: a few spheres `ratio` times larger (about 10 % of the box) replace the lattice spheres
  /// they would overlap, so that a polydisperse box settles.
  double ratio = 1.0;
  std::string broadphase = "uniform";  ///< "uniform" | "multilevel"
  bool rebuild_every_step = false;     ///< the baseline for the Verlet list (no skin)
  std::string strategy = "spatial";    ///< "spatial" | "pairs": the parallel force loop
  /// "plane" | "mesh": the floor as a plane wall, or as a triangulated mesh wall of about
  /// `triangles` triangles (spheres against STL geometry: a World).
  std::string wall = "plane";
  std::size_t triangles = 100'000;
  std::string device = "cpu";  ///< "cpu" | "gpu": the steps on the GPU backend (docs/gpu.md)
};

struct DemBenchResult {
  std::size_t n = 0;
  std::uint64_t steps = 0;
  int threads = 0;
  double dt = 0;
  double seconds = 0;
  double particle_steps_per_s = 0;
  std::size_t contacts = 0;
  std::uint64_t rebuilds = 0;  ///< neighbour-list rebuilds during the timed steps
  double bytes_per_particle = 0;
  double ratio = 1.0;
  std::string broadphase = "uniform";
  bool rebuild_every_step = false;
  std::string strategy = "spatial";
  int processes = 1;               ///< under mpirun: the processes the box is split over
  double imbalance = 0;            ///< max / mean - 1 of the particles per process
  double halo_bytes_per_step = 0;  ///< sent by process 0 per step (ghost refresh)
  double halo_messages_per_step = 0;
  double ghosts = 0;               ///< ghost copies held by process 0
  std::string wall = "plane";
  std::size_t triangles = 0;       ///< of the mesh floor
  std::string device = "cpu";      ///< "cpu", or the step backend's name ("cuda: NVIDIA H100 ...")
};

/// The scene as a TOML text, so that `cascade run` and other codes can be fed the same.
[[nodiscard]] std::string dem_bench_scene(std::size_t n, std::uint64_t steps);

/// The same scene built with the scene builder (dem/generators.hpp): what the benchmark runs.
struct DemBenchScene {
  DemSettings settings;
  Particles particles;
};
[[nodiscard]] DemBenchScene dem_bench_world(std::size_t n);

[[nodiscard]] DemBenchResult run_dem_bench(const DemBenchOptions& options);
[[nodiscard]] std::string to_json(const DemBenchResult& result);
[[nodiscard]] std::string to_text(const DemBenchResult& result);

}  // namespace cascade::bench
