#include "dem_bench.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/dem/generators.hpp"
#include "cascade/dem/step_backend.hpp"
#include "cascade/gpu/gpu_backend.hpp"
#include "cascade/world/world.hpp"
#include "cascade/parallel/processes.hpp"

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

DemBenchScene dem_bench_world(std::size_t n) {
  // The scene of dem_bench_scene, built with the scene builder instead of a TOML text.
  const Layout l = layout(n);
  const double width = double(l.side) * kSpacing, height = 2.0 * double(l.layers) * kSpacing;
  DemBenchScene scene;
  DemSettings& s = scene.settings;
  s.dt = kDt;
  s.gravity = {0, 0, -9.81};
  s.law = ContactLaw::kHertzMindlin;
  s.domain = {{0, 0, 0}, {width, width, height}};
  Material beads;
  beads.name = "beads", beads.density = 2500, beads.youngs_modulus = 5e7, beads.poisson_ratio = 0.3;
  beads.restitution = 0.5, beads.friction = 0.5;
  s.materials = {beads};
  s.walls = box_walls(s.domain, 0, "box");
  // The order of the TOML scene's reading: its [[particles]] (the last, partial layer), then
  // its [[generate]] lattice.
  const std::size_t full_layers = n / (l.side * l.side);
  const std::size_t rest = n - full_layers * l.side * l.side;
  for (std::size_t k = 0; k < rest; ++k)
    scene.particles.add(static_cast<std::uint32_t>(scene.particles.size()), kRadius, beads, 0,
                        {kRadius + kSpacing * double(k % l.side), kRadius + kSpacing * double(k / l.side),
                         kRadius + kSpacing * double(full_layers)},
                        {0, 0, 0}, {0, 0, 0});
  if (full_layers > 0) {
    Random unused(1);  // one radius: the lattice draws nothing
    const GeneratedSpheres lattice =
        generate_lattice({{{0, 0, 0}, {width, width, double(full_layers) * kSpacing}}, kSpacing, {kRadius, kRadius, false, {}}}, unused);
    for (std::size_t k = 0; k < lattice.centre.size(); ++k)
      scene.particles.add(static_cast<std::uint32_t>(scene.particles.size()), lattice.radius[k], beads, 0,
                          lattice.centre[k], {0, 0, 0}, {0, 0, 0});
  }
  return scene;
}

