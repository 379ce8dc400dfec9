// Rigid triangulated bodies: free rotation (momentum exact, energy bounded, the analytic
// precession of a symmetric top), a cube at rest on a plane, a head-on face collision with
// the configured restitution, and an icosphere against the sphere DEM.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/core/random.hpp"
#include "cascade/dem/dem_system.hpp"
#include "cascade/dem/mesh_system.hpp"
#include "cascade/geometry/shapes.hpp"

namespace cascade {
namespace {

Material steel(double e = 0.5, double mu = 0.3) {
  Material m;
  m.name = "steel";
  m.density = 7800;
  m.youngs_modulus = 2e11;
  m.poisson_ratio = 0.3;
  m.restitution = e;
  m.friction = mu;
  return m;
}

MeshSettings settings(double dt, Vec3 g = {0, 0, 0}) {
  MeshSettings s;
  s.dt = dt;
  s.gravity = g;
  s.materials = {steel()};
  s.domain = {{-10, -10, -10}, {10, 10, 10}};
  return s;
}

double norm(const Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

TEST(MeshBodies, FreeTumblingConservesAngularMomentumExactlyAndEnergyClosely) {
  std::vector<MeshShape> shapes{MeshShape::particle("rock", geometry::granulate(30, 0.1, 7), 0.001)};
  RigidBodies b;
  const MeshSettings s = settings(1e-4);
  b.add(0, shapes[0], 0, &s.materials[0], 0, {0, 0, 0}, {1, 0.2, -0.3, 0.1}, {0.5, 0, 0}, {3, -7, 11});
  MeshSystem sys(s, shapes, b);
  const auto m0 = sys.momentum();
  const double e0 = sys.stats().rotational + sys.stats().kinetic;
  double worst = 0;
  for (int i = 0; i < 20000; ++i) {
    sys.step();
    worst = std::max(worst, std::abs(sys.stats().rotational + sys.stats().kinetic - e0) / e0);
  }
  const auto m1 = sys.momentum();
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(m1[0][k], m0[0][k], 1e-15 * norm(m0[0]) + 1e-18);
  // Angular momentum about the origin: the body's own plus r × p (r moves with the body).
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(m1[1][k], m0[1][k], 1e-12 * norm(m0[1]));
  EXPECT_LT(worst, 1e-4) << "energy error of the splitting, bounded (dt·|ω| = 1.4e-3)";
}

TEST(MeshBodies, SymmetricTopPrecessesAtTheAnalyticRate) {
  // A square prism (I1 = I2 ≠ I3): its symmetry axis precesses about L at |L| / I1.
  std::vector<MeshShape> shapes{MeshShape::particle("prism", geometry::box({0.05, 0.05, 0.15}), 0.001)};
  const MeshSettings s = settings(1e-5);
  RigidBodies b;
  b.add(0, shapes[0], 0, &s.materials[0], 0, {0, 0, 0}, {1, 0, 0, 0}, {0, 0, 0}, {2, 0, 9});
  MeshSystem sys(s, shapes, b);
  // Moments ascend: the long axis has the smallest (i1), the other two are equal.
  const double i2 = sys.bodies().i2[0];
  ASSERT_NEAR(sys.bodies().i3[0], i2, 1e-12 * i2);
  const Vec3 l{sys.bodies().lx[0], sys.bodies().ly[0], sys.bodies().lz[0]};
  const double L = norm(l);
  for (int i = 0; i < 20000; ++i) sys.step();
  // The prism's long axis in the world (vertices 7 and 3 differ in z only), against the
  // analytic e(t): e(0) = z turned about l̂ by Ω t, Ω = L / I_perp.
  const Vec3 top = sys.world_vertex(0, 7), bottom = sys.world_vertex(0, 3);
  const Vec3 axis{top[0] - bottom[0], top[1] - bottom[1], top[2] - bottom[2]};
  const double angle = L / i2 * sys.time();
  const Vec3 k{l[0] / L, l[1] / L, l[2] / L}, e0{0, 0, 1};
  const double c = std::cos(angle), sn = std::sin(angle), kd = k[2];
  const Vec3 kxe{k[1] * e0[2] - k[2] * e0[1], k[2] * e0[0] - k[0] * e0[2], k[0] * e0[1] - k[1] * e0[0]};
  Vec3 expected;
  for (int a = 0; a < 3; ++a) expected[a] = e0[a] * c + kxe[a] * sn + k[a] * kd * (1 - c);
  const double len = norm(axis);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(axis[a] / len, expected[a], 2e-4) << a;
}

TEST(MeshBodies, ACubeOnAPlaneComesToRestAndStays) {
  const double h = 0.05, eps = 0.001;
  std::vector<MeshShape> shapes{MeshShape::particle("cube", geometry::box({h, h, h}), eps)};
  MeshSettings s = settings(2e-5, {0, 0, -9.81});
  s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
  RigidBodies b;
  b.add(0, shapes[0], 0, &s.materials[0], 0, {0, 0, h + eps}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  MeshSystem sys(s, shapes, b);
  for (int i = 0; i < 20000; ++i) sys.step();  // 0.4 s
  const double z1 = sys.bodies().z[0];
  for (int i = 0; i < 20000; ++i) sys.step();
  const auto& bb = sys.bodies();
  EXPECT_NEAR(bb.z[0], z1, 1e-7) << "no creep";
  EXPECT_LT(norm({bb.vx[0], bb.vy[0], bb.vz[0]}), 1e-5);
  EXPECT_LT(norm(sys.angular_velocity(0)), 1e-4);
  EXPECT_NEAR(bb.x[0], 0.0, 1e-9);
  EXPECT_NEAR(bb.qw[0], 1.0, 1e-9) << "no tilt";
  // Static equilibrium: the weight carried by the margin overlap, k·δ = m g.
  const double m = bb.mass[0];
  const double k = m * std::pow(1.0 / (0.5 * eps), 2);
  EXPECT_NEAR(h + eps - bb.z[0], m * 9.81 / k, 1e-3 * m * 9.81 / k);
  EXPECT_EQ(sys.stats().contacts, 4u) << "the four corners";
}

// A cube on a plane under gravity tilted by 20° (a slope): with μ = 0.5 > tan 20° its contacts'
// tangential springs hold it (static friction: no creep); with μ = 0.2 it slides with
// a = g (sin θ − μ cos θ).
TEST(MeshBodies, ACubeHoldsOnASlopeItsFrictionCarriesAndSlidesDownASteeperOne) {
  const double h = 0.05, eps = 0.001, theta = 20.0 * std::numbers::pi / 180.0, g = 9.81;
  std::vector<MeshShape> shapes{MeshShape::particle("cube", geometry::box({h, h, h}), eps)};
  for (const double mu : {0.5, 0.2}) {
    MeshSettings s = settings(2e-5, {g * std::sin(theta), 0, -g * std::cos(theta)});
    s.materials = {steel(0.5, mu)};
    s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
    RigidBodies b;
    b.add(0, shapes[0], 0, &s.materials[0], 0, {0, 0, h + eps - 1e-6}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
    MeshSystem sys(s, shapes, b);
    for (int i = 0; i < 10000; ++i) sys.step();  // 0.2 s: settled, or sliding
    const double x1 = sys.bodies().x[0], v1 = sys.bodies().vx[0];
    for (int i = 0; i < 10000; ++i) sys.step();
    const double x2 = sys.bodies().x[0], v2 = sys.bodies().vx[0];
    if (mu > std::tan(theta)) {
      EXPECT_LT(std::abs(x2 - x1), 1e-7) << "static friction holds the cube: no creep";
      EXPECT_LT(std::abs(v2), 1e-5);
      EXPECT_NEAR(sys.bodies().qw[0], 1.0, 1e-6) << "no tipping";
    } else {
      const double a = g * (std::sin(theta) - mu * std::cos(theta));
      EXPECT_NEAR((v2 - v1) / 0.2, a, 0.01 * a) << "sliding on the cone";
    }
  }
}

class HeadOnCubes : public ::testing::TestWithParam<double> {};

TEST_P(HeadOnCubes, ReboundWithTheConfiguredRestitution) {
  const double e = GetParam(), h = 0.02, eps = 0.0005, v = 0.5;
  std::vector<MeshShape> shapes{MeshShape::particle("cube", geometry::box({h, h, h}), eps)};
  MeshSettings s = settings(1e-6);
  s.materials = {steel(e, 0.0)};
  RigidBodies b;
  b.add(0, shapes[0], 0, &s.materials[0], 0, {-h - eps - 1e-4, 0, 0}, {1, 0, 0, 0}, {v, 0, 0}, {0, 0, 0});
  b.add(1, shapes[0], 0, &s.materials[0], 0, {h + eps + 1e-4, 0, 0}, {1, 0, 0, 0}, {-v, 0, 0}, {0, 0, 0});
  MeshSystem sys(s, shapes, b);
  bool touched = false;
  for (int i = 0; i < 20000; ++i) {
    sys.step();
    touched = touched || sys.stats().contacts > 0;
    if (touched && sys.stats().contacts == 0) break;
  }
  ASSERT_TRUE(touched);
  ASSERT_EQ(sys.stats().contacts, 0u) << "separated";
  EXPECT_NEAR(-sys.bodies().vx[0] / v, e, 0.01 * e);
  EXPECT_NEAR(sys.bodies().vx[1] / v, e, 0.01 * e);
  // Exactly parallel faces have no unique closest points: the first touch is sampled
  // asymmetrically, a small spurious spin (measured 5e-5 v/h) that must stay small.
  EXPECT_LT(norm(sys.angular_velocity(0)), 1e-3 * v / h);
}

INSTANTIATE_TEST_SUITE_P(Restitution, HeadOnCubes, ::testing::Values(0.2, 0.5, 0.9));

TEST(MeshBodies, AFineIcosphereBouncesLikeASphere) {
  // The same linear spring and damping for both: the icosphere (radius R, margin ε) and the
  // DEM sphere of radius R + ε dropped on a plane at 0.3 m/s.
  const double R = 0.01, eps = 2e-4, v = 0.3, k = 2e5, e = 0.6;
  std::vector<MeshShape> shapes{MeshShape::particle("ball", geometry::icosphere(3, R), eps)};
  MeshSettings s = settings(1e-6);
  s.materials = {steel(e, 0.0)};
  s.normal_stiffness = k;
  s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
  RigidBodies b;
  b.add(0, shapes[0], 0, &s.materials[0], 0, {0, 0, R + eps + 1e-5}, {1, 0, 0, 0}, {0, 0, -v}, {0, 0, 0});
  MeshSystem mesh(s, shapes, b);
  double t_contact = 0;
  for (int i = 0; i < 50000 && !(t_contact > 0 && mesh.stats().contacts == 0); ++i) {
    mesh.step();
    if (mesh.stats().contacts > 0) t_contact += s.dt;
  }
  const double rebound_mesh = mesh.bodies().vz[0];

  DemSettings ds;
  ds.dt = 1e-6;
  ds.law = ContactLaw::kLinear;
  ds.linear.normal = k;
  ds.materials = s.materials;
  ds.walls = s.walls;
  ds.domain = s.domain;
  Particles p;
  p.add(0, R + eps, s.materials[0], 0, {0, 0, R + eps + 1e-5}, {0, 0, -v}, {0, 0, 0});
  // Same mass as the polyhedron (slightly less than the ball's).
  const double mass = mesh.bodies().mass[0];
  p.inv_mass[0] = 1.0 / mass;
  DemSystem sphere(ds, p);
  double t_sphere = 0;
  for (int i = 0; i < 50000 && !(t_sphere > 0 && sphere.stats().contacts == 0); ++i) {
    sphere.step();
    if (sphere.stats().contacts > 0) t_sphere += ds.dt;
  }
  const double rebound_sphere = sphere.particles().vz[0];
  EXPECT_NEAR(rebound_mesh / v, e, 0.01 * e);
  EXPECT_NEAR(rebound_mesh / rebound_sphere, 1.0, 0.01);
  EXPECT_NEAR(t_contact / t_sphere, 1.0, 0.02);
}

TEST(MeshBodies, BadInputIsNamed) {
  geometry::TriangleMesh open = geometry::box({1, 1, 1});
  open.triangles.pop_back();
  EXPECT_THROW(MeshShape::particle("lid", open, 0.01), Error);
  std::vector<MeshShape> shapes{MeshShape::particle("cube", geometry::box({0.01, 0.01, 0.01}), 1e-4)};
  RigidBodies b;
  const MeshSettings s = settings(1.0);  // far above the critical step
  b.add(3, shapes[0], 0, &s.materials[0], 0, {0, 0, 0}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  try {
    MeshSystem sys(s, shapes, b);
    FAIL();
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("critical time step"), std::string::npos) << err.what();
  }
  RigidBodies outside;
  outside.add(4, shapes[0], 0, &s.materials[0], 0, {0, 0, 20}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  MeshSettings ok = settings(1e-6);
  try {
    MeshSystem sys(ok, shapes, outside);
    FAIL();
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("body 4"), std::string::npos) << err.what();
  }
  // A state whose contacts name a body the scene lacks, or hold a spring that is not a number.
  RigidBodies one;
  one.add(5, shapes[0], 0, &ok.materials[0], 0, {0, 0, 0}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  MeshSystem sys(ok, shapes, one);
  MeshSystem::State st = sys.state();
  st.contacts.push_back({0, 7, {0, 0, 0}, {0, 0, 1}, 1e-5, {0, 0, 0}});
  try {
    sys.restore(st);
    FAIL() << "a contact with body 7 of 1 was restored";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("a contact of bodies 0 and 7, which this scene does not have"), std::string::npos)
        << err.what();
  }
  st.contacts.back().b = 0xffffffffu;  // the first plane wall: the scene has none
  EXPECT_THROW(sys.restore(st), Error);
  ok.walls = {Wall{{0, 0, -1}, {0, 0, 1}, -1, "floor"}};
  MeshSystem floored(ok, shapes, one);
  st = floored.state();
  st.contacts.push_back({0, 0xffffffffu, {0, 0, 0}, {0, 0, 1}, 1e-5, {std::nan(""), 0, 0}});
  try {
    floored.restore(st);
    FAIL() << "a spring that is not a number was restored";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("a contact with a number that is not finite"), std::string::npos) << err.what();
  }
}

}  // namespace
}  // namespace cascade

namespace cascade {
namespace {

TEST(MeshBodies, TheSameStateForOneAndTwoThreads) {
  auto run = [](int threads) {
    set_thread_count(threads);
    std::vector<MeshShape> shapes{MeshShape::particle("rock", geometry::granulate(12, 0.006, 3), 0.0005)};
    MeshSettings s = settings(2e-5, {0, 0, -9.81});
    s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
    s.materials = {steel(0.4, 0.5)};
    s.characteristic_speed = 2.0;
    RigidBodies b;
    Random rng(5);
    for (std::uint32_t i = 0; i < 48; ++i) {
      const double q[4] = {rng.normal(), rng.normal(), rng.normal(), rng.normal()};
      b.add(i, shapes[0], 0, &s.materials[0], 0, {(i % 4) * 0.0135, (i / 4 % 4) * 0.0135, 0.008 + (i / 16) * 0.0135},
            {q[0], q[1], q[2], q[3]}, {0, 0, 0}, {0, 0, 0});
    }
    MeshSystem sys(s, shapes, b);
    std::size_t most = 0;
    for (int i = 0; i < 5000; ++i) {
      sys.step();
      most = std::max(most, sys.stats().contacts);
    }
    EXPECT_GT(most, 40u) << "a pile in contact";
    return sys.bodies();
  };
  const int before = thread_count();
  const RigidBodies one = run(1), two = run(2);
  set_thread_count(before);
  for (std::size_t i = 0; i < one.size(); ++i) {
    ASSERT_EQ(one.x[i], two.x[i]) << i;
    ASSERT_EQ(one.z[i], two.z[i]) << i;
    ASSERT_EQ(one.qw[i], two.qw[i]) << i;
    ASSERT_EQ(one.lx[i], two.lx[i]) << i;
  }
}

}  // namespace
}  // namespace cascade

namespace cascade {
namespace {

TEST(MeshBodies, AMovingMeshWallCarriesABodyAlong) {
  // A square plate (two triangles, not closed) moving up at 0.2 m/s lifts the cube on it.
  const double h = 0.01, eps = 5e-4, v = 0.2;
  geometry::TriangleMesh plate;
  plate.vertices = {{-0.1, -0.1, 0}, {0.1, -0.1, 0}, {0.1, 0.1, 0}, {-0.1, 0.1, 0}};
  plate.triangles = {{0, 1, 2}, {0, 2, 3}};
  std::vector<MeshShape> shapes{MeshShape::particle("cube", geometry::box({h, h, h}), eps),
                                MeshShape::boundary("plate", plate, eps)};
  MeshSettings s = settings(1e-5, {0, 0, -9.81});
  RigidBodies b;
  b.add(0, shapes[0], 0, &s.materials[0], 0, {0, 0, h + 2 * eps + 1e-4}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  b.add(1, shapes[1], 1, nullptr, -1, {0, 0, 0}, {1, 0, 0, 0}, {0, 0, v}, {0, 0, 0});
  MeshSystem sys(s, shapes, b);
  for (int i = 0; i < 20000; ++i) sys.step();  // 0.2 s
  EXPECT_NEAR(sys.bodies().z[1], v * 0.2, 1e-12) << "the wall follows its prescribed velocity";
  EXPECT_NEAR(sys.bodies().vz[0], v, 0.02 * v) << "the cube rides on it";
  EXPECT_GT(sys.bodies().z[0], h + v * 0.15);
}

}  // namespace
}  // namespace cascade
