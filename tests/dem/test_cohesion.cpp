// SJKR cohesion (LIGGGHTS' `cohesion sjkr`): the pull is k times the contact area — the two
// spheres' intersection circle, or a sphere cut by a plane — and a sphere on a wall settles
// where the Hertz force balances it: δ from (4/3) E* √R δ^{3/2} = k π δ (2R − δ) without
// gravity; a sphere under a ceiling hangs on (it would fall without), and one on a floor does
// not creep.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "cascade/dem/contact_model.hpp"
#include "cascade/dem/dem_system.hpp"

namespace cascade {
namespace {

using contact::Coefficients;
using contact::ContactPoint;
using contact::Lanes3;

TEST(Cohesion, ThePullIsTheEnergyDensityTimesTheContactArea) {
  const double ra = 1e-3, rb = 2e-3, delta = 1e-5, k = 3e4;
  const double d = ra + rb - delta;
  const auto p = contact::sphere_pair<double>({0, 0, d}, d * d, {0, 0, 0}, {0, 0, 0}, ra, 1.0, 1.0, {0, 0, 0},
                                              {0, 0, 0}, rb, 1.0, 1.0);
  Coefficients<double> c{1e8, 4e7, 0.0, 0.9, 0.5, 0.0, k};
  const auto with = contact::evaluate<ContactLaw::kHertzMindlin, true>(p, c, 0.0, 1e-6, {0, 0, 0});
  c.cohesion = 0;
  const auto without = contact::evaluate<ContactLaw::kHertzMindlin, true>(p, c, 0.0, 1e-6, {0, 0, 0});
  // The intersection circle of two spheres at distance d: a² = (4 d² ra² − (d² − rb² + ra²)²) / (4 d²).
  const double a2 = (4 * d * d * ra * ra - std::pow(d * d - rb * rb + ra * ra, 2)) / (4 * d * d);
  EXPECT_NEAR(with.force.z - without.force.z, k * std::numbers::pi * a2, 1e-9 * k * std::numbers::pi * a2);
  EXPECT_EQ(with.fn, without.fn) << "the friction cone and rolling see the repulsion alone";
  // A plane: the circle where it cuts the sphere, a² = 2 r δ − δ².
  const auto q = contact::sphere_on_fixed<double>(delta, {0, 0, 1}, {0, 0, 0}, {0, 0, 0}, ra, 1.0, 1.0);
  c.cohesion = k;
  const auto plane = contact::evaluate<ContactLaw::kHertzMindlin, true>(q, c, 0.0, 1e-6, {0, 0, 0});
  c.cohesion = 0;
  const auto bare = contact::evaluate<ContactLaw::kHertzMindlin, true>(q, c, 0.0, 1e-6, {0, 0, 0});
  EXPECT_NEAR(bare.force.z - plane.force.z, k * std::numbers::pi * (2 * ra * delta - delta * delta), 1e-6);
}

Material wet(double k) {
  Material m;
  m.name = "wet glass";
  m.density = 2500;
  m.youngs_modulus = 1e7;
  m.poisson_ratio = 0.3;
  m.restitution = 0.3;
  m.friction = 0.5;
  m.cohesion_energy_density = k;
  return m;
}

DemSystem sphere_on(const Wall& wall, double k, const Vec3& gravity, double z, double r) {
  DemSettings s;
  s.dt = 2e-6;
  s.gravity = gravity;
  s.materials = {wet(k)};
  s.domain = {{-0.01, -0.01, -0.01}, {0.01, 0.01, 0.01}};
  s.walls = {wall};
  Particles p;
  p.add(0, r, s.materials[0], 0, {0, 0, z}, {0, 0, 0}, {0, 0, 0});
  return DemSystem(s, p);
}

TEST(Cohesion, ASphereOnAWallSettlesAtTheBalanceOfHertzAndCohesion) {
  const double r = 1e-3, k = 1e5;
  const double e_star = 1e7 / (1 - 0.3 * 0.3);  // a rigid wall
  // (4/3) E* √R δ^{1/2} = k π (2R − δ), by Newton's method.
  double root = 1e-3;
  for (int it = 0; it < 50; ++it) {
    const double g = 4.0 / 3.0 * e_star * std::sqrt(r) * root - k * std::numbers::pi * (2 * r - root * root);
    const double dg = 4.0 / 3.0 * e_star * std::sqrt(r) + 2 * k * std::numbers::pi * root;
    root -= g / dg;
  }
  const double expected = root * root;
  DemSystem sys = sphere_on(Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}, k, {0, 0, 0}, r - 0.2 * expected, r);
  for (int s = 0; s < 50000; ++s) sys.step();
  const double overlap = r - sys.state().particles.z[0];
  EXPECT_NEAR(overlap, expected, 0.01 * expected);
  EXPECT_LT(std::abs(sys.state().particles.vz[0]), 1e-6);
}

TEST(Cohesion, ASphereHangsUnderACeilingAndDoesNotCreepOnAFloor) {
  const double r = 1e-3;
  // Under a ceiling at z = 0 (normal down), gravity pulling it away: it hangs on with
  // cohesion, falls without.
  for (double k : {2e5, 0.0}) {
    DemSystem sys = sphere_on(Wall{{0, 0, 0}, {0, 0, -1}, -1, "ceiling"}, k, {0, 0, -9.81}, -r + 1e-6, r);
    for (int s = 0; s < 20000; ++s) sys.step();
    const double gap = -r - sys.state().particles.z[0];  // > 0: left the ceiling
    if (k > 0)
      EXPECT_LT(gap, 0.0) << "held by cohesion";
    else
      EXPECT_GT(gap, 1e-5) << "falls without cohesion";
  }
  // On a floor with gravity: no creep sideways, no drift down once settled.
  DemSystem floor = sphere_on(Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}, 2e5, {0, 0, -9.81}, r - 1e-6, r);
  for (int s = 0; s < 20000; ++s) floor.step();
  const double z1 = floor.state().particles.z[0];
  for (int s = 0; s < 20000; ++s) floor.step();
  EXPECT_NEAR(floor.state().particles.z[0], z1, 1e-12);
  EXPECT_EQ(floor.state().particles.x[0], 0.0);
}

}  // namespace
}  // namespace cascade

