// Prescribed wall motion (dem/wall_motion.hpp): a schedule's velocities and the distance they
// travel, a turning wall's vertices against the exact rotation, and a sphere dropped on a
// conveyor belt (a surface velocity U on triangles that do not move): it slides, then rolls at
// 2U/7 (angular momentum about the contact point is conserved), while the belt feels the
// friction force mu m g.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <utility>
#include <numbers>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/world/world.hpp"
#include "support/paddle_box.hpp"

namespace cascade {
namespace {

TEST(WallMotion, AScheduleIsPiecewiseLinearAndHeldOutsideItsKeys) {
  WallMotion m;
  m.schedule = {{1.0, {0, 0, 0}, {0, 0, 0}}, {3.0, {2, 0, 0}, {0, 0, 4}}, {4.0, {2, -2, 0}, {0, 0, 4}}};
  EXPECT_EQ(m.at(0.0).velocity[0], 0.0);
  EXPECT_DOUBLE_EQ(m.at(2.0).velocity[0], 1.0);
  EXPECT_DOUBLE_EQ(m.at(2.5).angular_velocity[2], 3.0);
  EXPECT_DOUBLE_EQ(m.at(3.5).velocity[1], -1.0);
  EXPECT_EQ(m.at(9.0).velocity[1], -2.0);
  EXPECT_TRUE(m.turns());
  m.schedule[1].time = 1.0;  // not after the key before it
  EXPECT_THROW(validate(m, "wall"), Error);
  WallMotion bad;
  bad.surface_velocity[0] = std::nan("");
  EXPECT_THROW(validate(bad, "wall"), Error);
}

geometry::TriangleMesh square(double half) {
  return {{{-half, -half, 0}, {half, -half, 0}, {half, half, 0}, {-half, half, 0}}, {{0, 1, 2}, {0, 2, 3}}};
}

MeshSettings empty_space(double dt) {
  MeshSettings s;
  s.dt = dt;
  s.domain = {{-10, -10, -10}, {10, 10, 10}};
  return s;
}

TEST(WallMotion, ATurningWallFollowsTheExactRotationAboutItsAxisPoint) {
  const double dt = 1e-3, w = 2.0;
  MeshSettings s = empty_space(dt);
  WallMotion m;
  m.angular_velocity = {0, 0, w};
  m.axis_point = {0.5, 0.0, 0.0};
  s.wall_motions = {{7, m}};
  std::vector<MeshShape> shapes = {MeshShape::boundary("plate", square(0.2), 0)};
  RigidBodies b;
  b.add(7, shapes[0], 0, nullptr, -1, {0, 0, 0}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  MeshSystem sys(s, shapes, b);
  for (int k = 0; k < 500; ++k) sys.step();
  const double angle = w * sys.time(), c = std::cos(angle), sn = std::sin(angle);
  const geometry::TriangleMesh start = square(0.2);
  for (std::size_t k = 0; k < 4; ++k) {
    const Vec3 r = sub(start.vertices[k], m.axis_point);
    const Vec3 want{m.axis_point[0] + c * r[0] - sn * r[1], m.axis_point[1] + sn * r[0] + c * r[1], 0.0};
    const Vec3 got = sys.world_vertex(0, k);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(got[a], want[a], 1e-12) << "vertex " << k << " axis " << a;
  }
  EXPECT_EQ(sys.angular_velocity(0)[2], w);
  EXPECT_EQ(sys.bodies().x[0], 0.5);  // a turning wall is kept at its axis point
}

TEST(WallMotion, AScheduledWallTravelsTheIntegralOfItsVelocity) {
  const double dt = 1e-3;
  MeshSettings s = empty_space(dt);
  WallMotion m;
  m.schedule = {{0.0, {0, 0, 0}, {0, 0, 0}}, {1.0, {1, 0, 0}, {0, 0, 0}}};
  s.wall_motions = {{0, m}};
  std::vector<MeshShape> shapes = {MeshShape::boundary("plate", square(0.2), 0)};
  RigidBodies b;
  b.add(0, shapes[0], 0, nullptr, -1, {0, 0, 0}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  MeshSystem sys(s, shapes, b);
  for (int k = 0; k < 1500; ++k) sys.step();
  // t²/2 up to t = 1, then 1 m/s: 0.5 + 0.5.
  EXPECT_NEAR(sys.bodies().x[0], 1.0, 1e-9);
  EXPECT_EQ(sys.bodies().vx[0], 1.0);
}

TEST(WallMotion, OnlyWallsMoveByPrescriptionAndEachOnce) {
  MeshSettings s = empty_space(1e-3);
  std::vector<MeshShape> shapes = {MeshShape::boundary("plate", square(0.2), 0)};
  RigidBodies b;
  b.add(0, shapes[0], 0, nullptr, -1, {0, 0, 0}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  s.wall_motions = {{3, WallMotion{}}};
  EXPECT_THROW(MeshSystem(s, shapes, b), Error);  // no body 3
  s.wall_motions = {{0, WallMotion{}}, {0, WallMotion{}}};
  EXPECT_THROW(MeshSystem(s, shapes, b), Error);
}

Material rubber() {
  Material m;
  m.name = "rubber";
  m.density = 1200;
  m.youngs_modulus = 1e7;
  m.poisson_ratio = 0.4;
  m.restitution = 0.3;
  m.friction = 0.4;
  return m;
}

TEST(WallMotion, ASphereOnAConveyorBeltEndsRollingAtTwoSeventhsOfItsSpeed) {
  const double r = 0.01, U = 0.5, dt = 2e-5, g = 9.81;
  WorldDef def;
  def.spheres.dt = dt;
  def.spheres.gravity = {0, 0, -g};
  def.spheres.materials = {rubber()};
  def.spheres.domain = {{-1, -1, -0.1}, {1, 1, 1}};
  // Resting on the belt (its Hertz overlap under its weight is about 0.6 µm).
  def.particles.add(0, r, def.spheres.materials[0], 0, {0, 0, r - 5e-7}, {0, 0, 0}, {0, 0, 0});
  def.bodies.dt = dt;
  def.bodies.gravity = def.spheres.gravity;
  def.bodies.materials = def.spheres.materials;
  def.bodies.domain = def.spheres.domain;
  WallMotion belt;
  belt.surface_velocity = {U, 0, 0};
  def.bodies.wall_motions = {{1, belt}};
  def.shapes = {MeshShape::boundary("belt", square(0.5), 0)};
  def.rigid_bodies.add(1, def.shapes[0], 0, &def.bodies.materials[0], 0, {0, 0, 0}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  World world(def);
  const double mass = 1200 * 4.0 / 3.0 * std::numbers::pi * r * r * r, mu = 0.4;
  // Sliding: the belt pulls with mu m g, so the sphere gains U·2/7 in 2U/(7 mu g) ≈ 36 ms.
  for (int k = 0; k < 500; ++k) world.step();
  EXPECT_NEAR(world.bodies().bodies().fx[0], -mu * mass * g, 0.03 * mu * mass * g) << "the belt feels the friction";
  for (int k = 0; k < 9500; ++k) world.step();
  const Particles& p = world.spheres().particles();
  EXPECT_NEAR(p.vx[0], 2.0 * U / 7.0, 0.01 * 2.0 * U / 7.0);
  EXPECT_NEAR(p.wy[0] * r, 2.0 * U / 7.0 - U, 0.01 * U);  // rolls: the contact point moves with the belt
  EXPECT_EQ(world.bodies().world_vertex(0, 2)[0], 0.5) << "the belt's triangles do not move";
}

// A closed box of frictionless, perfectly elastic beads under gravity, stirred by a paddle
// turning about the vertical axis: nothing dissipates, so the work the paddle's prescribed
// motion does (the power −(F·v + T·ω) integrated over the steps) is the change of the beads'
// kinetic, rotational, potential and elastic energy.
TEST(WallMotion, ThePaddlesWorkIsTheChangeOfTheBeadsEnergy) {
  const double dt = 2e-5;
  Material bead = rubber();
  bead.friction = 0, bead.restitution = 1.0;
  WorldDef def = testing::paddle_in_a_box(bead, 0.005, 0.01, false);
  World world(def);
  auto energy = [&] {
    const DemStats st = world.stats();
    return st.kinetic + st.rotational + st.potential + st.elastic;
  };
  const double start = energy();
  double work = 0, before = world.bodies().power(0);
  for (int k = 0; k < 12000; ++k) {  // 0.24 s: about a third of a turn
    world.step();
    const double after = world.bodies().power(0);
    work += 0.5 * (before + after) * dt;
    before = after;
  }
  const double gained = energy() - start;
  EXPECT_GT(work, 0.005) << "the paddle must have stirred the beads for the test to test anything";
  EXPECT_NEAR(gained, work, 0.01 * work);
}

}  // namespace
}  // namespace cascade
