// Spheres in an SPH fluid, one World (world/world.hpp): momentum exchanged exactly, the same
// bits on any thread count and after a restore, and the scene checks.
#include <gtest/gtest.h>
#include <omp.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/io/dem_output.hpp"
#include "cascade/world/world.hpp"

namespace cascade {
namespace {

constexpr double kDx = 0.01;

Material stone(double density) {
  Material m;
  m.name = "stone";
  m.density = density;
  m.youngs_modulus = 1e7;
  m.poisson_ratio = 0.3;
  m.restitution = 0.5;
  m.friction = 0.3;
  return m;
}

// A box of water 10 spacings on a side (periodic in x and y, floor at z = 0, or periodic on
// every axis without gravity), fluid in [0, depth], the spheres' places left free.
WorldDef tank(std::vector<std::pair<Vec3, double>> spheres, double density, bool closed, double depth = 10 * kDx,
              Vec3 velocity = {0, 0, 0}) {
  WorldDef def;
  const double L = 10 * kDx, top = closed ? 3 * L : L;
  def.spheres.materials = {stone(density)};
  def.spheres.domain = {{0, 0, closed ? -0.05 : 0.0}, {L, L, top}};
  def.spheres.periodic = {true, true, !closed};
  def.spheres.gravity = closed ? Vec3{0, 0, -9.81} : Vec3{0, 0, 0};
  if (closed) def.spheres.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
  def.spheres.allow_large_dt = true;
  for (std::size_t k = 0; k < spheres.size(); ++k)
    def.particles.add(static_cast<std::uint32_t>(k), spheres[k].second, def.spheres.materials[0], 0, spheres[k].first,
                      velocity, {0, 0, 0});
  FluidDef fluid;
  fluid.settings.spacing = kDx;
  fluid.settings.gravity = def.spheres.gravity;
  fluid.settings.domain.box = def.spheres.domain;
  fluid.settings.domain.periodic = def.spheres.periodic;
  fluid.settings.walls = def.spheres.walls;
  fluid.settings.viscosity = 0.1;
  fluid.settings.sound_speed = closed ? 0.0 : 10.0;
  for (int k = 0; (k + 0.5) * kDx < depth; ++k)
    for (int j = 0; j < 10; ++j)
      for (int i = 0; i < 10; ++i) {
        const Vec3 x{(i + 0.5) * kDx, (j + 0.5) * kDx, (k + 0.5) * kDx};
        bool free = true;
        for (const auto& [c, r] : spheres) {
          const Vec3 d{x[0] - c[0], x[1] - c[1], x[2] - c[2]};
          free = free && dot(d, d) >= (r + 0.5 * kDx) * (r + 0.5 * kDx);
        }
        if (free) fluid.particles.add(static_cast<std::uint32_t>(fluid.particles.size()), x, {0, 0, 0});
      }
  // One clock: the fluid's step (a quarter of h/c) rules; the spheres' is far longer.
  {
    models::SphSettings probe = fluid.settings;
    probe.dt = 1e-3, probe.allow_large_dt = true;
    def.spheres.dt = 0.25 * models::SphSystem(probe, fluid.particles).critical_time_step();
  }
  fluid.settings.dt = def.spheres.dt;
  def.bodies.dt = def.spheres.dt;
  def.bodies.gravity = def.spheres.gravity;
  def.bodies.materials = def.spheres.materials;
  def.bodies.domain = def.spheres.domain;
  def.fluid = std::move(fluid);
  return def;
}

Vec3 momentum(const World& w) {
  Vec3 p{0, 0, 0};
  const Particles& s = w.spheres().particles();
  for (std::size_t i = 0; i < s.size(); ++i)
    for (int a = 0; a < 3; ++a) p[a] += (a == 0 ? s.vx[i] : a == 1 ? s.vy[i] : s.vz[i]) / s.inv_mass[i];
  const models::ParticleSet& f = w.fluid()->particles();
  for (std::size_t i = 0; i < f.size(); ++i) {
    p[0] += w.fluid()->mass() * f.vx[i], p[1] += w.fluid()->mass() * f.vy[i], p[2] += w.fluid()->mass() * f.vz[i];
  }
  return p;
}

// A sphere shot through water at rest, all axes periodic, no gravity: it slows down, and the
// momentum it loses is the water's. The two integrators differ (the fluid's symplectic Euler
// gives it force k over step k + 1, velocity Verlet gives the sphere half of force k before and
// half after), so the sum changes by exactly (F_N − F_0) dt / 2 over N steps, F the fluid's
// force on the sphere — to rounding, since each pair's force and reaction are the same terms.
TEST(FluidSpheres, ASphereShotThroughWaterGivesItItsMomentum) {
  World world(tank({{{0.05, 0.05, 0.05}, 2 * kDx}}, 1000, false, 10 * kDx, {0.5, 0.2, 0}));
  const Vec3 before = momentum(world), f0 = world.fluid()->solid_forces()[0];
  const double v0 = world.spheres().particles().vx[0], dt = world.spheres().settings().dt;
  world.advance(200);
  const Vec3 after = momentum(world), fn = world.fluid()->solid_forces()[0];
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(after[a] - before[a], 0.5 * dt * (fn[a] - f0[a]), 1e-12 * std::abs(before[0])) << "axis " << a;
  EXPECT_GT(std::abs(f0[0]) * dt, 1e-4 * before[0]);  // (the check above is not void)
  EXPECT_LT(world.spheres().particles().vx[0], 0.9 * v0);  // drag
  EXPECT_GT(world.spheres().particles().vx[0], 0.0);
}

// Two stones sinking in a tank: the same bits on one and two threads, and a world restored from
// the state at step 60 ends where the one that went through does.
TEST(FluidSpheres, TheSameBitsOnAnyThreadCountAndAfterARestore) {
  const auto def = [] {
    return tank({{{0.03, 0.04, 0.05}, 2 * kDx}, {{0.045, 0.035, 0.1}, 1.5 * kDx}}, 2500, true);
  };
  auto run = [&](int threads, World::State* middle) {
    omp_set_num_threads(threads);
    World w(def());
    w.advance(60);
    if (middle) *middle = w.state();
    w.advance(60);
    return w.state();
  };
  World::State middle;
  const World::State one = run(1, &middle), two = run(2, nullptr);
  omp_set_num_threads(2);
  World resumed(def());
  resumed.restore(middle);
  resumed.advance(60);
  const World::State again = resumed.state();
  for (const World::State* st : {&two, &again}) {
    ASSERT_EQ(st->spheres.particles.size(), one.spheres.particles.size());
    EXPECT_EQ(st->spheres.particles.z, one.spheres.particles.z);
    EXPECT_EQ(st->spheres.particles.vz, one.spheres.particles.vz);
    EXPECT_EQ(st->fluid->particles.x, one.fluid->particles.x);
    EXPECT_EQ(st->fluid->particles.vz, one.fluid->particles.vz);
  }
  // They sank: the water pushed less than their weight.
  EXPECT_LT(one.spheres.particles.z[0] + one.spheres.particles.z[1], 0.15);
}

// Spring-mass particles (a lattice at rest, all axes periodic, no gravity) and a sphere shot
// through them: they are pushed by their own law, the sphere by the opposite forces. The
// momentum exchanged is exact but for the integrators' difference, as for SPH; the same bits on
// one and two threads and after a restore.
WorldDef springs_and_sphere() {
  WorldDef def;
  const double L = 0.1, r = 0.0025;
  def.spheres.materials = {stone(1000)};
  def.spheres.domain = {{0, 0, 0}, {L, L, L}};
  def.spheres.periodic = {true, true, true};
  def.spheres.dt = 2e-5;
  def.particles.add(0, 0.01, def.spheres.materials[0], 0, {0.05, 0.05, 0.05}, {0.5, 0.2, 0.1}, {0, 0, 3});
  SpringMassDef water;
  water.settings.dt = def.spheres.dt;
  water.settings.domain.box = def.spheres.domain;
  water.settings.domain.periodic = def.spheres.periodic;
  water.settings.radius = r;
  water.settings.spring = 50, water.settings.damping = 0.002, water.settings.shear = 0.001;
  for (int k = 0; k < 20; ++k)
    for (int j = 0; j < 20; ++j)
      for (int i = 0; i < 20; ++i) {
        const Vec3 x{(i + 0.5) * 2 * r, (j + 0.5) * 2 * r, (k + 0.5) * 2 * r};
        const Vec3 d{x[0] - 0.05, x[1] - 0.05, x[2] - 0.05};
        if (dot(d, d) >= (0.01 + r) * (0.01 + r)) water.particles.add(std::uint32_t(water.particles.size()), x, {0, 0, 0});
      }
  def.bodies.dt = def.spheres.dt;
  def.bodies.materials = def.spheres.materials;
  def.bodies.domain = def.spheres.domain;
  def.spring_mass = std::move(water);
  return def;
}

TEST(FluidSpheres, SpringMassParticlesMeetASphereExchangingMomentum) {
  auto momentum_of = [](const World& w) {
    Vec3 p{0, 0, 0};
    const Particles& s = w.spheres().particles();
    p[0] += s.vx[0] / s.inv_mass[0], p[1] += s.vy[0] / s.inv_mass[0], p[2] += s.vz[0] / s.inv_mass[0];
    const models::ParticleSet& f = w.spring_mass()->particles();
    const double m = w.spring_mass()->mass();
    for (std::size_t i = 0; i < f.size(); ++i) p[0] += m * f.vx[i], p[1] += m * f.vy[i], p[2] += m * f.vz[i];
    return p;
  };
  omp_set_num_threads(2);
  World world(springs_and_sphere());
  const Vec3 before = momentum_of(world), f0 = world.spring_mass()->solid_forces()[0];
  const double dt = world.spheres().settings().dt, v0 = world.spheres().particles().vx[0];
  world.advance(300);
  const World::State middle = world.state();
  world.advance(300);
  const Vec3 after = momentum_of(world), fn = world.spring_mass()->solid_forces()[0];
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(after[a] - before[a], 0.5 * dt * (fn[a] - f0[a]), 1e-12 * std::abs(before[0])) << "axis " << a;
  EXPECT_LT(world.spheres().particles().vx[0], 0.95 * v0);  // it pushed its way through
  EXPECT_GT(world.stats().contacts, 0u);
  const World::State through = world.state();
  omp_set_num_threads(1);
  World again(springs_and_sphere());
  again.restore(middle);
  again.advance(300);
  omp_set_num_threads(2);
  EXPECT_EQ(again.state().spheres.particles.x, through.spheres.particles.x);
  EXPECT_EQ(again.state().spheres.particles.wz, through.spheres.particles.wz);
  EXPECT_EQ(again.state().fluid->particles.vx, through.fluid->particles.vx);
  // Its checkpoint, read by a world with an SPH fluid: refused by name.
  const auto dir = std::filesystem::temp_directory_path() / ("cascade_fluid_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = write_world_checkpoint(dir.string(), through, world);
  World sph(tank({{{0.05, 0.05, 0.05}, 2 * kDx}}, 1000, false));
  try {
    (void)read_world_checkpoint(path, sph);
    FAIL() << "a spring-mass checkpoint was read into an SPH world";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("holds spring-mass particles, this scene an SPH fluid"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(read_world_checkpoint(path, world).fluid->particles.x, through.fluid->particles.x);
  std::filesystem::remove_all(dir);
}

// Smoke blown against a sphere resting on the floor: no fire particle is ever inside it, many
// lie on its surface, and without the sphere many pass where it was (the check can fail).
TEST(FluidSpheres, FireFlowsRoundASphere) {
  auto world_with = [](bool sphere) {
    WorldDef def;
    def.spheres.materials = {stone(2500)};
    def.spheres.domain = {{-0.5, -0.5, 0}, {1.5, 0.5, 1}};
    def.spheres.gravity = {0, 0, -9.81};
    def.spheres.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
    def.spheres.dt = 1e-3;
    def.particles.add(0, 0.1, def.spheres.materials[0], 0, {0.4, 0, sphere ? 0.1 : 0.9}, {0, 0, 0}, {0, 0, 0});
    models::FireSettings fire;
    fire.dt = def.spheres.dt, fire.gravity = def.spheres.gravity, fire.domain.box = def.spheres.domain;
    fire.wind = {1.0, 0, 0}, fire.drag_time = 0.02;
    models::Emitter e;
    e.kind = models::EmitterKind::kDisc, e.position = {0, 0, 0.1}, e.normal = {1, 0, 0}, e.radius = 0.08;
    e.rate = 5000, e.lifetime = 1, e.temperature = 300, e.label = "[[emitters]] 1";
    fire.emitters = {e};
    def.fire = fire;
    def.bodies.dt = def.spheres.dt, def.bodies.gravity = def.spheres.gravity;
    def.bodies.materials = def.spheres.materials, def.bodies.domain = def.spheres.domain;
    return def;
  };
  auto count = [](const World& w, const Vec3& c, double r) {
    std::size_t inside = 0, surface = 0;
    const models::ParticleSet& f = w.fire()->particles();
    for (std::size_t i = 0; i < f.size(); ++i) {
      const Vec3 d{f.x[i] - c[0], f.y[i] - c[1], f.z[i] - c[2]};
      const double dist = std::sqrt(dot(d, d));
      inside += dist < r * (1 - 1e-12), surface += dist < r + 0.005;
    }
    return std::pair{inside, surface};
  };
  World with(world_with(true)), without(world_with(false));
  for (int s = 0; s < 500; ++s) {
    with.step(), without.step();
    const Particles& p = with.spheres().particles();
    ASSERT_EQ(count(with, {p.x[0], p.y[0], p.z[0]}, 0.1).first, 0u) << "step " << s;
  }
  const Particles& p = with.spheres().particles();
  EXPECT_GT(count(with, {p.x[0], p.y[0], p.z[0]}, 0.1).second, 100u);
  EXPECT_GT(count(without, {p.x[0], p.y[0], p.z[0]}, 0.1).first, 100u);
  EXPECT_EQ(with.spheres().particles().vx[0], 0.0);  // smoke is massless: the sphere feels nothing
}

TEST(FluidSpheres, TheFluidMustShareTheSpheresClockAndResolveThem) {
  WorldDef small = tank({{{0.05, 0.05, 0.05}, 1.2 * kDx}}, 1000, false);
  try {
    World w(std::move(small));
    FAIL() << "a sphere the fluid cannot resolve was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("below 1.5 times the fluid's spacing"), std::string::npos) << e.what();
  }
  WorldDef clock = tank({{{0.05, 0.05, 0.05}, 2 * kDx}}, 1000, false);
  clock.fluid->settings.dt *= 0.5;
  try {
    World w(std::move(clock));
    FAIL() << "a fluid with its own dt was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("one time step"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace cascade
