#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "models/model_scenes.hpp"

namespace cascade::models {
namespace {

TEST(WendlandC2, IntegratesToOneAndItsGradientIsTheDerivative) {
  const WendlandC2 k(0.3);
  // ∫ W dV = ∫ 4π r² W(r) dr, Simpson's rule.
  const int n = 2000;
  double sum = 0;
  for (int i = 0; i <= n; ++i) {
    const double r = k.h * i / n, w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
    sum += w * 4 * std::numbers::pi * r * r * k.w(r);
  }
  EXPECT_NEAR(sum * k.h / n / 3, 1.0, 1e-10);
  for (double r : {0.01, 0.1, 0.2, 0.29}) {
    const double e = 1e-6, fd = (k.w(r + e) - k.w(r - e)) / (2 * e);
    EXPECT_NEAR(k.dw_over_r(r) * r, fd, 1e-6 * std::abs(fd));
  }
  EXPECT_EQ(k.w(0.3), 0.0);
  EXPECT_EQ(k.dw_over_r(0.31), 0.0);
}

SphSettings periodic_box(double dx, int cells) {
  SphSettings s;
  s.spacing = dx;
  s.sound_speed = 20;
  s.domain.box = {{0, 0, 0}, {cells * dx, cells * dx, cells * dx}};
  s.domain.periodic = {true, true, true};
  s.dt = 1e-4;
  return s;
}

TEST(Sph, AFullLatticeHasTheRestDensityAndNoForce) {
  ParticleSet p;
  test::fill_block(p, {0, 0, 0}, {0.1, 0.1, 0.1}, 0.01);
  SphSystem sys(periodic_box(0.01, 10), p);
  for (std::size_t i = 0; i < sys.particles().size(); ++i) {
    ASSERT_NEAR(sys.density()[i], 1000.0, 1e-9);
    ASSERT_NEAR(sys.particles().ax[i], 0.0, 1e-9);
    ASSERT_NEAR(sys.particles().az[i], 0.0, 1e-9);
  }
}

TEST(Sph, ACompressedLatticePushesApartSymmetrically) {
  // One particle displaced towards a neighbour: it is pushed back, and the total force is zero.
  ParticleSet p;
  test::fill_block(p, {0, 0, 0}, {0.1, 0.1, 0.1}, 0.01);
  p.x[0] += 0.003;
  SphSystem sys(periodic_box(0.01, 10), p);
  double total[3] = {0, 0, 0};
  const ParticleSet& q = sys.particles();
  for (std::size_t i = 0; i < q.size(); ++i) {
    total[0] += q.ax[i], total[1] += q.ay[i], total[2] += q.az[i];
    if (q.id[i] == 0) {
      EXPECT_LT(q.ax[i], -1.0);
    }
  }
  for (double t : total) EXPECT_NEAR(t, 0.0, 1e-9);
}

TEST(Sph, ResultsDoNotDependOnTheThreadCount) {
  auto run = [](int threads) {
    set_thread_count(threads);
    SphSystem sys = test::dam_break(0.146, 8);
    for (int i = 0; i < 100; ++i) sys.step();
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

TEST(Sph, RejectsATimeStepAboveTheCourantLimitAndParticlesBehindWalls) {
  SphSettings s = periodic_box(0.01, 10);
  s.dt = 1e-3;  // h/c = 0.015 / 20 = 7.5e-4: the ratio 1.33 is above 0.4
  ParticleSet p;
  test::fill_block(p, {0, 0, 0}, {0.1, 0.1, 0.1}, 0.01);
  try {
    SphSystem sys(s, p);
    FAIL() << "accepted dt above the limit";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the limit is 0.4"), std::string::npos) << e.what();
  }
  s.dt = 1e-4;
  s.domain.periodic = {true, true, false};
  s.walls = {Wall{{0, 0, 0.05}, {0, 0, 1}, -1, "wall at line 7"}};
  EXPECT_THROW({ SphSystem sys(s, p); }, Error);
}

// IISPH at ten times the weakly compressible time step: one particle thrown into a lattice at
// rest; the pressure solve keeps the density within 1 % and nothing blows up.
TEST(Sph, IisphKeepsTheDensityAtTenTimesTheTimeStep) {
  SphSettings s = periodic_box(0.01, 10);
  s.solver = SphSettings::Solver::kIisph;
  s.dt = 10 * 0.25 * 0.5 * 0.03 / 20;  // 10 x 0.25 h/c
  ParticleSet p;
  test::fill_block(p, {0, 0, 0}, {0.1, 0.1, 0.1}, 0.01);
  p.vx[0] = 0.1;
  SphSystem sys(s, p);
  double worst = 0;
  for (int k = 0; k < 30; ++k) {
    sys.step();
    worst = std::max(worst, sys.stats().max_density_error);
    ASSERT_LE(sys.last_iterations(), s.max_iterations);
  }
  EXPECT_LT(worst, 0.01);
  EXPECT_LT(sys.stats().max_speed, 0.1);  // the kick spreads, it does not grow
}

// IISPH at four times the weakly compressible step on a block collapsing in a closed box: the
// corners where the free surface meets the floor and two walls are held (with walls pushing by
// p_i alone the bottom corner particles sank through the floor in the first 20 steps).
TEST(Sph, IisphHoldsACollapsingBlockInAClosedBoxAtFourTimesTheStep) {
  SphSettings s;
  s.spacing = 0.01;
  s.gravity = {0, 0, -9.81};
  const Box tank{{0, 0, 0}, {0.36, 0.12, 0.24}};
  s.domain.box = {{-0.03, -0.03, -0.03}, {0.39, 0.15, 0.27}};  // the walls' particles inside
  for (int a = 0; a < 3; ++a) {
    Vec3 n{0, 0, 0};
    n[a] = 1;
    s.walls.push_back(Wall{tank.min, n, -1, "box"});
    n[a] = -1;
    s.walls.push_back(Wall{tank.max, n, -1, "box"});
  }
  ParticleSet p;
  test::fill_block(p, {0, 0, 0}, {0.12, 0.12, 0.12}, 0.01);
  s.solver = SphSettings::Solver::kIisph;
  s.dt = 1;
  s.allow_large_dt = true;
  s.dt = 0.1 * SphSystem(s, p).critical_time_step();  // 4 x the weakly compressible 0.25 h/c
  s.allow_large_dt = false;
  SphSystem sys(s, p);
  double compression = 0;
  for (int k = 0; k < 300; ++k) {  // 0.3 s: the front has hit the far wall
    sys.step();
    for (double rho : sys.density()) compression = std::max(compression, rho / 1000.0 - 1.0);
  }
  // No particle more than half a spacing behind a wall: the first wall layer sits there.
  const ParticleSet& q = sys.particles();
  double behind = 0;
  for (std::size_t i = 0; i < q.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      const double x = a == 0 ? q.x[i] : a == 1 ? q.y[i] : q.z[i];
      behind = std::max({behind, tank.min[a] - x, x - tank.max[a]});
    }
  EXPECT_LT(behind, 0.5 * s.spacing);
  EXPECT_LT(compression, 0.02);
  EXPECT_GT(*std::max_element(sys.particles().x.begin(), sys.particles().x.end()), 0.18);  // it did collapse
}

TEST(Sph, AParticleLeavingTheDomainStopsTheRunNamingIt) {
  SphSettings s = periodic_box(0.01, 10);
  s.domain.periodic = {true, true, false};
  ParticleSet p;
  test::fill_block(p, {0, 0, 0}, {0.1, 0.1, 0.1}, 0.01);
  p.vz[5] = -100;  // particle 5 sits at z = 0.005: gone in one step
  SphSystem sys(s, p);
  try {
    sys.step();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("particle 5 left the domain"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace cascade::models
