// The energy ledger (DemSettings::energy_ledger, DemStats::dissipated, World::wall_work): what
// the contacts dissipate, checked against the energy the particles lose — a head-on impact
// (Hertz's damping takes (1 − e²) of the relative kinetic energy), oblique impacts with
// friction and spin on a plane, a pile settling with friction and rolling friction — and
// against the work a stirring paddle does; the same bits on any thread count and after a
// restore.
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

#include "cascade/core/parallel.hpp"
#include "cascade/dem/dem_system.hpp"
#include "cascade/world/world.hpp"
#include "support/paddle_box.hpp"

namespace cascade {
namespace {

Material glass(double restitution, double friction) {
  Material m;
  m.name = "glass";
  m.density = 2500, m.youngs_modulus = 5e7, m.poisson_ratio = 0.25;
  m.restitution = restitution, m.friction = friction;
  return m;
}

double energy(const DemStats& st) { return st.kinetic + st.rotational + st.potential + st.elastic; }

DemSettings box_settings(double half, double dt, const Material& m) {
  DemSettings s;
  s.dt = dt;
  s.domain = Box{{-half, -half, -half}, {half, half, half}};
  s.materials = {m};
  s.energy_ledger = true;
  return s;
}

// Steps until the contacts that began have all ended.
void run_until_apart(DemSystem& sys, int max_steps) {
  bool touched = false;
  for (int k = 0; k < max_steps; ++k) {
    sys.step();
    const std::size_t contacts = sys.stats().contacts;
    if (contacts > 0) touched = true;
    if (touched && contacts == 0) return;
  }
  FAIL() << "the impact did not end";
}

TEST(EnergyLedger, AHeadOnImpactDissipatesWhatRestitutionTakes) {
  for (const ContactLaw law : {ContactLaw::kHertzMindlin, ContactLaw::kLinear}) {
    const double e = 0.5, r = 0.005, v = 0.5;
    DemSettings s = box_settings(0.1, 2e-7, glass(e, 0.0));
    s.law = law;
    Particles p;
    p.add(0, r, s.materials[0], 0, {-r - 1e-7, 0, 0}, {v, 0, 0}, {0, 0, 0});
    p.add(1, r, s.materials[0], 0, {r + 1e-7, 0, 0}, {-v, 0, 0}, {0, 0, 0});
    DemSystem sys(s, p);
    const double before = energy(sys.stats());
    run_until_apart(sys, 200000);
    const DemStats after = sys.stats();
    const double lost = before - energy(after);
    EXPECT_NEAR(after.dissipated, lost, 1e-3 * lost) << "law " << static_cast<int>(law);
    EXPECT_NEAR(after.dissipated, (1 - e * e) * before, 0.005 * before) << "restitution e of the relative speed";
  }
}

TEST(EnergyLedger, ObliqueImpactsWithFrictionAndSpinLoseWhatTheLedgerCounts) {
  // Sliding throughout (tan 60° > 3.5 μ), sticking at the end (steep, spinning against), for
  // both laws: the translational and rotational energy lost is the dissipated energy.
  struct Case {
    ContactLaw law;
    Vec3 velocity, spin;
  };
  const double r = 0.005;
  for (const Case& c : {Case{ContactLaw::kHertzMindlin, {0.866, 0, -0.5}, {0, 0, 0}},
                        Case{ContactLaw::kHertzMindlin, {0.1, 0, -0.5}, {0, 40, 0}},
                        Case{ContactLaw::kLinear, {0.866, 0, -0.5}, {0, 0, 0}},
                        Case{ContactLaw::kLinear, {0.1, 0, -0.5}, {0, 40, 0}}}) {
    DemSettings s = box_settings(0.1, 2e-7, glass(0.6, 0.3));
    s.law = c.law;
    s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
    Particles p;
    p.add(0, r, s.materials[0], 0, {0, 0, r + 1e-7}, c.velocity, c.spin);
    DemSystem sys(s, p);
    const double before = energy(sys.stats());
    run_until_apart(sys, 200000);
    const DemStats after = sys.stats();
    const double lost = before - energy(after);
    EXPECT_GT(lost, 0.2 * before);
    EXPECT_NEAR(after.dissipated, lost, 2e-3 * lost)
        << "law " << static_cast<int>(c.law) << ", vx " << c.velocity[0] << ", spin " << c.spin[1];
  }
}

// 64 spheres dropped into a box of five plane walls settle: every joule they lose is in the
// ledger; the ledger has the same bits on one and two threads, and (summed in another order)
// agrees with the pairs strategy's.
TEST(EnergyLedger, ASettlingPileLosesWhatItsContactsDissipate) {
  const double r = 0.002, half = 0.012;
  Material m = glass(0.5, 0.5);
  m.rolling_friction = 0.05;
  DemSettings s = box_settings(0.04, 1e-5, m);
  s.domain = Box{{-half, -half, 0}, {half, half, 0.06}};
  s.gravity = {0, 0, -9.81};
  s.walls = {Wall{{-half, 0, 0}, {1, 0, 0}, -1, "x-"}, Wall{{half, 0, 0}, {-1, 0, 0}, -1, "x+"},
             Wall{{0, -half, 0}, {0, 1, 0}, -1, "y-"}, Wall{{0, half, 0}, {0, -1, 0}, -1, "y+"},
             Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(-4e-4, 4e-4);
  Particles p;
  std::uint32_t id = 0;
  for (int k = 0; k < 4; ++k)
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        p.add(id++, r, m, 0, {-0.0075 + 0.005 * i + jitter(rng), -0.0075 + 0.005 * j + jitter(rng), 0.003 + 0.0055 * k},
              {jitter(rng) * 500, jitter(rng) * 500, 0}, {0, 0, 0});
  auto settle = [&](int threads, ForceStrategy strategy) {
    set_thread_count(threads);
    DemSettings t = s;
    t.strategy = strategy;
    DemSystem sys(t, p);
    const double before = energy(sys.stats());
    sys.advance(25000);  // 0.25 s: fallen and at rest
    const DemStats after = sys.stats();
    return std::array<double, 3>{before - energy(after), after.dissipated, after.kinetic + after.rotational};
  };
  const auto one = settle(1, ForceStrategy::kSpatial);
  const auto two = settle(2, ForceStrategy::kSpatial);
  const auto pairs = settle(2, ForceStrategy::kPairs);
  set_thread_count(0);
  EXPECT_LT(one[2], 1e-3 * one[0]) << "the pile must have come to rest for the test to test anything";
  EXPECT_NEAR(one[1], one[0], 0.01 * one[0]);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(one[1]), std::bit_cast<std::uint64_t>(two[1]));
  EXPECT_NEAR(pairs[1], one[1], 1e-9 * one[1]);
}

// The paddle of WallMotion.ThePaddlesWorkIsTheChangeOfTheBeadsEnergy, now in damped beads with
// friction: its work is their energy's change plus what their contacts dissipated; the world's
// ledger continues bit for bit from a restored state.
TEST(EnergyLedger, APaddlesWorkIsTheChangeOfEnergyPlusTheDissipation) {
  const double dt = 2e-5;
  WorldDef def = testing::paddle_in_a_box(glass(0.5, 0.4), 0.00401, 0.0081, true);
  const WorldDef copy = def;
  World world(std::move(def));
  const double start = energy(world.stats());
  double trapezoid = 0, before = world.bodies().power(0);
  World::State half_way;
  for (int k = 0; k < 12000; ++k) {  // 0.24 s: about a third of a turn
    world.step();
    const double after = world.bodies().power(0);
    trapezoid += 0.5 * (before + after) * dt;
    before = after;
    if (k == 5999) half_way = world.state();
  }
  const DemStats end = world.stats();
  const double work = world.wall_work(0);
  EXPECT_EQ(work, trapezoid) << "the ledger's work is the power summed by the trapezoid rule";
  EXPECT_GT(end.dissipated, 0.3 * work) << "the beads must have dissipated for the test to test anything";
  EXPECT_NEAR(energy(end) - start + end.dissipated, work, 0.01 * work);

  World resumed(copy);
  resumed.restore(std::move(half_way));
  for (int k = 0; k < 6000; ++k) resumed.step();
  EXPECT_EQ(std::bit_cast<std::uint64_t>(resumed.stats().dissipated), std::bit_cast<std::uint64_t>(end.dissipated));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(resumed.wall_work(0)), std::bit_cast<std::uint64_t>(work));
}

// A sphere dropped on a conveyor belt (a mesh wall whose surface moves at U, its triangles
// still): it slides until it rolls at 2U/7; the belt's work (its surface velocity's Σ F·u) is
// the sphere's energy gained plus what the sliding dissipated — half and half.
TEST(EnergyLedger, ABeltsWorkIsTheEnergyGainedPlusTheSliding) {
  const double r = 0.01, U = 0.5, dt = 2e-5;
  Material rubber = glass(0.3, 0.4);
  rubber.density = 1200, rubber.youngs_modulus = 1e7, rubber.poisson_ratio = 0.4;
  WorldDef def;
  def.spheres.dt = dt;
  def.spheres.gravity = {0, 0, -9.81};
  def.spheres.materials = {rubber};
  def.spheres.domain = {{-1, -1, -0.1}, {1, 1, 1}};
  def.spheres.energy_ledger = true;
  def.particles.add(0, r, rubber, 0, {0, 0, r - 5e-7}, {0, 0, 0}, {0, 0, 0});
  def.bodies.dt = dt;
  def.bodies.gravity = def.spheres.gravity;
  def.bodies.materials = def.spheres.materials;
  def.bodies.domain = def.spheres.domain;
  WallMotion belt;
  belt.surface_velocity = {U, 0, 0};
  def.bodies.wall_motions = {{1, belt}};
  const geometry::TriangleMesh plate{{{-0.5, -0.5, 0}, {0.5, -0.5, 0}, {0.5, 0.5, 0}, {-0.5, 0.5, 0}}, {{0, 1, 2}, {0, 2, 3}}};
  def.shapes = {MeshShape::boundary("belt", plate, 0)};
  def.rigid_bodies.add(1, def.shapes[0], 0, &def.bodies.materials[0], 0, {0, 0, 0}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  World world(std::move(def));
  const double start = energy(world.stats());
  for (int k = 0; k < 5000; ++k) world.step();  // 0.1 s: rolling after about 36 ms
  const DemStats end = world.stats();
  const double work = world.wall_work(0), gained = energy(end) - start;
  EXPECT_NEAR(world.spheres().particles().vx[0], 2.0 * U / 7.0, 0.01 * U) << "rolling";
  EXPECT_NEAR(gained, 0.5 * work, 0.02 * work) << "a sliding start spends as much as it gives";
  EXPECT_NEAR(gained + end.dissipated, work, 0.01 * work);
}

TEST(EnergyLedger, OffItCountsNothing) {
  DemSettings s = box_settings(0.1, 2e-7, glass(0.5, 0.3));
  s.energy_ledger = false;
  Particles p;
  p.add(0, 0.005, s.materials[0], 0, {-0.005 - 1e-7, 0, 0}, {0.5, 0, 0}, {0, 0, 0});
  p.add(1, 0.005, s.materials[0], 0, {0.005 + 1e-7, 0, 0}, {-0.5, 0, 0}, {0, 0, 0});
  DemSystem sys(s, p);
  run_until_apart(sys, 200000);
  EXPECT_EQ(sys.stats().dissipated, 0.0);
}

}  // namespace
}  // namespace cascade
