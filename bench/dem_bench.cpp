#include "dem_bench.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/io/scene.hpp"

namespace cascade::bench {

namespace {
// Lattice of the benchmark: spacing 2.02 mm (a 20 µm gap), square footprint.
constexpr double kRadius = 1e-3, kSpacing = 2.02e-3, kDt = 4e-6;

struct Layout {
  std::size_t side, layers;
};
Layout layout(std::size_t n) {
  const auto side = static_cast<std::size_t>(std::ceil(std::cbrt(double(n))));
  return {side, (n + side * side - 1) / (side * side)};
}
}  // namespace

std::string dem_bench_scene(std::size_t n, std::uint64_t steps) {
  const Layout l = layout(n);
  const double width = double(l.side) * kSpacing, height = 2.0 * double(l.layers) * kSpacing;
  char buf[2048];
  std::snprintf(buf, sizeof buf, R"([simulation]
dt = %.17g
steps = %llu
gravity = [0, 0, -9.81]
contact_law = "hertz-mindlin"

[domain]
min = [0, 0, 0]
max = [%.17g, %.17g, %.17g]

[[materials]]
name = "beads"
density = 2500
youngs_modulus = 5e7
poisson_ratio = 0.3
restitution = 0.5
friction = 0.5

[[walls]]
type = "box"
min = [0, 0, 0]
max = [%.17g, %.17g, %.17g]
)",
                kDt, static_cast<unsigned long long>(steps), width, width, height, width, width, height);
  std::string scene = buf;
  // The lattice is generated row by row so that exactly n particles are placed.
  const std::size_t full_layers = n / (l.side * l.side);
  if (full_layers > 0) {
    std::snprintf(buf, sizeof buf, R"(
[[generate]]
kind = "lattice"
material = "beads"
radius = %.17g
spacing = %.17g
region_min = [0, 0, 0]
region_max = [%.17g, %.17g, %.17g]
)",
                  kRadius, kSpacing, width, width, double(full_layers) * kSpacing);
    scene += buf;
  }
  const std::size_t rest = n - full_layers * l.side * l.side;
  for (std::size_t k = 0; k < rest; ++k) {
    std::snprintf(buf, sizeof buf, "\n[[particles]]\nmaterial = \"beads\"\nradius = %.17g\nposition = [%.17g, %.17g, %.17g]\n",
                  kRadius, kRadius + kSpacing * double(k % l.side), kRadius + kSpacing * double(k / l.side),
                  kRadius + kSpacing * double(full_layers));
    scene += buf;
  }
  return scene;
}

DemBenchResult run_dem_bench(const DemBenchOptions& o) {
  if (o.n == 0) throw Error("bench dem: --n must be at least 1");
  if (o.threads > 0) set_thread_count(o.threads);
  Scene scene = parse_scene(dem_bench_scene(o.n, o.steps), "bench dem scene");
  DemSystem sys(scene.settings, std::move(scene.particles));
  for (std::uint64_t s = 0; s < o.settle_steps; ++s) sys.step();
  const std::uint64_t rebuilds = sys.rebuilds();
  const auto t0 = std::chrono::steady_clock::now();
  for (std::uint64_t s = 0; s < o.steps; ++s) sys.step();
  DemBenchResult r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.n = o.n;
  r.steps = o.steps;
  r.threads = thread_count();
  r.dt = scene.settings.dt;
  r.particle_steps_per_s = double(o.n) * double(o.steps) / r.seconds;
  r.contacts = sys.stats().contacts;
  r.rebuilds = sys.rebuilds() - rebuilds;
  r.bytes_per_particle = double(sys.memory_bytes()) / double(o.n);
  return r;
}

std::string to_json(const DemBenchResult& r) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "{\"n\": %zu, \"steps\": %llu, \"threads\": %d, \"dt\": %.6g, \"seconds\": %.6g, "
                "\"particle_steps_per_s\": %.6g, \"contacts\": %zu, \"rebuilds\": %llu, \"bytes_per_particle\": %.1f}",
                r.n, static_cast<unsigned long long>(r.steps), r.threads, r.dt, r.seconds, r.particle_steps_per_s,
                r.contacts, static_cast<unsigned long long>(r.rebuilds), r.bytes_per_particle);
  return buf;
}

std::string to_text(const DemBenchResult& r) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "dem benchmark: %zu spheres (r = 1 mm, Hertz-Mindlin, e = 0.5, mu = 0.5), %llu steps of %.3g s, "
                "%d thread(s)\n%.4f s, %.4g particle-steps/s, %zu contacts, %llu neighbour-list rebuilds, "
                "%.1f bytes per particle\n",
                r.n, static_cast<unsigned long long>(r.steps), r.dt, r.threads, r.seconds, r.particle_steps_per_s,
                r.contacts, static_cast<unsigned long long>(r.rebuilds), r.bytes_per_particle);
  return buf;
}

}  // namespace cascade::bench
