#pragma once
/// \file `cascade bench model`: steps per second of seed 000's particle models on their standard
/// scenes (docs/benchmarks.md). spring-mass: the NVIDIA particles sample's setup in physical
/// units (radius 1/64 m, a cube of particles dropped into a 2 m box, cell = 2 r); sph: a block
/// of water collapsing in a tank (dx = 1 cm, Wendland support 3 dx); vortex: a thick vortex
/// ring of N vortons (--sum grid-far-field | grid | direct); fire: a disc emitter whose rate
/// keeps N particles alive, timed once the population is steady.

#include <cstdint>
#include <string>

namespace cascade::bench {

struct ModelBenchOptions {
  std::string kind = "spring-mass";  ///< "spring-mass" | "sph" | "vortex" | "fire"
  std::string sum = "grid-far-field";  ///< vortex: the Biot–Savart sum
  std::string solver = "wcsph";        ///< sph: "wcsph" | "iisph"
  double dt_factor = 0.25;             ///< sph: dt as a fraction of the solver's critical step
  std::size_t n = 65'536;
  std::uint64_t steps = 500;
  std::uint64_t settle_steps = 100;  ///< untimed steps first
  int threads = 0;
  std::string device = "cpu";  ///< "cpu" | "gpu": spring-mass steps on the GPU backend (docs/gpu.md)
};

/// The JSON keys of `cascade bench dem`, plus the model.
struct ModelBenchResult {
  std::string kind;
  std::size_t n = 0;
  std::uint64_t steps = 0;
  int threads = 0;
  double dt = 0;
  double seconds = 0;
  double particle_steps_per_s = 0;
  double steps_per_s = 0;
  std::size_t contacts = 0;      ///< spring-mass: touching pairs and walls at the end
  std::uint64_t rebuilds = 0;    ///< grid rebuilds (one a step)
  double bytes_per_particle = 0;
  double max_density_error = 0;  ///< sph: at the end of the run
  double mean_density_error = 0;
  std::string solver;            ///< sph
  double peak_compression = 0;         ///< sph: the largest max(ρ/ρ0 − 1, 0) after any timed step
  double mean_compression = 0;         ///< sph: mean max(ρ/ρ0 − 1, 0) over the timed steps
  double wcsph_dt = 0;                 ///< sph: the weakly compressible default dt (0.25 of its critical step)
  double dt_ratio = 0;                 ///< sph: dt / wcsph_dt
  double mean_iterations = 0;          ///< sph, iisph: Jacobi iterations per timed step
  std::string sum;               ///< vortex
  std::string device = "cpu";    ///< "cpu", or the step backend's name
};

[[nodiscard]] ModelBenchResult run_model_bench(const ModelBenchOptions& options);
[[nodiscard]] std::string to_json(const ModelBenchResult& result);
[[nodiscard]] std::string to_text(const ModelBenchResult& result);

}  // namespace cascade::bench