namespace {

// The floor as a mesh wall: the box's footprint cut into m x m squares of two triangles each,
// about o.triangles in all, in place of the z-min plane; the scene runs as a World.
DemBenchResult run_mesh_floor_bench(const DemBenchOptions& o, DemBenchScene scene) {
  if (process_count() > 1) throw Error("bench dem: --wall mesh runs on one process");
  if (o.triangles < 2 || o.triangles > 100'000'000) throw Error("bench dem: --triangles must be 2 .. 10^8");
  DemSettings& s = scene.settings;
  std::erase_if(s.walls, [](const Wall& w) { return w.normal[2] > 0.5; });  // the floor
  const auto m = static_cast<std::size_t>(std::ceil(std::sqrt(double(o.triangles) / 2.0)));
  const double w = s.domain.max[0] - s.domain.min[0], h = s.domain.max[1] - s.domain.min[1];
  geometry::TriangleMesh floor;
  for (std::size_t j = 0; j <= m; ++j)
    for (std::size_t i = 0; i <= m; ++i)
      floor.vertices.push_back({s.domain.min[0] + w * double(i) / double(m), s.domain.min[1] + h * double(j) / double(m), 0.0});
  for (std::size_t j = 0; j < m; ++j)
    for (std::size_t i = 0; i < m; ++i) {
      const auto a = static_cast<std::uint32_t>(j * (m + 1) + i), b = a + 1, c = a + static_cast<std::uint32_t>(m + 1), d = c + 1;
      floor.triangles.push_back({a, b, d});
      floor.triangles.push_back({a, d, c});
    }
  WorldDef def;
  def.spheres = s;
  def.particles = std::move(scene.particles);
  def.bodies.dt = s.dt;
  def.bodies.gravity = s.gravity;
  def.bodies.materials = s.materials;
  def.bodies.walls = s.walls;
  def.bodies.domain = s.domain;
  def.bodies.domain.min[2] -= 1.0;  // the floor's body position may sit on the box's edge
  def.shapes = {MeshShape::boundary("floor", floor, 0.0)};
  def.rigid_bodies.add(static_cast<std::uint32_t>(def.particles.size()), def.shapes[0], 0, &def.bodies.materials[0], 0,
                       {0, 0, 0}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  const std::size_t n = def.particles.size();
  World world(std::move(def));
  world.advance(o.settle_steps);
  const auto t0 = std::chrono::steady_clock::now();
  world.advance(o.steps);
  DemBenchResult r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.n = n, r.ratio = o.ratio, r.broadphase = o.broadphase, r.rebuild_every_step = o.rebuild_every_step;
  r.strategy = o.strategy, r.steps = o.steps, r.threads = thread_count(), r.dt = s.dt;
  r.particle_steps_per_s = double(n) * double(o.steps) / r.seconds;
  r.contacts = world.stats().contacts;
  r.bytes_per_particle = double(world.spheres().memory_bytes()) / double(n);
  r.wall = "mesh";
  r.triangles = 2 * m * m;
  return r;
}

}  // namespace

DemBenchResult run_dem_bench(const DemBenchOptions& o) {
  if (o.n == 0) throw Error("bench dem: --n must be at least 1");
  if (o.threads > 0) set_thread_count(o.threads);
  if (!(o.ratio >= 1.0)) throw Error("bench dem: --ratio must be at least 1");
  if (o.broadphase != "uniform" && o.broadphase != "multilevel")
    throw Error("bench dem: --broadphase must be uniform or multilevel");
  DemBenchScene scene = dem_bench_world(o.n);
  scene.settings.broadphase = o.broadphase == "multilevel" ? BroadPhase::kMultilevel : BroadPhase::kUniform;
  scene.settings.rebuild_every_step = o.rebuild_every_step;
  if (o.strategy != "spatial" && o.strategy != "pairs") throw Error("bench dem: --strategy must be spatial or pairs");
  scene.settings.strategy = o.strategy == "pairs" ? ForceStrategy::kPairs : ForceStrategy::kSpatial;
  if (o.ratio > 1.0) {
    // Large spheres on a coarse lattice of their own in the lower half of the box, about 10 %
    // of its volume; the small spheres they would overlap are left out.
    const Box& box = scene.settings.domain;
    const double big = o.ratio * kRadius;
    const double width = box.max[0] - box.min[0], fill = 0.5 * (box.max[2] - box.min[2]);
    if (2.5 * big > std::min(width, fill)) throw Error("bench dem: --ratio is too large for --n (the box is too small)");
    const double pitch = 2.5 * big;
    const auto per_axis = static_cast<std::size_t>(width / pitch), layers = static_cast<std::size_t>(fill / pitch);
    const double wanted = 0.1 * width * width * fill / (4.0 / 3.0 * std::numbers::pi * big * big * big);
    std::vector<Vec3> centres;
    for (std::size_t k = 0; k < layers && double(centres.size()) < wanted; ++k)
      for (std::size_t j = 0; j < per_axis && double(centres.size()) < wanted; ++j)
        for (std::size_t i = 0; i < per_axis && double(centres.size()) < wanted; ++i)
          centres.push_back({pitch * (double(i) + 0.5), pitch * (double(j) + 0.5), pitch * (double(k) + 0.5)});
    if (centres.empty()) centres.push_back({0.5 * width, 0.5 * width, 0.5 * fill});
    Particles kept;
    const Particles& all = scene.particles;
    const Material& m = scene.settings.materials[0];
    std::uint32_t id = 0;
    for (const Vec3& c : centres) kept.add(id++, big, m, 0, c, {0, 0, 0}, {0, 0, 0});
    for (std::size_t q = 0; q < all.size(); ++q) {
      bool free = true;
      for (const Vec3& c : centres) {
        const double dx = all.x[q] - c[0], dy = all.y[q] - c[1], dz = all.z[q] - c[2];
        free = free && dx * dx + dy * dy + dz * dz > (big + kRadius + 1e-5) * (big + kRadius + 1e-5);
      }
      if (free) kept.add(id++, kRadius, m, 0, {all.x[q], all.y[q], all.z[q]}, {0, 0, 0}, {0, 0, 0});
    }
    scene.particles = std::move(kept);
  }
  const std::size_t n = scene.particles.size();
  if (o.wall != "plane" && o.wall != "mesh") throw Error("bench dem: --wall must be plane or mesh");
  if (o.device != "cpu" && o.device != "gpu") throw Error("bench dem: --device must be cpu or gpu");
  if (o.wall == "mesh") {
    if (o.device == "gpu") throw Error("bench dem: --wall mesh runs on the CPU only (the GPU backend steps spheres and planes)");
    return run_mesh_floor_bench(o, std::move(scene));
  }
  // Under mpirun: the box split over the processes (every one times the same steps; the
  // slowest counts).
  std::unique_ptr<Halo> halo = make_halo(scene.settings, DecompositionSettings{});
  DemSystem sys(scene.settings, std::move(scene.particles), halo.get());
  if (o.device == "gpu") sys.set_step_backend(gpu::make_dem_backend());
  sys.advance(o.settle_steps);
  const std::uint64_t rebuilds = sys.rebuilds();
  if (halo) (void)halo->max(0.0);  // start together
  const auto t0 = std::chrono::steady_clock::now();
  sys.advance(o.steps);
  DemBenchResult r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (halo) {
    r.seconds = halo->max(r.seconds);
    const DecompositionReport d = report(*halo);
    r.processes = process_count();
    r.imbalance = d.imbalance;
    r.halo_bytes_per_step = d.halo_bytes_per_step;
    r.halo_messages_per_step = d.messages_per_step;
    r.ghosts = d.ghosts;
  }
  r.n = n;
  r.ratio = o.ratio;
  r.broadphase = o.broadphase;
  r.rebuild_every_step = o.rebuild_every_step;
  r.strategy = o.strategy;
  r.device = sys.step_backend() ? sys.step_backend()->name() : "cpu";
  r.steps = o.steps;
  r.threads = thread_count();
  r.dt = scene.settings.dt;
  r.particle_steps_per_s = double(n) * double(o.steps) / r.seconds;
  r.contacts = sys.stats().contacts;
  r.rebuilds = sys.rebuilds() - rebuilds;
  double bytes[1] = {double(sys.memory_bytes())};  // over all processes, ghosts included
  if (halo) halo->sum(bytes);
  r.bytes_per_particle = bytes[0] / double(n);
  return r;
}

std::string to_json(const DemBenchResult& r) {
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "{\"n\": %zu, \"steps\": %llu, \"threads\": %d, \"dt\": %.6g, \"seconds\": %.6g, "
                "\"particle_steps_per_s\": %.6g, \"contacts\": %zu, \"rebuilds\": %llu, \"bytes_per_particle\": %.1f, "
                "\"ratio\": %.6g, \"broadphase\": \"%s\", \"rebuild_every_step\": %s, \"strategy\": \"%s\", "
                "\"processes\": %d, \"imbalance\": %.4g, \"halo_bytes_per_step\": %.6g, \"halo_messages_per_step\": %.4g, "
                "\"ghosts\": %.6g, \"wall\": \"%s\", \"triangles\": %zu, \"device\": \"%s\"}",
                r.n, static_cast<unsigned long long>(r.steps), r.threads, r.dt, r.seconds, r.particle_steps_per_s,
                r.contacts, static_cast<unsigned long long>(r.rebuilds), r.bytes_per_particle, r.ratio,
                r.broadphase.c_str(), r.rebuild_every_step ? "true" : "false", r.strategy.c_str(), r.processes,
                r.imbalance, r.halo_bytes_per_step, r.halo_messages_per_step, r.ghosts, r.wall.c_str(), r.triangles,
                r.device.c_str());
  return buf;
}

std::string to_text(const DemBenchResult& r) {
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "dem benchmark: %zu spheres (r = 1 mm, Hertz-Mindlin, e = 0.5, mu = 0.5), %llu steps of %.3g s, "
                "%d process(es) x %d thread(s), on %s\n%.4f s, %.4g particle-steps/s, %zu contacts, %llu neighbour-list rebuilds, "
                "%.1f bytes per particle\n",
                r.n, static_cast<unsigned long long>(r.steps), r.dt, r.processes, r.threads, r.device.c_str(), r.seconds,
                r.particle_steps_per_s,
                r.contacts, static_cast<unsigned long long>(r.rebuilds), r.bytes_per_particle);
  return buf;
}

}  // namespace cascade::bench
