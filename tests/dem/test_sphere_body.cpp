// Spheres against triangulated bodies in one World (world/world.hpp): a sphere hitting a fixed
// cube face-on (Hertz's contact time and the configured restitution), edge-on and corner-on
// (the restitution, and one contact however many triangles see it), a sphere resting on a
// free cube that rests on a plane (forces balance through both groups), and a pour of spheres
// onto cubes that resumes bit for bit from its state and runs the same on 1 and 2 threads.
#include <gtest/gtest.h>

#include <bit>
#include <cstdio>
#include <cmath>
#include <numbers>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/world/world.hpp"
#include "cascade/geometry/shapes.hpp"

namespace cascade {
namespace {

Material glass(double e, double mu = 0.0) {
  Material m;
  m.name = "glass";
  m.density = 2500;
  m.youngs_modulus = 1e8;
  m.poisson_ratio = 0.3;
  m.restitution = e;
  m.friction = mu;
  return m;
}

constexpr double kRadius = 0.01, kHalf = 0.05, kMargin = 1e-4;

// One sphere, moving with `velocity` towards a fixed rigid cube of half size kHalf at the
// origin from `start`.
WorldDef impact(double e, Vec3 start, Vec3 velocity, double dt) {
  WorldDef def;
  def.spheres.dt = dt;
  def.spheres.materials = {glass(e)};
  def.spheres.domain = {{-1, -1, -1}, {1, 1, 1}};
  def.particles.add(0, kRadius, def.spheres.materials[0], 0, start, velocity, {0, 0, 0});
  def.bodies.dt = dt;
  def.bodies.materials = def.spheres.materials;
  def.bodies.domain = def.spheres.domain;
  def.shapes = {MeshShape::boundary("cube", geometry::box({kHalf, kHalf, kHalf}), kMargin)};
  def.rigid_bodies.add(1, def.shapes[0], 0, nullptr, -1, {0, 0, 0}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  return def;
}

struct Impact {
  double restitution;   // outgoing over incoming speed along the approach direction
  double contact_time;  // steps in contact × dt
  std::size_t most_contacts;
};

Impact run_impact(double e, Vec3 direction, double speed, double dt) {
  // Start just out of reach (r + margin) of the feature along -direction.
  const double n = std::sqrt(dot(direction, direction));
  const Vec3 u{direction[0] / n, direction[1] / n, direction[2] / n};
  // The feature the sphere aims at: the point of the cube's surface along -u from the centre
  // of the approach, i.e. the face centre, edge midpoint or corner at kHalf·sign(-u).
  Vec3 feature{};
  for (int a = 0; a < 3; ++a) feature[a] = std::abs(u[a]) > 1e-12 ? (u[a] < 0 ? kHalf : -kHalf) : 0.0;
  const double gap = 1e-4;
  const double back = kRadius + kMargin + gap;
  const Vec3 start{feature[0] - u[0] * back, feature[1] - u[1] * back, feature[2] - u[2] * back};
  World world(impact(e, start, {u[0] * speed, u[1] * speed, u[2] * speed}, dt));
  Impact out{0, 0, 0};
  std::uint64_t in_contact = 0;
  bool touched = false;
  for (int s = 0; s < 200000; ++s) {
    world.step();
    const std::size_t c = world.coupling().contacts().size();
    out.most_contacts = std::max(out.most_contacts, c);
    if (c > 0) touched = true, ++in_contact;
    if (touched && c == 0) break;
  }
  const Particles& p = world.spheres().particles();
  out.restitution = -(p.vx[0] * u[0] + p.vy[0] * u[1] + p.vz[0] * u[2]) / speed;
  out.contact_time = static_cast<double>(in_contact) * dt;
  return out;
}

double hertz_contact_time(const Material& m, double r, double v) {
  const double e_star = m.youngs_modulus / (1 - m.poisson_ratio * m.poisson_ratio);  // against a rigid body
  const double mass = m.density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  return 2.868 * std::pow(mass * mass / (r * e_star * e_star * v), 0.2);
}

TEST(SphereBody, FaceOnImpactHasHertzsContactTimeAndTheRestitution) {
  const double v = 0.5, tc = hertz_contact_time(glass(1), kRadius, v), dt = tc / 400;
  const Impact elastic = run_impact(1.0, {0, 0, -1}, v, dt);
  std::printf("face-on: contact time %.6g s (Hertz %.6g s), restitution %.6f\n", elastic.contact_time, tc, elastic.restitution);
  EXPECT_NEAR(elastic.contact_time, tc, 0.02 * tc);
  EXPECT_NEAR(elastic.restitution, 1.0, 0.01);
  EXPECT_EQ(elastic.most_contacts, 1u) << "the face is two triangles: one contact";
  for (double e : {0.3, 0.7}) EXPECT_NEAR(run_impact(e, {0, 0, -1}, v, dt).restitution, e, 0.01 * e) << e;
}

TEST(SphereBody, OffCentreOnTheFaceDiagonalIsStillOneContact) {
  // Aimed at the diagonal the two triangles of the top face share.
  const double v = 0.5, dt = hertz_contact_time(glass(1), kRadius, v) / 400;
  const Vec3 start{0.01, 0.01, kHalf + kRadius + kMargin + 1e-4};
  World world(impact(0.5, start, {0, 0, -v}, dt));
  std::size_t most = 0, steps = 0;
  for (int s = 0; s < 20000 && !(steps > 0 && world.coupling().contacts().empty()); ++s) {
    world.step();
    most = std::max(most, world.coupling().contacts().size());
    steps += world.coupling().contacts().empty() ? 0 : 1;
  }
  EXPECT_EQ(most, 1u);
  EXPECT_NEAR(world.spheres().particles().vz[0], 0.5 * v, 0.005 * v);
}

TEST(SphereBody, EdgeAndCornerImpactsHaveTheRestitutionAndOneContact) {
  const double v = 0.5, dt = hertz_contact_time(glass(1), kRadius, v) / 400;
  for (const Vec3 dir : {Vec3{-1, 0, -1}, Vec3{-1, -1, -1}, Vec3{0, 1, 1}}) {
    for (double e : {0.5, 1.0}) {
      const Impact i = run_impact(e, dir, v, dt);
      std::printf("towards (%g, %g, %g), e = %g: restitution %.6f, contact time %.6g s\n", dir[0], dir[1], dir[2], e,
                  i.restitution, i.contact_time);
      EXPECT_NEAR(i.restitution, e, 0.01 * e) << dir[0] << " " << dir[1] << " " << dir[2];
      EXPECT_EQ(i.most_contacts, 1u) << "an edge has 2-4 triangles, a corner 3-6: one contact";
    }
  }
}

TEST(SphereBody, ASphereStartingDeepInAMeshIsRefused) {
  WorldDef def = impact(0.5, {0, 0, kHalf + 0.5 * kRadius}, {0, 0, 0}, 1e-6);
  try {
    World world(std::move(def));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("particle 0 starts"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("mesh wall 'cube'"), std::string::npos) << e.what();
  }
}

// A free cube resting on a plane with a sphere resting on it: the plane carries both weights.
TEST(SphereBody, ASphereRestsOnAFreeCubeOnAPlane) {
  const double dt = 1e-5;
  WorldDef def;
  def.spheres.dt = dt;
  def.spheres.gravity = {0, 0, -9.81};
  Material m = glass(0.3, 0.4);
  m.youngs_modulus = 1e7;
  def.spheres.materials = {m};
  def.spheres.domain = {{-1, -1, -1}, {1, 1, 1}};
  def.particles.add(0, kRadius, m, 0, {0.01, -0.005, 2 * kHalf + kRadius + kMargin - 1e-5}, {0, 0, 0}, {0, 0, 0});
  def.bodies.dt = dt;
  def.bodies.gravity = def.spheres.gravity;
  def.bodies.materials = def.spheres.materials;
  def.bodies.domain = def.spheres.domain;
  def.bodies.walls = {Wall{{0, 0, 0}, {0, 0, 1}, 0, "floor"}};
  def.shapes = {MeshShape::particle("cube", geometry::box({kHalf, kHalf, kHalf}), kMargin)};
  def.rigid_bodies.add(1, def.shapes[0], 0, &m, 0, {0, 0, kHalf + kMargin - 1e-6}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  World world(std::move(def));
  world.advance(12000);  // 0.12 s: both settle
  const Particles& p = world.spheres().particles();
  const RigidBodies& b = world.bodies().bodies();
  EXPECT_LT(std::hypot(p.vx[0], p.vy[0], p.vz[0]), 1e-3);
  EXPECT_LT(std::hypot(b.vx[0], b.vy[0], b.vz[0]), 1e-3);
  ASSERT_EQ(world.coupling().contacts().size(), 1u);
  // The sphere's weight reaches the cube: its force from the floor balances both weights.
  const double sphere_weight = 9.81 / p.inv_mass[0], cube_weight = 9.81 * b.mass[0];
  EXPECT_NEAR(b.fz[0], 0.0, 0.02 * (sphere_weight + cube_weight)) << "net force on the resting cube";
  EXPECT_GT(p.z[0], 2 * kHalf) << "on top of the cube";
}

// Spheres poured onto free cubes on a plane: the state after 2 × 300 steps with a restore in
// between equals 600 straight steps, bit for bit, and so does a run on one thread.
WorldDef pour() {
  WorldDef def;
  const double dt = 5e-6;
  Material m = glass(0.4, 0.5);
  m.rolling_friction = 0.05;
  m.youngs_modulus = 1e7;
  def.spheres.dt = dt;
  def.spheres.gravity = {0, 0, -9.81};
  def.spheres.materials = {m};
  def.spheres.domain = {{-0.2, -0.2, -0.01}, {0.2, 0.2, 0.4}};
  def.spheres.walls = {Wall{{0, 0, 0}, {0, 0, 1}, 0, "floor"}};
  std::uint32_t id = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      for (int k = 0; k < 3; ++k)
        def.particles.add(id++, 0.006, m, 0, {-0.06 + 0.024 * i, -0.06 + 0.024 * j, 0.075 + 0.015 * k},
                          {0, 0, -1.0}, {0, 0, 0});
  def.bodies.dt = dt;
  def.bodies.gravity = def.spheres.gravity;
  def.bodies.materials = def.spheres.materials;
  def.bodies.domain = def.spheres.domain;
  def.bodies.walls = def.spheres.walls;
  def.shapes = {MeshShape::particle("cube", geometry::box({0.03, 0.03, 0.03}), 5e-4)};
  def.rigid_bodies.add(id++, def.shapes[0], 0, &m, 0, {-0.035, 0, 0.0305}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  def.rigid_bodies.add(id++, def.shapes[0], 0, &m, 0, {0.035, 0.01, 0.0305}, {0.97, 0, 0, 0.2}, {0, 0, 0}, {0, 0, 0});
  return def;
}

void expect_same(const World::State& a, const World::State& b) {
  for (auto m : kParticleArrays)
    for (std::size_t i = 0; i < a.spheres.particles.size(); ++i)
      ASSERT_EQ(std::bit_cast<std::uint64_t>((a.spheres.particles.*m)[i]), std::bit_cast<std::uint64_t>((b.spheres.particles.*m)[i]));
  const RigidBodies &x = a.bodies.bodies, &y = b.bodies.bodies;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (auto member : {&RigidBodies::x, &RigidBodies::z, &RigidBodies::vz, &RigidBodies::qw, &RigidBodies::lx,
                        &RigidBodies::fz, &RigidBodies::ty})
      ASSERT_EQ(std::bit_cast<std::uint64_t>((x.*member)[i]), std::bit_cast<std::uint64_t>((y.*member)[i]));
  ASSERT_EQ(a.contacts.size(), b.contacts.size());
  for (std::size_t k = 0; k < a.contacts.size(); ++k)
    for (int d = 0; d < 3; ++d)
      ASSERT_EQ(std::bit_cast<std::uint64_t>(a.contacts[k].spring[d]), std::bit_cast<std::uint64_t>(b.contacts[k].spring[d]));
}

TEST(SphereBody, APourOntoCubesResumesBitForBitAndIgnoresTheThreadCount) {
  World straight(pour());
  std::size_t most = 0;
  auto advance = [&](int steps) {
    for (int s = 0; s < steps; ++s) straight.step(), most = std::max(most, straight.coupling().contacts().size());
  };
  advance(3000);
  const World::State half = straight.state();
  advance(3000);
  EXPECT_GT(most, 10u) << "spheres land on the cubes";

  World resumed(pour());
  resumed.restore(half);
  resumed.advance(3000);
  expect_same(straight.state(), resumed.state());

  const int threads = thread_count();
  set_thread_count(1);
  World single(pour());
  single.advance(6000);
  set_thread_count(threads);
  expect_same(straight.state(), single.state());
}

// Spheres poured onto a mesh floor (800 triangles): while it stays still, each sphere's
// triangles come from candidate lists kept from its last neighbour-list rebuild; the same floor
// given a motion of zero velocity is searched afresh every step. The two runs, and one
// restored halfway, give the same bits.
WorldDef pour_on_mesh_floor(bool searched_every_step) {
  WorldDef def = pour();
  def.spheres.walls.clear();
  def.bodies.walls.clear();
  def.rigid_bodies = RigidBodies{};
  geometry::TriangleMesh floor;
  constexpr int kCells = 20;
  for (int j = 0; j <= kCells; ++j)
    for (int i = 0; i <= kCells; ++i) floor.vertices.push_back({-0.1 + 0.01 * i, -0.1 + 0.01 * j, 0.06});
  for (int j = 0; j < kCells; ++j)
    for (int i = 0; i < kCells; ++i) {
      const std::uint32_t a = std::uint32_t(j * (kCells + 1) + i), b = a + 1, c = a + kCells + 2, d = a + kCells + 1;
      floor.triangles.push_back({a, b, c});
      floor.triangles.push_back({a, c, d});
    }
  def.shapes = {MeshShape::boundary("floor", floor, 0)};
  const std::uint32_t id = static_cast<std::uint32_t>(def.particles.size());
  def.rigid_bodies.add(id, def.shapes[0], 0, &def.bodies.materials[0], 0, {0, 0, 0}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  if (searched_every_step) def.bodies.wall_motions = {{id, WallMotion{}}};  // "moves": no candidate lists
  return def;
}

TEST(SphereBody, CandidateListsOfAStillWallGiveTheContactsOfAFreshSearch) {
  World kept(pour_on_mesh_floor(false)), searched(pour_on_mesh_floor(true));
  std::size_t most = 0;
  World::State half;
  for (int s = 0; s < 8000; ++s) {
    kept.step(), searched.step();
    most = std::max(most, kept.coupling().contacts().size());
    if (s == 3999) half = kept.state();
  }
  EXPECT_GT(most, 50u) << "the spheres land on the floor";
  EXPECT_GT(kept.spheres().rebuilds(), 5u) << "through several rebuilds";
  expect_same(kept.state(), searched.state());
  World resumed(pour_on_mesh_floor(false));
  resumed.restore(half);
  resumed.advance(4000);
  expect_same(kept.state(), resumed.state());
}

// A wet sphere 30 µm above a mesh floor: the liquid bridge pulls it, but the pair is apart —
// no solid contact in the stats, and no elastic energy (it was NaN: Hertz at a negative overlap).
TEST(SphereBody, APairApartIsNoContactInTheStats) {
  WorldDef def = pour_on_mesh_floor(false);
  def.particles = Particles{};
  Material wet = def.spheres.materials[0];
  wet.surface_tension = 0.072, wet.liquid_volume = 1e-12;
  def.spheres.materials = {wet};
  def.bodies.materials = def.spheres.materials;
  def.particles.add(0, 0.006, wet, 0, {0, 0, 0.06 + 0.006 + 3e-5}, {0, 0, 0}, {0, 0, 0});
  World world(def);
  world.step();
  const DemStats st = world.stats();
  EXPECT_TRUE(std::isfinite(st.elastic));
  EXPECT_EQ(st.contacts, 0u);
  // Willett's bridge to a plane (R = 2 r = 12 mm, S = (s/2) √(R/V)), gravity not in the force.
  const double R = 0.012, gap = 3e-5, S = 0.5 * gap * std::sqrt(R / 1e-12);
  const double willett = 2 * std::numbers::pi * R * 0.072 / (1 + 2.1 * S + 10 * S * S);
  EXPECT_NEAR(world.spheres().particles().fz[0], -willett, 1e-4 * willett) << "the bridge pulls it to the floor (the gap of the step: 1e-5 less)";
}

}  // namespace
}  // namespace cascade