namespace cascade {
namespace {

Material water_wet() {
  Material m = wet(0.0);  // the same glass, wet with water instead of SJKR-cohesive
  m.surface_tension = 0.072;
  m.contact_angle = 0;
  m.liquid_volume = 1e-12;  // 1 nl: rupture at V^{1/3} = 0.1 mm
  return m;
}

// Willett et al. (2000), equal spheres: F = 2π R γ cos θ / (1 + 2.1 S + 10 S²), S = (s/2) √(R/V).
TEST(LiquidBridge, TheForceFollowsWillettsCurveUntilItRuptures) {
  const Material m = water_wet();
  const PairCoefficients pc = pair_coefficients(ContactLaw::kHertzMindlin, m, &m);
  EXPECT_NEAR(pc.rupture, 1e-4, 1e-12);
  const double r = 1e-3, gamma = 0.072, volume = 1e-12;
  const auto c = Coefficients<double>::of(pc);
  for (double gap : {0.0, 1e-5, 3e-5, 6e-5, 9e-5, 1.1e-4}) {
    const double d = 2 * r + gap;
    const auto p = contact::sphere_pair<double>({d, 0, 0}, d * d, {0, 0, 0}, {0, 0, 0}, r, 1.0, 1.0, {0, 0, 0}, {0, 0, 0},
                                                r, 1.0, 1.0);
    const auto out = contact::evaluate<ContactLaw::kHertzMindlin, true>(p, c, 0.0, 1e-6, {0, 0, 0});
    const double s = 0.5 * gap * std::sqrt(r / volume);
    const double expected = gap < 1e-4 ? 2 * std::numbers::pi * r * gamma / (1 + 2.1 * s + 10 * s * s) : 0.0;
    EXPECT_NEAR(out.force.x, expected, 1e-12) << "gap " << gap;  // towards the partner (+x)
    EXPECT_EQ(out.force.y, 0.0);
    EXPECT_EQ(out.spring.x, 0.0) << "apart: no spring";
  }
}

TEST(LiquidBridge, TwoWetSpheresApartAreDrawnTogetherAndDryOnesStay) {
  for (bool wet : {true, false}) {
    DemSettings s;
    s.dt = 2e-6;
    Material dry = water_wet();
    dry.liquid_volume = 0, dry.surface_tension = 0;
    s.materials = {wet ? water_wet() : dry};
    s.domain = {{-0.01, -0.01, -0.01}, {0.01, 0.01, 0.01}};
    Particles p;
    const double r = 1e-3;
    p.add(0, r, s.materials[0], 0, {-r - 2e-5, 0, 0}, {}, {});
    p.add(1, r, s.materials[0], 0, {r + 2e-5, 0, 0}, {}, {});
    DemSystem sys(s, p);
    for (int k = 0; k < 5000; ++k) sys.step();
    const auto st = sys.state();
    const double gap = st.particles.x[1] - st.particles.x[0] - 2 * r;
    if (wet) {
      EXPECT_LT(gap, 0.0) << "the bridge pulled them into contact";
    } else {
      EXPECT_NEAR(gap, 4e-5, 1e-15) << "no force at a distance";
    }
  }
}

}  // namespace
}  // namespace cascade
