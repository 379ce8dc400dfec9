#include "mesh_bench.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/core/random.hpp"
#include "cascade/dem/mesh_system.hpp"
#include "cascade/geometry/shapes.hpp"
#include "timing.hpp"

namespace cascade::bench {

namespace {

/// A square funnel (half-width w_top at z = h, outlet w_out at z = 0) with vertical walls up
/// to z = h + wall_height, triangles facing inwards.
geometry::TriangleMesh hopper(double w_top, double w_out, double h, double wall_height) {
  geometry::TriangleMesh m;
  const double c[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  for (int k = 0; k < 4; ++k) {
    m.vertices.push_back({c[k][0] * w_out, c[k][1] * w_out, 0});
    m.vertices.push_back({c[k][0] * w_top, c[k][1] * w_top, h});
    m.vertices.push_back({c[k][0] * w_top, c[k][1] * w_top, h + wall_height});
  }
  for (std::uint32_t k = 0; k < 4; ++k) {
    const std::uint32_t a = 3 * k, b = 3 * ((k + 1) % 4);
    m.triangles.push_back({a, a + 1, b + 1});  // funnel
    m.triangles.push_back({a, b + 1, b});
    m.triangles.push_back({a + 1, a + 2, b + 2});  // vertical wall
    m.triangles.push_back({a + 1, b + 2, b + 1});
  }
  return m;
}

}  // namespace

MeshBenchResult run_mesh_bench(const MeshBenchOptions& o) {
  if (o.threads > 0) set_thread_count(o.threads);
  const double radius = 0.006, margin = 0.0005;
  std::vector<MeshShape> shapes{MeshShape::particle("granulate", geometry::granulate(o.points, radius, 7), margin)};
  shapes.reserve(2);  // `g` stays valid
  const MeshShape& g = shapes[0];
  // A lattice with 2 % gaps, as wide as it is tall or a little flatter, over the funnel.
  // The funnel and the column above it filled from the outlet up, on a lattice with 2 % gaps
  // that keeps every particle clear of the 45° walls: the packing is in contact within a few
  // hundred steps and starts to discharge.
  const double spacing = 2.0 * (g.radius + margin) * 1.02, reach = g.radius + 2 * margin;
  const auto side = static_cast<std::size_t>(std::ceil(std::cbrt(double(o.n))));
  const double w_top = 0.5 * double(side) * spacing + reach;
  const double w_out = 0.25 * w_top, funnel = w_top - w_out;  // 45° walls
  std::vector<Vec3> sites;
  for (std::size_t k = 0; sites.size() < o.n; ++k) {
    const double z = (double(k) + 0.5) * spacing;
    const double half = z < funnel ? w_out + z - std::sqrt(2.0) * reach : w_top - reach;
    const auto m = static_cast<long>(std::floor(half / spacing - 0.5));
    for (long j = -m; j <= m && half > 0 && sites.size() < o.n; ++j)
      for (long i = -m; i <= m && sites.size() < o.n; ++i)
        sites.push_back({double(i) * spacing, double(j) * spacing, z});
  }
  const double column = sites.back()[2] + spacing;
  shapes.push_back(MeshShape::boundary("hopper", hopper(w_top, w_out, funnel, column), margin));

  MeshSettings s;
  s.dt = 2e-5;
  s.gravity = {0, 0, -9.81};
  Material rock;
  rock.name = "rock";
  rock.density = 2500;
  rock.youngs_modulus = 5e7;
  rock.poisson_ratio = 0.25;
  rock.restitution = 0.4;
  rock.friction = 0.5;
  s.materials = {rock};
  s.characteristic_speed = 3.0;
  s.walls = {Wall{{0, 0, -w_top}, {0, 0, 1}, -1, "floor"}};
  s.domain = {{-2 * w_top, -2 * w_top, -2 * w_top}, {2 * w_top, 2 * w_top, funnel + column + spacing}};
  if (auto m = narrowphase::parse_method(o.method)) s.method = *m;
  else throw Error("cascade bench mesh: unknown --method '" + o.method + "'");

  RigidBodies bodies;
  Random rng(11);
  std::size_t placed = 0;
  for (const Vec3& x : sites) {
    const double u1 = rng.uniform(), u2 = 2 * std::numbers::pi * rng.uniform(), u3 = 2 * std::numbers::pi * rng.uniform();
    const std::array<double, 4> q{std::sqrt(1 - u1) * std::sin(u2), std::sqrt(1 - u1) * std::cos(u2),
                                  std::sqrt(u1) * std::sin(u3), std::sqrt(u1) * std::cos(u3)};
    bodies.add(static_cast<std::uint32_t>(placed++), g, 0, &s.materials[0], 0, x, q, {0, 0, 0}, {0, 0, 0});
  }
  bodies.add(static_cast<std::uint32_t>(placed), shapes[1], 1, nullptr, -1, {0, 0, 0}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});

