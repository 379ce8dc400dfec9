// Long validations of spheres in an SPH fluid (release build only): Archimedes' buoyancy on a
// sphere held in water at rest, and a floating sphere's draught.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "cascade/world/world.hpp"
#include "models/model_scenes.hpp"

namespace cascade::models {
namespace {

// Water at rest in an infinite tank (periodic in x and y, floor at z = 0), gravity ramped up
// over 0.25 s, a sphere of radius `cells` spacings held at mid-depth: the fluid's force on it,
// averaged over 0.5–0.8 s, is ρ g V within 3 % (V: the ball's volume; measured −2.15 % at 3
// spacings; in a tank twice as wide over 0.8–1.2 s −2.17 % at 3 and −1.85 % at 5), its sideways
// force and torque near zero.
void held_sphere(int cells, double tolerance) {
  // Periodic images two kernel widths apart; five spacings of water above it.
  const double dx = 0.01, R = cells * dx, width = 2 * R + 6 * dx, H = 2 * R + 10 * dx;
  SphSettings s;
  s.spacing = dx;
  s.gravity = {0, 0, -9.81};
  s.domain.box = {{0, 0, -0.05}, {width, width, 2 * H}};
  s.domain.periodic = {true, true, false};
  s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
  s.viscosity = 0.1;
  s.gravity_ramp = 0.25;
  const Vec3 c{0.5 * width, 0.5 * width, 0.5 * H};
  ParticleSet all, p;
  test::fill_block(all, {0, 0, 0}, {width, width, H}, dx);
  for (std::size_t i = 0; i < all.size(); ++i) {
    const Vec3 d{all.x[i] - c[0], all.y[i] - c[1], all.z[i] - c[2]};
    if (dot(d, d) >= (R + 0.5 * dx) * (R + 0.5 * dx)) p.add(std::uint32_t(p.size()), {all.x[i], all.y[i], all.z[i]}, {0, 0, 0});
  }
  Solid ball;
  ball.centre = c, ball.radius = R;
  s.dt = 1e-3;
  s.allow_large_dt = true;
  s.dt = 0.25 * SphSystem(s, p, {&ball, 1}).critical_time_step();
  s.allow_large_dt = false;
  SphSystem sys(s, p, {&ball, 1});
  Vec3 force{0, 0, 0}, torque{0, 0, 0};
  int samples = 0;
  while (sys.time() < 0.8) {
    sys.set_solids({&ball, 1});
    sys.step();
    if (sys.time() < 0.5) continue;
    for (int a = 0; a < 3; ++a) force[a] += sys.solid_forces()[0][a], torque[a] += sys.solid_torques()[0][a];
    ++samples;
  }
  for (int a = 0; a < 3; ++a) force[a] /= samples, torque[a] /= samples;
  const double archimedes = 1000.0 * 9.81 * 4.0 / 3.0 * std::numbers::pi * R * R * R;
  std::printf("R = %d dx: Fz = %.6g N, rho g V = %.6g N (%+.3f %%), Fx %.3g Fy %.3g, T %.3g %.3g %.3g\n", cells,
              force[2], archimedes, 100 * (force[2] / archimedes - 1), force[0], force[1], torque[0], torque[1], torque[2]);
  EXPECT_NEAR(force[2], archimedes, tolerance * archimedes);
  EXPECT_LT(std::abs(force[0]), 0.01 * archimedes);
  EXPECT_LT(std::abs(force[1]), 0.01 * archimedes);
  EXPECT_LT(std::sqrt(dot(torque, torque)), 0.01 * archimedes * R);
}

TEST(FluidSpheres, AHeldSphereFeelsArchimedesBuoyancy) { held_sphere(3, 0.03); }

// A ball lighter than water let go under the surface of a tank (periodic in x and y), through a
// World: it rises and floats with the fraction f = ρ_ball / ρ_water of its volume under water —
// the cap of height x R with x² (3 − x) = 4 f, so its centre (x − 1) R below the water line, the
// line being where the water's volume and the part of the ball under it would reach. Its mean
// height over 1.2–1.6 s within a fifth of a spacing of that.
void floating_ball(double density, double start_height = 0.5) {
  const double dx = 0.01, R = 3 * dx, width = 14 * dx, depth = 10 * dx;
  WorldDef def;
  Material wood;
  wood.name = "wood", wood.density = density, wood.youngs_modulus = 1e7, wood.poisson_ratio = 0.3;
  def.spheres.materials = {wood};
  def.spheres.domain = {{0, 0, -0.05}, {width, width, 0.3}};
  def.spheres.periodic = {true, true, false};
  def.spheres.gravity = {0, 0, -9.81};
  def.spheres.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
  const Vec3 start{0.5 * width, 0.5 * width, std::max(R, start_height * depth)};
  def.particles.add(0, R, wood, 0, start, {0, 0, 0}, {0, 0, 0});
  FluidDef fluid;
  SphSettings& s = fluid.settings;
  s.spacing = dx, s.gravity = def.spheres.gravity, s.walls = def.spheres.walls, s.viscosity = 0.1, s.gravity_ramp = 0.4;
  s.domain.box = def.spheres.domain, s.domain.periodic = def.spheres.periodic;
  ParticleSet all;
  test::fill_block(all, {0, 0, 0}, {width, width, depth}, dx);
  for (std::size_t i = 0; i < all.size(); ++i) {
    const Vec3 d{all.x[i] - start[0], all.y[i] - start[1], all.z[i] - start[2]};
    if (dot(d, d) >= (R + 0.5 * dx) * (R + 0.5 * dx))
      fluid.particles.add(std::uint32_t(fluid.particles.size()), {all.x[i], all.y[i], all.z[i]}, {0, 0, 0});
  }
  s.dt = 1e-3, s.allow_large_dt = true;
  const double dt = 0.25 * SphSystem(s, fluid.particles).critical_time_step();
  s.dt = dt, s.allow_large_dt = false;
  def.spheres.dt = dt;
  def.bodies.dt = dt, def.bodies.gravity = def.spheres.gravity, def.bodies.materials = def.spheres.materials;
  def.bodies.domain = def.spheres.domain;
  def.fluid = std::move(fluid);
  World world(std::move(def));
  const double volume = 4.0 / 3.0 * std::numbers::pi * R * R * R;
  const double water = double(world.fluid()->particles().size()) * world.fluid()->mass() / 1000.0;
  const double f = density / 1000.0;
  const double line = (water + f * volume) / (width * width);
  double lo = 0, hi = 2;  // x² (3 − x) = 4 f, increasing on [0, 2]
  for (int it = 0; it < 60; ++it) ((0.5 * (lo + hi)) * (0.5 * (lo + hi)) * (3 - 0.5 * (lo + hi)) < 4 * f ? lo : hi) = 0.5 * (lo + hi);
  const double expected = line - (0.5 * (lo + hi) - 1) * R;
  double sum = 0;
  int samples = 0;
  while (world.time() < 1.6) {
    world.step();
    if (world.time() < 1.2) continue;
    sum += world.spheres().particles().z[0];
    ++samples;
  }
  const double mean = sum / samples;
  std::printf("floating ball of %g kg/m3 from %.3f m: centre %.5f m, expected %.5f m (%+.3f spacings)\n", density,
              start[2], mean, expected, (mean - expected) / dx);
  EXPECT_NEAR(mean, expected, 0.25 * dx);
}

TEST(FluidSpheres, AFloatingBallSinksToItsArchimedesDraught) { floating_ball(800); }
// Let go lying on the floor: the water under it (where none fits, the floor's pressure stands
// in for it) lifts it off.
TEST(FluidSpheres, ABallLyingOnTheFloorRisesToItsDraught) { floating_ball(500, 0); }

}  // namespace
}  // namespace cascade::models
