// Single impacts against analytic results: Hertz theory (Chung & Ooi 2011, tests 1 and 2),
// restitution, rolling with friction, free fall.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/core/random.hpp"
#include "cascade/dem/dem_system.hpp"

namespace cascade {
namespace {

Material glass() {
  Material m;
  m.name = "glass";
  m.density = 2800, m.youngs_modulus = 48e9, m.poisson_ratio = 0.2, m.restitution = 1.0;
  return m;
}

Material aluminium() {
  Material m;
  m.name = "aluminium";
  m.density = 2699, m.youngs_modulus = 70e9, m.poisson_ratio = 0.3, m.restitution = 1.0;
  return m;
}

DemSettings open_box(double half, double dt) {
  DemSettings s;
  s.dt = dt;
  s.domain = Box{{-half, -half, -half}, {half, half, half}};
  return s;
}

// Peak overlap, peak force and duration of the first contact of particle 0.
struct Impact {
  double max_overlap = 0, max_force = 0, duration = 0;
  double speed_before = 0, speed_after = 0;
};

Impact run_impact(DemSystem& sys, int max_steps, bool wall) {
  Impact r;
  bool touching = false, done = false;
  auto speed = [&] {
    const Particles& p = sys.particles();
    if (wall) return std::sqrt(p.vx[0] * p.vx[0] + p.vy[0] * p.vy[0] + p.vz[0] * p.vz[0]);
    // Relative speed of the two particles.
    const double dx = p.vx[1] - p.vx[0], dy = p.vy[1] - p.vy[0], dz = p.vz[1] - p.vz[0];
    return std::sqrt(dx * dx + dy * dy + dz * dz);
  };
  r.speed_before = speed();
  for (int s = 0; s < max_steps && !done; ++s) {
    sys.step();
    const DemStats st = sys.stats();
    if (st.contacts > 0) {
      touching = true;
      r.duration += sys.settings().dt;
      r.max_overlap = std::max(r.max_overlap, st.max_overlap);
      const Particles& p = sys.particles();
      for (std::size_t i = 0; i < p.size(); ++i)
        r.max_force = std::max(r.max_force, std::sqrt(p.fx[i] * p.fx[i] + p.fy[i] * p.fy[i] + p.fz[i] * p.fz[i]));
    } else if (touching) {
      done = true;
    }
  }
  r.speed_after = speed();
  EXPECT_TRUE(done) << "the contact did not end";
  return r;
}

TEST(HertzImpact, TwoGlassSpheresMatchHertzTheory) {
  // Chung & Ooi test 1: R = 10 mm, E = 48 GPa, ν = 0.2, ρ = 2800 kg/m³, ±10 m/s, e = 1.
  DemSettings s = open_box(0.1, 2e-8);
  s.materials = {glass()};
  Particles p;
  p.add(0, 0.01, s.materials[0], 0, {-0.0101, 0, 0}, {10, 0, 0}, {0, 0, 0});
  p.add(1, 0.01, s.materials[0], 0, {0.0101, 0, 0}, {-10, 0, 0}, {0, 0, 0});
  DemSystem sys(s, p);
  const Impact r = run_impact(sys, 20000, false);
  EXPECT_NEAR(r.max_overlap, 274e-6, 0.02 * 274e-6);
  EXPECT_NEAR(r.max_force, 10.70e3, 0.02 * 10.70e3);
  EXPECT_NEAR(r.duration, 40.4e-6, 0.02 * 40.4e-6);
  EXPECT_NEAR(r.speed_after / r.speed_before, 1.0, 1e-3);
}

// Ids at and above 2^31 are refused by name: the spring carry-over tags walls with the top bit.
TEST(Particles, AnIdOfTwoToTheThirtyFirstIsRefusedNamingIt) {
  DemSettings s = open_box(0.1, 2e-8);
  s.materials = {glass()};
  Particles p;
  p.add(0x80000000u, 0.01, s.materials[0], 0, {0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  try {
    DemSystem sys(s, p);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("particle 2147483648: ids must be below 2^31"), std::string::npos) << e.what();
  }
}

TEST(HertzImpact, AluminiumSphereOnARigidPlaneMatchesHertzTheory) {
  // Chung & Ooi test 2: R = 0.1 m, E = 70 GPa, ν = 0.3, ρ = 2699 kg/m³, 0.2 m/s.
  DemSettings s = open_box(1.0, 2e-7);
  s.materials = {aluminium()};
  s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
  Particles p;
  p.add(0, 0.1, s.materials[0], 0, {0, 0, 0.1 + 1e-6}, {0, 0, -0.2}, {0, 0, 0});
  DemSystem sys(s, p);
  const Impact r = run_impact(sys, 20000, true);
  EXPECT_NEAR(r.max_overlap, 49.7e-6, 0.02 * 49.7e-6);
  EXPECT_NEAR(r.max_force, 11.37e3, 0.02 * 11.37e3);
  EXPECT_NEAR(r.duration, 732e-6, 0.02 * 732e-6);
}

struct RestitutionCase {
  ContactLaw law;
  bool wall;
};

class Restitution : public ::testing::TestWithParam<RestitutionCase> {};

TEST_P(Restitution, ReboundOverImpactSpeedEqualsTheConfiguredCoefficient) {
  const auto [law, wall] = GetParam();
  for (double e = 0.1; e < 0.95; e += 0.1) {
    DemSettings s = open_box(0.1, law == ContactLaw::kLinear ? 2e-7 : 5e-8);
    Material m = glass();
    m.restitution = e;
    s.materials = {m};
    s.law = law;
    s.linear.normal = 1e6;  // given stiffness: contact time π sqrt(m*/k) ≈ 0.24 ms
    Particles p;
    if (wall) {
      s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
      p.add(0, 0.01, m, 0, {0, 0, 0.01 + 1e-7}, {0, 0, -1.0}, {0, 0, 0});
    } else {
      p.add(0, 0.01, m, 0, {-0.01 - 1e-7, 0, 0}, {0.5, 0, 0}, {0, 0, 0});
      p.add(1, 0.01, m, 0, {0.01 + 1e-7, 0, 0}, {-0.5, 0, 0}, {0, 0, 0});
    }
    DemSystem sys(s, p);
    const Impact r = run_impact(sys, 200000, wall);
    SCOPED_TRACE("e = " + std::to_string(e));
    EXPECT_NEAR(r.speed_after / r.speed_before, e, 0.01 * e);
  }
}

INSTANTIATE_TEST_SUITE_P(BothLawsBothPartners, Restitution,
                         ::testing::Values(RestitutionCase{ContactLaw::kHertzMindlin, false},
                                           RestitutionCase{ContactLaw::kHertzMindlin, true},
                                           RestitutionCase{ContactLaw::kLinear, false},
                                           RestitutionCase{ContactLaw::kLinear, true}));

TEST(RestitutionDamping, InvertsTheDimensionlessImpact) {
  for (ContactLaw law : {ContactLaw::kHertzMindlin, ContactLaw::kLinear}) {
    EXPECT_EQ(restitution_damping(law, 1.0), 0.0);
    double previous = 0.0;
    for (double e : {0.9, 0.5, 0.1}) {
      const double d = restitution_damping(law, e);
      EXPECT_GT(d, previous);  // more damping, less rebound
      previous = d;
      EXPECT_NEAR(restitution_of_damping(law, d), e, 1e-6);
    }
  }
  // Undamped linear oscillator: the rebound is exact.
  EXPECT_NEAR(restitution_of_damping(ContactLaw::kLinear, 0.0), 1.0, 1e-9);
}

TEST(Friction, ASphereSlidingWithoutSpinEndsRollingAtFiveSevenths) {
  for (ContactLaw law : {ContactLaw::kHertzMindlin, ContactLaw::kLinear}) {
    DemSettings s = open_box(5.0, 2e-6);
    s.gravity = {0, 0, -9.81};
    Material m = glass();
    m.friction = 0.3, m.restitution = 0.5;
    s.materials = {m};
    s.law = law;
    s.linear.normal = 1e5;
    s.walls = {Wall{{0, 0, -0.5}, {0, 0, 1}, -1, "floor"}};
    Particles p;
    // Resting on the floor (equilibrium overlap is tiny), sliding at 1 m/s.
    p.add(0, 0.01, m, 0, {-4.0, 0, -0.5 + 0.01}, {1.0, 0, 0}, {0, 0, 0});
    DemSystem sys(s, p);
    for (int i = 0; i < 75000; ++i) sys.step();  // 0.15 s; sliding ends after 2v/(7μg) ≈ 0.1 s
    const Particles& q = sys.particles();
    SCOPED_TRACE(contact_law_name(law));
    EXPECT_NEAR(q.vx[0], 5.0 / 7.0, 0.01 * 5.0 / 7.0);
    EXPECT_NEAR(q.wy[0] * 0.01, q.vx[0], 0.01 * q.vx[0]) << "rolling without slip";
  }
}

TEST(FreeFall, MatchesTheAnalyticTrajectory) {
  DemSettings s = open_box(100.0, 1e-4);
  s.allow_large_dt = true;  // no contact ever happens
  s.gravity = {0, 0, -9.81};
  s.materials = {glass()};
  Particles p;
  p.add(0, 0.01, s.materials[0], 0, {0, 0, 50}, {1, 0, 2}, {0, 0, 0});
  DemSystem sys(s, p);
  for (int i = 0; i < 20000; ++i) sys.step();
  const double t = sys.time();
  EXPECT_NEAR(t, 2.0, 1e-9);
  // Velocity Verlet is exact for constant acceleration (up to rounding).
  EXPECT_NEAR(sys.particles().z[0], 50 + 2 * t - 0.5 * 9.81 * t * t, 1e-9);
  EXPECT_NEAR(sys.particles().x[0], t, 1e-9);
  EXPECT_NEAR(sys.particles().vz[0], 2 - 9.81 * t, 1e-9);
  // The kick adds gravity; the state's force (what the output writes) is the whole force.
  const DemSystem::State st = sys.state();
  const double m = 1.0 / st.particles.inv_mass[0];
  EXPECT_EQ(st.particles.fz[0], 0.0);
  EXPECT_EQ(st.force(0)[0], 0.0);
  EXPECT_DOUBLE_EQ(st.force(0)[2], -9.81 * m);
}

TEST(TimeStep, AboveThreeTenthsOfTheCriticalStepIsRefusedUnlessForced) {
  DemSettings s = open_box(1.0, 1e-5);  // Rayleigh step of a 1 mm glass sphere ≈ 1.3 µs
  s.materials = {glass()};
  Particles p;
  p.add(0, 0.001, s.materials[0], 0, {0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  try {
    DemSystem sys(s, p);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("critical time step"), std::string::npos) << e.what();
  }
  s.allow_large_dt = true;
  EXPECT_NO_THROW(DemSystem(s, p));
}

TEST(Errors, NameTheParticle) {
  DemSettings s = open_box(1.0, 1e-7);
  s.materials = {glass()};
  Particles p;
  p.add(0, 0.01, s.materials[0], 0, {0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  p.add(7, 0.01, s.materials[0], 0, {0, 0, 2.0}, {0, 0, 0}, {0, 0, 0});  // outside
  try {
    DemSystem sys(s, p);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("particle 7"), std::string::npos) << e.what();
  }
  // A particle deep in a wall, or behind one (a normal pointing away from the particles), is
  // refused at the start naming both: left to run it is launched, or leaves with no hint.
  s.walls = {Wall{{0, 0, -0.5}, {0, 0, 1}, -1, "floor"}};
  for (const auto& [z, words] : {std::pair{-0.5 + 0.004, "particle 7 overlaps floor by 0.006 m, 60 % of its radius"},
                                  std::pair{-0.6, "particle 7: its centre (0, 0, -0.6) is 0.1 m behind floor"}}) {
    Particles w;
    w.add(7, 0.01, s.materials[0], 0, {0, 0, z}, {0, 0, 0}, {0, 0, 0});
    try {
      DemSystem sys(s, w);
      ADD_FAILURE() << "no error for " << words;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  }
  Particles touching;  // 1 % of the radius in the floor: a pile restarted, a lattice laid on it
  touching.add(7, 0.01, s.materials[0], 0, {0, 0, -0.5 + 0.0099}, {0, 0, 0}, {0, 0, 0});
  EXPECT_NO_THROW(DemSystem(s, touching));
  s.walls.clear();
  // A particle that leaves the domain during the run.
  Particles q;
  q.add(3, 0.01, s.materials[0], 0, {0, 0, 0.999}, {0, 0, 100}, {0, 0, 0});
  DemSystem sys(s, q);
  try {
    for (int i = 0; i < 1000; ++i) sys.step();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("particle 3 left the domain"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace cascade

namespace cascade {
namespace {

TEST(ObliqueImpact, GrossSlidingMatchesTheRigidBodyImpulseLimit) {
  // A sphere hits a rigid plane with tangential speed vt far above (7/2) μ (1 + e) vn: it slides
  // during the whole contact, so the tangential impulse is μ times the normal impulse
  // (1 + e) m vn. Then vt' = vt − μ (1 + e) vn and ω' = 5 μ (1 + e) vn / (2 R)
  // (docs/dem.md derives both and the threshold).
  for (ContactLaw law : {ContactLaw::kHertzMindlin, ContactLaw::kLinear}) {
    DemSettings s = open_box(1.0, 2e-7);
    Material m = aluminium();
    m.friction = 0.3;
    m.restitution = 0.8;
    s.materials = {m};
    s.law = law;
    s.linear.normal = 1e7;
    s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
    const double vn = 0.2, vt = 5.0 * 3.5 * 0.3 * 1.8 * vn, r = 0.1;
    Particles p;
    p.add(0, r, m, 0, {0, 0, r + 1e-7}, {vt, 0, -vn}, {0, 0, 0});
    DemSystem sys(s, p);
    (void)run_impact(sys, 100000, true);
    const Particles& q = sys.particles();
    SCOPED_TRACE(contact_law_name(law));
    EXPECT_NEAR(q.vz[0] / vn, 0.8, 0.01 * 0.8);
    const double impulse = 0.3 * (1.0 + 0.8) * vn;
    EXPECT_NEAR(q.vx[0], vt - impulse, 0.01 * impulse);
    EXPECT_NEAR(q.wy[0], 5.0 * impulse / (2.0 * r), 0.01 * 5.0 * impulse / (2.0 * r));
  }
}

TEST(Energy, ElasticFrictionlessSpheresInABoxKeepTheirEnergy) {
  // e = 1, μ = 0, no gravity: kinetic + elastic energy is conserved; velocity Verlet keeps it
  // to a small error that does not grow (asserted: 0.5 % over about 100 collisions each).
  DemSettings s = open_box(0.05, 2e-6);
  Material m = glass();
  m.youngs_modulus = 5e7;
  s.materials = {m};
  s.walls = {Wall{{-0.05, 0, 0}, {1, 0, 0}, -1, "x-"}, Wall{{0.05, 0, 0}, {-1, 0, 0}, -1, "x+"},
             Wall{{0, -0.05, 0}, {0, 1, 0}, -1, "y-"}, Wall{{0, 0.05, 0}, {0, -1, 0}, -1, "y+"},
             Wall{{0, 0, -0.05}, {0, 0, 1}, -1, "z-"}, Wall{{0, 0, 0.05}, {0, 0, -1}, -1, "z+"}};
  Particles p;
  Random rng(3);
  std::uint32_t id = 0;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 5; ++k)
        p.add(id++, 0.005, m, 0, {-0.04 + 0.02 * i, -0.04 + 0.02 * j, -0.04 + 0.02 * k},
              {rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)}, {0, 0, 0});
  DemSystem sys(s, p);
  auto energy = [&] {
    const DemStats st = sys.stats();
    return st.kinetic + st.rotational + st.elastic;
  };
  const double e0 = energy();
  double worst = 0.0;
  std::size_t contacts_seen = 0;
  for (int step = 0; step < 50000; ++step) {
    sys.step();
    if (step % 100 == 0) {
      worst = std::max(worst, std::fabs(energy() - e0) / e0);
      contacts_seen += sys.stats().contacts;
    }
  }
  EXPECT_GT(contacts_seen, 100u) << "the spheres should collide";
  EXPECT_LT(worst, 0.005);
}

}  // namespace
}  // namespace cascade

namespace cascade {
namespace {

TEST(Periodic, SpheresCollideThroughThePeriodicBoundary) {
  // Two equal spheres approach each other across x = 0 ≡ 0.1 of a periodic axis: an elastic
  // head-on impact exchanges their velocities; both stay inside the domain (wrapped).
  DemSettings s;
  s.dt = 2e-7;
  s.domain = Box{{0, -0.05, -0.05}, {0.1, 0.05, 0.05}};
  s.periodic = {true, false, false};
  Material m = glass();
  s.materials = {m};
  Particles p;
  p.add(0, 0.01, m, 0, {0.0102, 0, 0}, {-1.0, 0, 0}, {0, 0, 0});
  p.add(1, 0.01, m, 0, {0.0898, 0, 0}, {0.5, 0, 0}, {0, 0, 0});
  DemSystem sys(s, p);
  bool touched = false;
  for (int i = 0; i < 20000; ++i) {
    sys.step();
    touched = touched || sys.stats().contacts > 0;
  }
  ASSERT_TRUE(touched);
  const Particles& q = sys.particles();
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_GE(q.x[i], 0.0);
    EXPECT_LT(q.x[i], 0.1);
    const double expected = q.id[i] == 0 ? 0.5 : -1.0;  // exchanged
    EXPECT_NEAR(q.vx[i], expected, 1e-3) << "particle " << q.id[i];
  }
}

}  // namespace
}  // namespace cascade

namespace cascade {
namespace {

TEST(ObliqueImpact, StickingLimitOfTheLinearLawReversesTheContactPointVelocity) {
  // No sliding (large μ), no damping (e = 1), k_t = 2/7 k_n: the contact point's tangential
  // motion is an oscillator with the effective mass 2/7 m (translation and rotation of a
  // sphere), so its frequency equals the normal one and after the contact time π sqrt(m/k_n)
  // the tangential velocity of the contact point is exactly reversed (docs/dem.md).
  DemSettings s = open_box(1.0, 2e-7);
  Material m = aluminium();
  m.friction = 10.0;
  m.restitution = 1.0;
  s.materials = {m};
  s.law = ContactLaw::kLinear;
  s.linear.normal = 1e7;
  s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
  const double r = 0.1, vn = 0.2, vt = 0.05;
  Particles p;
  p.add(0, r, m, 0, {0, 0, r + 1e-7}, {vt, 0, -vn}, {0, 0, 0});
  DemSystem sys(s, p);
  (void)run_impact(sys, 100000, true);
  const Particles& q = sys.particles();
  // Contact point (at -r ez) velocity: v + ω × (-r ez) → x component vx - r ωy.
  const double v_cp = q.vx[0] - r * q.wy[0];
  EXPECT_NEAR(v_cp, -vt, 0.01 * vt);
  // Angular momentum about the contact point is conserved: m r vx + I ωy (I = 2/5 m r²).
  EXPECT_NEAR(r * q.vx[0] + 0.4 * r * r * q.wy[0], r * vt, 0.01 * r * vt);
}

}  // namespace
}  // namespace cascade

namespace cascade {
namespace {

TEST(NeighbourList, RebuildingEveryStepGivesTheSameContactsAndMotion) {
  // The Verlet list (skin, rebuilt on half-skin moves) against grid and list rebuilt every
  // step without skin: the same contacts every step, positions equal to rounding.
  auto make = [](bool every_step) {
    DemSettings s = open_box(0.05, 1e-6);
    s.gravity = {0, 0, -9.81};
    s.walls = {Wall{{0, 0, -0.05}, {0, 0, 1}, -1, "floor"}};
    s.rebuild_every_step = every_step;
    s.materials = {glass()};
    Particles p;
    Random rng(8);
    std::uint32_t id = 0;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j)
        for (int k = 0; k < 4; ++k)
          p.add(id++, 0.003, s.materials[0], 0, {-0.02 + 0.0061 * i, -0.02 + 0.0061 * j, -0.047 + 0.0061 * k},
                {rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), 0}, {0, 0, 0});
    return DemSystem(s, p);
  };
  DemSystem verlet = make(false), every = make(true);
  std::size_t contacts = 0;
  for (int step = 0; step < 2000; ++step) {
    verlet.step();
    every.step();
    ASSERT_EQ(verlet.stats().contacts, every.stats().contacts) << "step " << step;
    contacts += every.stats().contacts;
  }
  EXPECT_GT(contacts, 2000u * 36) << "the bottom layer on the floor, neighbours colliding";
  EXPECT_GT(every.rebuilds(), verlet.rebuilds() * 10);
  // Same ids, possibly different storage order.
  std::vector<double> zv(verlet.particles().size()), ze(zv.size());
  for (std::size_t i = 0; i < zv.size(); ++i) {
    zv[verlet.particles().id[i]] = verlet.particles().z[i];
    ze[every.particles().id[i]] = every.particles().z[i];
  }
  for (std::size_t i = 0; i < zv.size(); ++i) EXPECT_NEAR(zv[i], ze[i], 1e-12) << "particle " << i;
}

}  // namespace
}  // namespace cascade

namespace cascade {
namespace {

// A small box with a floor, and side x side x 4 glass-sized spheres on a lattice a hair tighter
// than touching, with random velocities and spins: a pile that settles, rolls and rebuilds.
DemSettings pile_box(const Material& m) {
  DemSettings s = open_box(0.05, 1e-6);
  s.gravity = {0, 0, -9.81};
  s.walls = {Wall{{0, 0, -0.05}, {0, 0, 1}, -1, "floor"}};
  s.materials = {m};
  return s;
}

Particles tumbling_pile(const Material& m, int side, std::uint64_t seed) {
  Particles p;
  Random rng(seed);
  std::uint32_t id = 0;
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j)
      for (int k = 0; k < 4; ++k)
        p.add(id++, 0.003, m, 0, {-0.02 + 0.005995 * i, -0.02 + 0.005995 * j, -0.047 + 0.005995 * k},
              {rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0)},
              {rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5)});
  return p;
}

// An nx × ny × nz block of 3 mm spheres at rest, each overlapping its six neighbours by 10 µm,
// its lowest corner sphere at (corner, corner, corner).
Particles pressed_block(const Material& m, int nx, int ny, int nz, double corner) {
  Particles p;
  std::uint32_t id = 0;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k)
        p.add(id++, 0.003, m, 0, {corner + 0.00599 * i, corner + 0.00599 * j, corner + 0.00599 * k}, {0, 0, 0}, {0, 0, 0});
  return p;
}

TEST(ShareStore, GrowsForAPeakOfContactsGivesItBackAndChangesNoResult) {
  // A block of pressed spheres (every neighbour overlapping) bursts apart: the spatial
  // strategy's share store grows in the first step (the pass stops, the store grows, the pass
  // resumes) and is given back at a rebuild once the contacts are gone. The pairs strategy uses
  // no store: both must end in the same state, bit for bit.
  Material m = glass();
  m.friction = 0.3, m.rolling_friction = 0.02;
  auto pressed = [&] { return pressed_block(m, 6, 6, 6, -0.015); };
  DemSettings s = open_box(0.2, 2e-7);
  s.materials = {m};
  auto run = [&](ForceStrategy strategy, int threads, std::size_t* peak_bytes, std::size_t* end_bytes) {
    set_thread_count(threads);
    s.strategy = strategy;
    DemSystem sys(s, pressed());
    sys.step();
    EXPECT_GT(sys.stats().contacts, 400u);
    if (peak_bytes) *peak_bytes = sys.memory_bytes();
    sys.advance(20000);
    EXPECT_EQ(sys.stats().contacts, 0u) << "the block should have burst apart";
    EXPECT_GT(sys.rebuilds(), 2u);
    if (end_bytes) *end_bytes = sys.memory_bytes();
    return sys.state();
  };
  const int before = thread_count();
  std::size_t peak = 0, end = 0;
  const DemSystem::State a = run(ForceStrategy::kSpatial, 2, &peak, &end);
  const DemSystem::State b = run(ForceStrategy::kPairs, 1, nullptr, nullptr);
  set_thread_count(before);
  constexpr std::size_t kShareBytes = 6 * sizeof(double);  // one partner's share
  EXPECT_LT(end + 400 * kShareBytes, peak) << "the store of the first step's 540 shares was not given back";
  for (auto array : kParticleArrays)
    for (std::size_t i = 0; i < a.particles.size(); ++i) ASSERT_EQ((a.particles.*array)[i], (b.particles.*array)[i]) << i;
}

TEST(ShareStore, WorkersSplittingTheRowsFromBothEndsGiveTheSameBitsAsOneThread) {
  // A pressed slab of 1,568 spheres in a walled box, large enough for several workers: the
  // kick and force passes' workers take tiles of rows from both ends of their segment
  // (core/meeting_tiles.hpp; on 3 threads, one pair and one worker alone), the share store
  // fills in the first step while tiles are in hand and both passes resume. On 1, 2 and 3
  // threads the state must be that of the pairs strategy on one, bit for bit.
  Material m = glass();
  m.friction = 0.3, m.rolling_friction = 0.02;
  auto pressed = [&] { return pressed_block(m, 14, 14, 8, -0.04); };
  DemSettings s = open_box(0.05, 2e-7);
  s.materials = {m};
  s.walls = {Wall{{0, 0, -0.04299}, {0, 0, 1}, -1, "floor"}, Wall{{-0.04299, 0, 0}, {1, 0, 0}, -1, "side"}};  // pressed too
  s.gravity = {0, 0, -9.81};
  auto run = [&](ForceStrategy strategy, int threads) {
    set_thread_count(threads);
    s.strategy = strategy;
    DemSystem sys(s, pressed());
    sys.step();
    EXPECT_GT(sys.stats().contacts, 3000u);
    sys.advance(1500);
    return sys.state();
  };
  const int before = thread_count();
  const DemSystem::State reference = run(ForceStrategy::kPairs, 1);
  for (int threads : {1, 2, 3}) {
    const DemSystem::State a = run(ForceStrategy::kSpatial, threads);
    for (auto array : kParticleArrays)
      for (std::size_t i = 0; i < a.particles.size(); ++i)
        ASSERT_EQ((a.particles.*array)[i], (reference.particles.*array)[i]) << threads << " threads, slot " << i;
  }
  set_thread_count(before);
}

TEST(ForceStrategy, PairsAndSpatialGiveTheSameStateBitForBitOnAnyThreadCount) {
  // A sheared, rotating pile with friction and rolling friction (every term of the contact law,
  // springs carried across rebuilds): the pair strategy's per-entry results summed in list
  // order must equal the owner-computes sums exactly. The spatial strategy runs the batched
  // (SIMD) law, the pairs strategy the scalar one: for both laws, the same bits.
  ContactLaw law = ContactLaw::kHertzMindlin;
  auto run = [&law](ForceStrategy strategy, int threads) {
    set_thread_count(threads);
    Material m = glass();
    m.friction = 0.4, m.rolling_friction = 0.05;
    DemSettings s = pile_box(m);
    s.law = law;
    s.strategy = strategy;
    DemSystem sys(s, tumbling_pile(m, 6, 12));
    std::size_t most = 0;
    for (int step = 0; step < 6000; ++step) {
      sys.step();
      most = std::max(most, sys.stats().contacts);
    }
    EXPECT_GT(most, 60u);
    EXPECT_GT(sys.rebuilds(), 1u);
    return sys.state().particles;
  };
  const int before = thread_count();
  for (ContactLaw each : {ContactLaw::kHertzMindlin, ContactLaw::kLinear}) {
    law = each;
    const Particles a = run(ForceStrategy::kSpatial, 2), b = run(ForceStrategy::kPairs, 2),
                    c = run(ForceStrategy::kPairs, 1);
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(a.x[i], b.x[i]) << contact_law_name(law) << " " << i;
      ASSERT_EQ(a.vz[i], b.vz[i]) << i;
      ASSERT_EQ(a.wx[i], b.wx[i]) << i;
      ASSERT_EQ(a.tz[i], b.tz[i]) << i;
      ASSERT_EQ(b.x[i], c.x[i]) << i;
      ASSERT_EQ(b.wy[i], c.wy[i]) << i;
    }
  }
  set_thread_count(before);
}

}  // namespace
}  // namespace cascade

