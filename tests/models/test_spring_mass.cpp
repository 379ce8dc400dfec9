#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/core/random.hpp"
#include "models/model_scenes.hpp"

namespace cascade::models {
namespace {

SpringMassSettings water(double r) {
  SpringMassSettings s;
  s.radius = r;
  s.density = 1000;
  s.spring = 8000;
  s.damping = 0.5;
  s.shear = 0.5;
  s.dt = 5e-5;
  s.domain.box = {{0, 0, 0}, {1, 1, 1}};
  return s;
}

TEST(SpringMass, PairForceIsTheNvidiaSampleLaw) {
  // Two particles overlapping by 2 mm, closing at 0.3 m/s with a sideways slip of 0.1 m/s.
  SpringMassSettings s = water(0.01);
  s.attraction = 20;
  ParticleSet p;
  p.add(0, {0.5, 0.5, 0.5}, {0.15, 0.1, 0});
  p.add(1, {0.518, 0.5, 0.5}, {-0.15, 0, 0});
  const SpringMassSystem sys(s, p);
  const double m = sys.mass(), overlap = 0.02 - 0.018;
  // On particle 0 (normal +x): -k δ n + c v_rel + k_t v_t + k_a d, with v_rel = v1 - v0.
  const double fx = -8000 * overlap + 0.5 * (-0.3) + 0 + 20 * 0.018;
  const double fy = 0.5 * (-0.1) + 0.5 * (-0.1);
  const ParticleSet& q = sys.particles();
  for (std::size_t i = 0; i < 2; ++i) {
    const double sign = q.id[i] == 0 ? 1 : -1;
    EXPECT_NEAR(q.ax[i] * m, sign * fx, 1e-12);
    EXPECT_NEAR(q.ay[i] * m, sign * fy, 1e-12);
    EXPECT_NEAR(q.az[i], 0.0, 1e-12);
  }
}

TEST(SpringMass, AnElasticHeadOnCollisionReversesTheVelocities) {
  SpringMassSettings s = water(0.01);
  s.damping = s.shear = 0;
  ParticleSet p;
  p.add(0, {0.4, 0.5, 0.5}, {0.2, 0, 0});
  p.add(1, {0.6, 0.5, 0.5}, {-0.2, 0, 0});
  SpringMassSystem sys(s, p);
  while (sys.time() < 1.0) sys.step();
  const ParticleSet& q = sys.particles();
  for (std::size_t i = 0; i < 2; ++i) EXPECT_NEAR(std::abs(q.vx[i]), 0.2, 2e-3);  // O(dt) of the symplectic step
  EXPECT_LT(q.vx[q.id[0] == 0 ? 0 : 1], 0.0);
}

// A loose, jittered column of 320 particles in a box: it collapses, splashes and comes to rest,
// the total energy (kinetic + potential + elastic) falling at every sample.
TEST(SpringMass, AWaterColumnSettlesWithEnergyDecayingMonotonically) {
  const double r = 0.01;
  SpringMassSettings s = water(r);
  s.gravity = {0, 0, -9.81};
  s.walls = {Wall{{0, 0, 0}, {1, 0, 0}, -1, "x-min"}, Wall{{0.1, 0, 0}, {-1, 0, 0}, -1, "x-max"},
             Wall{{0, 0, 0}, {0, 1, 0}, -1, "y-min"}, Wall{{0, 0.1, 0}, {0, -1, 0}, -1, "y-max"},
             Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
  ParticleSet p;
  Random rng(7);
  for (int k = 0; k < 20; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i)
        p.add(static_cast<std::uint32_t>(p.size()),
              {0.012 + 0.025 * i + rng.uniform(-2e-3, 2e-3), 0.012 + 0.025 * j + rng.uniform(-2e-3, 2e-3),
               0.012 + 0.025 * k}, {0, 0, 0});
  SpringMassSystem sys(s, p);
  auto total = [&] {
    const SpringMassStats st = sys.stats();
    return st.energy.kinetic + st.energy.potential + st.elastic;
  };
  double previous = total();
  const double start = previous;
  for (int sample = 0; sample < 400; ++sample) {
    for (int k = 0; k < 100; ++k) sys.step();
    const double e = total();
    ASSERT_LE(e, previous + 1e-12 * std::abs(start)) << "sample " << sample;
    previous = e;
  }
  // At rest: what moves is the slow creep of a frictionless pack (r.m.s. speed below 5 mm/s,
  // against sqrt(g r) = 0.3 m/s).
  EXPECT_LT(sys.stats().energy.kinetic, 1e-5 * std::abs(start));
  EXPECT_LT(previous, start);
}

// A jelly cube (5³ particles joined by springs) flying and spinning with no gravity and no
// walls: the momentum stays what it was; the springs keep the cube together.
TEST(SpringMass, ASoftBodyConservesMomentumInFreeFlight) {
  const double r = 0.01, dx = 2 * r;
  SpringMassSettings s = water(r);
  s.bond_stiffness = 4000;
  s.bond_damping = 0.2;
  ParticleSet p;
  std::vector<Bond> bonds;
  const int n = 5;
  auto id = [&](int i, int j, int k) { return static_cast<std::uint32_t>(i + n * (j + n * k)); };
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const Vec3 x{0.3 + dx * i, 0.3 + dx * j, 0.3 + dx * k};
        const double w = 2.0, cx = 0.3 + 2 * dx, cy = 0.3 + 2 * dx;  // spin about z through the centre
        p.add(id(i, j, k), x, {0.5 - w * (x[1] - cy), 0.2 + w * (x[0] - cx), 0.1});
      }
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (int c = 0; c <= 1; ++c)
          for (int b = -1; b <= 1; ++b)
            for (int a = -1; a <= 1; ++a) {
              if (c == 0 && (b < 0 || (b == 0 && a <= 0))) continue;
              if (i + a < 0 || i + a >= n || j + b < 0 || j + b >= n || k + c >= n) continue;
              bonds.push_back({id(i, j, k), id(i + a, j + b, k + c), dx * std::sqrt(double(a * a + b * b + c * c))});
            }
  SpringMassSystem sys(s, p, bonds);
  auto momentum = [&] {
    Vec3 m{0, 0, 0};
    const ParticleSet& q = sys.particles();
    for (std::size_t i = 0; i < q.size(); ++i) m[0] += q.vx[i], m[1] += q.vy[i], m[2] += q.vz[i];
    return m;
  };
  const Vec3 before = momentum();
  for (int k = 0; k < 6000; ++k) sys.step();  // 0.3 s, several turns of the spin
  const Vec3 after = momentum();
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(after[a], before[a], 1e-12 * double(n * n * n));
  // Still a cube: every bond within 5 % of its rest length.
  EXPECT_LT(sys.stats().elastic, 0.5 * 4000 * std::pow(0.05 * dx, 2) * double(bonds.size()));
}

TEST(SpringMass, ResultsDoNotDependOnTheThreadCount) {
  auto run = [](int threads) {
    set_thread_count(threads);
    SpringMassSettings s = water(0.01);
    s.gravity = {0, 0, -9.81};
    s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
    ParticleSet p;
    test::fill_block(p, {0.3, 0.3, 0.0}, {0.5, 0.5, 0.2}, 0.021);
    SpringMassSystem sys(s, p);
    for (int i = 0; i < 500; ++i) sys.step();
    set_thread_count(0);
    return sys.state();
  };
  const ModelState a = run(1), b = run(2);
  ASSERT_EQ(a.particles.id, b.particles.id);
  for (std::size_t i = 0; i < a.particles.size(); ++i) {
    ASSERT_EQ(a.particles.x[i], b.particles.x[i]);
    ASSERT_EQ(a.particles.vz[i], b.particles.vz[i]);
  }
}

TEST(SpringMass, RejectsATimeStepAboveTheStabilityLimit) {
  SpringMassSettings s = water(0.01);
  s.dt = 2e-4;  // sqrt(m / 2k) = 5.1e-4 s: 0.39 of it
  ParticleSet p;
  p.add(0, {0.5, 0.5, 0.5}, {0, 0, 0});
  try {
    SpringMassSystem sys(s, p);
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("exceeds 0.3 of the critical time step"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace cascade::models