  MeshSystem sys(s, shapes, bodies);
  for (std::uint64_t i = 0; i < o.settle_steps; ++i) sys.step();
  const MeshTimings before = sys.timings();
  MeshBenchResult r;
  r.seconds = seconds_of([&] {
    for (std::uint64_t i = 0; i < o.steps; ++i) sys.step();
  });
  const MeshTimings& after = sys.timings();
  r.n = o.n;
  r.steps = o.steps;
  r.threads = thread_count();
  r.triangles_per_particle = double(g.mesh.triangles.size());
  r.dt = s.dt;
  r.particle_steps_per_s = double(o.n) * double(o.steps) / r.seconds;
  r.contacts = sys.stats().contacts;
  r.broad_phase_s = after.broad_phase - before.broad_phase;
  r.pre_check_s = after.pre_check - before.pre_check;
  r.triangles_s = after.triangles - before.triangles;
  r.triangle_pairs_per_step = double(after.triangle_pairs - before.triangle_pairs) / double(o.steps);
  r.body_pairs_per_step = double(after.body_pairs - before.body_pairs) / double(o.steps);
  r.method = o.method;
  return r;
}

std::string to_json(const MeshBenchResult& r) {
  char buf[768];
  std::snprintf(buf, sizeof buf,
                "{\"n\": %zu, \"steps\": %llu, \"threads\": %d, \"triangles_per_particle\": %.0f, \"dt\": %.6g, "
                "\"seconds\": %.6g, \"particle_steps_per_s\": %.6g, \"contacts\": %zu, \"broad_phase_s\": %.6g, "
                "\"pre_check_s\": %.6g, \"triangles_s\": %.6g, \"triangle_pairs_per_step\": %.6g, "
                "\"body_pairs_per_step\": %.6g, \"method\": \"%s\"}",
                r.n, static_cast<unsigned long long>(r.steps), r.threads, r.triangles_per_particle, r.dt, r.seconds,
                r.particle_steps_per_s, r.contacts, r.broad_phase_s, r.pre_check_s, r.triangles_s,
                r.triangle_pairs_per_step, r.body_pairs_per_step, r.method.c_str());
  return buf;
}

std::string to_text(const MeshBenchResult& r) {
  char buf[768];
  const double total = r.broad_phase_s + r.pre_check_s + r.triangles_s;
  std::snprintf(buf, sizeof buf,
                "mesh benchmark: %zu granulates of %.0f triangles in a hopper, %llu steps of %.3g s, %d thread(s), %s\n"
                "%.4f s, %.4g particle-steps/s, %zu contacts, %.0f body pairs and %.0f triangle pairs per step\n"
                "contact detection (thread-seconds): broad phase %.3f s (%.0f %%), pre-check %.3f s (%.0f %%), "
                "triangles %.3f s (%.0f %%)\n",
                r.n, r.triangles_per_particle, static_cast<unsigned long long>(r.steps), r.dt, r.threads,
                r.method.c_str(), r.seconds, r.particle_steps_per_s, r.contacts, r.body_pairs_per_step,
                r.triangle_pairs_per_step, r.broad_phase_s, 100 * r.broad_phase_s / total, r.pre_check_s,
                100 * r.pre_check_s / total, r.triangles_s, 100 * r.triangles_s / total);
  return buf;
}

}  // namespace cascade::bench