namespace cascade {
namespace {

TEST(Advance, GivesTheStateOfSteppingOneByOneBitForBit) {
  // advance() fuses one step's second half kick with the next step's first: the same
  // arithmetic, so every array and every spring must come out equal, whatever the chunks.
  Material m = glass();
  m.rolling_friction = 0.05, m.friction = 0.4, m.restitution = 0.6;
  const DemSettings s = pile_box(m);
  const Particles p = tumbling_pile(m, 5, 5);
  DemSystem one(s, p), fused(s, p), open(s, p);
  std::size_t most = 0;
  for (int step = 0; step < 3000; ++step) {
    one.step();
    most = std::max(most, one.stats().contacts);
  }
  // `open` leaves each call's last half kick for the next (its positions are already the
  // step's), one call closing it by reading the velocities.
  for (std::uint64_t chunk : {1, 2, 7, 490, 1500, 1000}) {
    fused.advance(chunk);
    open.advance(chunk, DemSystem::StepEnd::kOpen);
    ASSERT_TRUE(open.step_open());
    const Particles &f = fused.particles(), &o = open.open_particles();
    ASSERT_EQ(f.size(), o.size());
    for (std::size_t i = 0; i < f.size(); ++i) ASSERT_TRUE(f.x[i] == o.x[i] && f.z[i] == o.z[i] && f.id[i] == o.id[i]);
    if (chunk == 490) {
      ASSERT_EQ(open.particles().vz, fused.particles().vz);  // closed by the reading
      ASSERT_FALSE(open.step_open());
    }
  }
  fused.advance(0);  // nothing
  ASSERT_EQ(fused.step_count(), 3000u);
  EXPECT_GT(most, 40u);
  EXPECT_GT(one.rebuilds(), 1u);
  EXPECT_EQ(one.rebuilds(), fused.rebuilds());
  for (const DemSystem* other : {&fused, &open}) {
    const DemSystem::State a = one.state(), b = other->state();
    ASSERT_EQ(a.particles.size(), b.particles.size());
    for (auto array : kParticleArrays)
      for (std::size_t i = 0; i < a.particles.size(); ++i) ASSERT_EQ((a.particles.*array)[i], (b.particles.*array)[i]) << i;
    EXPECT_EQ(a.nbr, b.nbr);
    EXPECT_EQ(a.xi, b.xi);
    EXPECT_EQ(a.wall_xi, b.wall_xi);
  }
  EXPECT_FALSE(open.step_open());
}

TEST(Advance, AnOpenStepIsClosedWithTheGravityItRanUnder) {
  // Gravity changed between two calls applies from the next step: the open step's last half
  // kick (given by set_gravity before the change) keeps the old one.
  const DemSettings s = pile_box(glass());
  const Particles p = tumbling_pile(glass(), 3, 3);
  DemSystem closed(s, p), open(s, p);
  closed.advance(200);
  open.advance(200, DemSystem::StepEnd::kOpen);
  closed.set_gravity({1.5, 0, -9.0});
  open.set_gravity({1.5, 0, -9.0});
  closed.advance(300);
  open.advance(300, DemSystem::StepEnd::kOpen);
  const DemSystem::State a = closed.state(), b = open.state();
  for (auto array : kParticleArrays) ASSERT_EQ(a.particles.*array, b.particles.*array);
}

TEST(Advance, ReportsABlowUpAtTheStepItHappened) {
  // Two stiff spheres driven into each other with a forced, far too large step: within
  // advance() the blow-up is found in the next step's pass, but reported as its own step.
  DemSettings s = open_box(1.0, 1e-3);
  s.allow_large_dt = true;
  s.max_speed = 100;
  Material steel;
  steel.name = "steel", steel.density = 7800, steel.youngs_modulus = 2e11, steel.poisson_ratio = 0.3;
  steel.restitution = 0.9;
  s.materials = {steel};
  Particles p;
  p.add(0, 0.01, steel, 0, {-0.0105, 0, 0}, {1, 0, 0}, {0, 0, 0});
  p.add(1, 0.01, steel, 0, {0.0105, 0, 0}, {-1, 0, 0}, {0, 0, 0});
  enum How { kStepped, kFused, kOpen };
  auto message = [&](How how) {
    DemSystem sys(s, p);
    try {
      if (how == kFused) {
        sys.advance(100);
      } else if (how == kOpen) {
        for (int i = 0; i < 100; ++i) sys.advance(1, DemSystem::StepEnd::kOpen);
        sys.close_step();
      } else {
        for (int i = 0; i < 100; ++i) sys.step();
      }
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string stepped = message(kStepped);
  EXPECT_NE(stepped.find("blew up"), std::string::npos) << stepped;
  EXPECT_EQ(message(kFused), stepped);
  EXPECT_EQ(message(kOpen), stepped);
}

}  // namespace
}  // namespace cascade
