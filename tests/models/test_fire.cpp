#include <gtest/gtest.h>

#include <cmath>

#include "cascade/core/error.hpp"
#include "cascade/models/fire.hpp"

namespace cascade::models {
namespace {

FireSettings still_air(double rate, double lifetime) {
  FireSettings s;
  s.dt = 1e-3;
  s.domain.box = {{-10, -10, -10}, {10, 10, 100}};
  s.cooling = 2;
  s.drag_time = 0.05;
  Emitter e;
  e.kind = EmitterKind::kDisc;
  e.radius = 0.1;
  e.rate = rate;
  e.lifetime = lifetime;
  e.temperature = 1200;
  e.label = "emitter";
  s.emitters.push_back(e);
  return s;
}

TEST(Fire, EmitsAtTheRateAndParticlesLiveTheirLifetime) {
  FireSystem fire(still_air(1000, 0.5));
  for (int k = 0; k < 300; ++k) fire.step();
  EXPECT_EQ(fire.stats().alive, 300u);  // 1,000/s for 0.3 s
  for (int k = 0; k < 700; ++k) fire.step();
  // Steady state: rate × lifetime alive; all emitted so far counted.
  EXPECT_NEAR(double(fire.stats().alive), 500.0, 1.0);
  EXPECT_EQ(fire.stats().emitted, 1000u);
  for (double a : fire.age()) EXPECT_LT(a, 0.5);
  // A disc emitter in the plane z = 0: in still air the particles rise straight up from it.
  const ParticleSet& p = fire.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_LE(p.x[i] * p.x[i] + p.y[i] * p.y[i], 0.1 * 0.1);
    EXPECT_GE(p.z[i], 0.0);
  }
  EXPECT_GT(fire.stats().mean_temperature, 300.0);
  EXPECT_LE(fire.stats().max_temperature, 1200.0);  // the newborn
}

// One particle in still air: T - T_a decays by exp(-k t), the buoyancy g (T - T_a)/T_a drives
// dv/dt = b(t) - v/τ, so v(t) = A τ'(e^{-kt} - e^{-t/τ}) and the height is its integral.
TEST(Fire, BuoyantRiseMatchesTheAnalyticSolution) {
  FireSettings s = still_air(0, 10);
  s.dt = 1e-4;
  s.emitters[0].kind = EmitterKind::kPoint;
  s.emitters[0].rate = 1.0 / s.dt;  // one particle in the first step, then none
  FireSystem fire(s);
  fire.step();
  ASSERT_EQ(fire.stats().alive, 1u);
  FireSettings quiet = s;
  quiet.emitters[0].rate = 0;
  FireSystem rise(quiet);
  FireSystem::State st = fire.state();
  rise.restore(st);
  const double k = s.cooling, tau = s.drag_time, A = 9.81 * (1200.0 - 300.0) / 300.0;
  const double c = A / (1.0 / tau - k);
  for (int step = 0; step < 10000; ++step) rise.step();
  const double t = rise.age()[0];
  const double v = c * (std::exp(-k * t) - std::exp(-t / tau));
  const double z = c * ((1 - std::exp(-k * t)) / k - tau * (1 - std::exp(-t / tau)));
  EXPECT_NEAR(rise.particles().vz[0], v, 2e-3 * std::abs(v));
  EXPECT_NEAR(rise.particles().z[0], z, 2e-3 * z);
  EXPECT_NEAR(rise.temperature()[0], 300 + 900 * std::exp(-k * t), 1e-9 * 900);
  EXPECT_DOUBLE_EQ(rise.particles().x[0], 0.0);
}

TEST(Fire, TurbulenceIsDivergenceFreeWithTheAskedSpeed) {
  FireSettings s = still_air(0, 1);
  s.turbulence = 0.5;
  s.turbulence_scale = 0.2;
  s.wind = {1, 0, 0};
  const FireSystem fire(s);
  double sum2 = 0;
  const int samples = 4000;
  for (int i = 0; i < samples; ++i) {
    const Vec3 x{0.013 * i, 0.007 * i, -0.011 * i};
    const Vec3 u = fire.air_velocity(x);
    sum2 += (u[0] - 1) * (u[0] - 1) + u[1] * u[1] + u[2] * u[2];
    // Central differences: the divergence is zero up to the O(h²) error, far below |∇u| ~ k u.
    const double h = 1e-5;
    double div = 0;
    for (int a = 0; a < 3; ++a) {
      Vec3 p = x, m = x;
      p[a] += h, m[a] -= h;
      div += (fire.air_velocity(p)[a] - fire.air_velocity(m)[a]) / (2 * h);
    }
    ASSERT_NEAR(div, 0.0, 1e-5) << i;
  }
  EXPECT_NEAR(std::sqrt(sum2 / samples), 0.5, 0.1);
}

TEST(Fire, RestoringAStateContinuesBitForBit) {
  FireSettings s = still_air(2000, 0.3);
  s.turbulence = 0.3;
  s.emitters[0].velocity_spread = 0.2;
  FireSystem a(s), b(s);
  for (int k = 0; k < 200; ++k) a.step();
  for (int k = 0; k < 100; ++k) b.step();
  FireSystem c(s);
  c.restore(b.state());
  for (int k = 0; k < 100; ++k) c.step();
  ASSERT_EQ(a.particles().id, c.particles().id);
  for (std::size_t i = 0; i < a.particles().size(); ++i) {
    ASSERT_EQ(a.particles().x[i], c.particles().x[i]);
    ASSERT_EQ(a.temperature()[i], c.temperature()[i]);
  }
}

TEST(Fire, RejectsBadEmitters) {
  FireSettings s = still_air(100, 1);
  s.emitters[0].radius = 0;
  EXPECT_THROW(FireSystem{s}, Error);
  s = still_air(100, -1);
  EXPECT_THROW(FireSystem{s}, Error);
  s.emitters.clear();
  EXPECT_THROW(FireSystem{s}, Error);
}

}  // namespace
}  // namespace cascade::models
