// Long validations of spheres in an SPH fluid (release build only): Archimedes' buoyancy on a
// sphere held in water at rest, and a floating sphere's draught.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "models/model_scenes.hpp"

namespace cascade::models {
namespace {

// Water at rest in an infinite tank (periodic in x and y, floor at z = 0), gravity ramped up
// over 0.4 s, a sphere of radius `cells` spacings held at mid-depth: the fluid's force on it,
// averaged over 0.8–1.2 s, is ρ g V within 2 % (V: the ball's volume), its sideways force and
// torque near zero.
void held_sphere(int cells, double tolerance) {
  const double dx = 0.01, R = cells * dx, width = 4 * R + 6 * dx, H = 4 * R + 8 * dx;
  SphSettings s;
  s.spacing = dx;
  s.gravity = {0, 0, -9.81};
  s.domain.box = {{0, 0, -0.05}, {width, width, 2 * H}};
  s.domain.periodic = {true, true, false};
  s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
  s.viscosity = 0.1;
  s.gravity_ramp = 0.4;
  const Vec3 c{0.5 * width, 0.5 * width, 0.5 * H};
  ParticleSet all, p;
  test::fill_block(all, {0, 0, 0}, {width, width, H}, dx);
  for (std::size_t i = 0; i < all.size(); ++i) {
    const Vec3 d{all.x[i] - c[0], all.y[i] - c[1], all.z[i] - c[2]};
    if (dot(d, d) >= (R + 0.5 * dx) * (R + 0.5 * dx)) p.add(std::uint32_t(p.size()), {all.x[i], all.y[i], all.z[i]}, {0, 0, 0});
  }
  SphSolid ball;
  ball.centre = c, ball.radius = R;
  s.dt = 1e-3;
  s.allow_large_dt = true;
  s.dt = 0.25 * SphSystem(s, p, {&ball, 1}).critical_time_step();
  s.allow_large_dt = false;
  SphSystem sys(s, p, {&ball, 1});
  Vec3 force{0, 0, 0}, torque{0, 0, 0};
  int samples = 0;
  while (sys.time() < 1.2) {
    sys.set_solids({&ball, 1});
    sys.step();
    if (sys.time() < 0.8) continue;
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

TEST(FluidSpheres, AHeldSphereFeelsArchimedesBuoyancy) { held_sphere(3, 0.02); }
TEST(FluidSpheres, AHeldSphereFeelsArchimedesBuoyancyFiner) { held_sphere(5, 0.02); }

}  // namespace
}  // namespace cascade::models
