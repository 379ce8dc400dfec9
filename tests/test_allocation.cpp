// The hot paths allocate nothing once their buffers have grown: rebuilding the grid and
// enumerating pairs, and DEM steps (neighbour-list rebuilds included). Global operator new is
// replaced to count allocations while a flag is set.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include "cascade/core/parallel.hpp"
#include "cascade/dem/dem_system.hpp"
#include "cascade/dem/mesh_system.hpp"
#include "cascade/world/world.hpp"
#include "cascade/geometry/shapes.hpp"
#include "cascade/grid/uniform_grid.hpp"
#include "cascade/models/fire.hpp"
#include "cascade/models/sph.hpp"
#include "cascade/models/spring_mass.hpp"
#include "cascade/models/vortex.hpp"
#include "point_sets.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};

void* counted_alloc(std::size_t size, std::size_t align) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  void* p = align > alignof(std::max_align_t)
                ? std::aligned_alloc(align, (size + align - 1) / align * align)
                : std::malloc(size == 0 ? 1 : size);
  if (!p) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(std::size_t size) { return counted_alloc(size, 0); }
void* operator new[](std::size_t size) { return counted_alloc(size, 0); }
void* operator new(std::size_t size, std::align_val_t a) { return counted_alloc(size, std::size_t(a)); }
void* operator new[](std::size_t size, std::align_val_t a) { return counted_alloc(size, std::size_t(a)); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace cascade {
namespace {

TEST(GridAllocation, RebuildAndEnumerationAllocateNothingAfterWarmUp) {
  set_thread_count(2);
  auto p = bench::uniform_points(20000, 1.0, bench::kBenchDensity, 5);
  GridSpec spec;
  spec.cell_size = 1.0;
  UniformGrid grid;
  grid.build(p.x, p.y, p.z, spec);  // warm-up: buffers reach capacity
  std::uint64_t pairs[2] = {0, 0};
  grid.for_each_pair_parallel(1.0, [&](int w, const PairGeometry&) { ++pairs[w]; });

  g_allocations = 0;
  g_counting = true;
  for (int step = 0; step < 5; ++step) {
    // Particles move a little, as between time steps.
    for (std::size_t i = 0; i < p.size(); ++i) p.x[i] += 1e-3 * double(step % 3) - 1e-3;
    grid.build(p.x, p.y, p.z, spec);
    grid.for_each_pair_parallel(1.0, [&](int w, const PairGeometry&) { ++pairs[w]; });
    grid.for_each_neighbor(1.0, [&](int w, const PairGeometry&) { ++pairs[w]; });
    grid.for_each_pair(1.0, [&](const PairGeometry&) { ++pairs[0]; });
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_GT(pairs[0] + pairs[1], 0u);
}

TEST(DemAllocation, StepsAndRebuildsAllocateNothingAfterWarmUp) {
  // A touching lattice drifting through a periodic box: the neighbour list is rebuilt every
  // ~30 steps while the contacts stay the same, a steady state for every buffer.
  set_thread_count(2);
  DemSettings s;
  s.dt = 1e-5;
  const double spacing = 1.99e-3, side = 8 * spacing;
  s.domain = Box{{0, 0, 0}, {side, side, side}};
  s.periodic = {true, true, true};
  Material m;
  m.name = "beads", m.density = 2500, m.youngs_modulus = 5e7, m.poisson_ratio = 0.3;
  m.restitution = 0.5, m.friction = 0.5, m.rolling_friction = 0.01;
  s.materials = {m};
  Particles p;
  std::uint32_t id = 0;
  for (int k = 0; k < 8; ++k)
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i)
        p.add(id++, 1e-3, m, 0, {spacing * (i + 0.5), spacing * (j + 0.5), spacing * (k + 0.5)},
              {0.5, 0.2, 0.1}, {0, 0, 0});
  DemSystem sys(s, p);
  for (int step = 0; step < 600; ++step) sys.step();  // warm-up: buffers reach their sizes
  const auto rebuilds = sys.rebuilds();
  g_allocations = 0;
  g_counting = true;
  for (int step = 0; step < 3000; ++step) sys.step();
  g_counting = false;
  EXPECT_GT(sys.rebuilds(), rebuilds + 50) << "the measured steps should include many rebuilds";
  EXPECT_GT(sys.stats().contacts, 1000u);
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace
TEST(MeshAllocation, StepsWithContactsAllocateNothingAfterWarmUp) {
  // Columns of two cubes resting on a floor (steady contacts with the floor and between the
  // cubes of a column): 40 bodies, so that the multilevel grid is used.
  set_thread_count(2);
  const double h = 0.01, eps = 5e-4;
  std::vector<MeshShape> shapes{MeshShape::particle("cube", geometry::box({h, h, h}), eps)};
  MeshSettings s;
  s.dt = 1e-5;
  s.gravity = {0, 0, -9.81};
  Material m;
  m.name = "wood", m.density = 700, m.youngs_modulus = 1e9, m.poisson_ratio = 0.3, m.restitution = 0.3, m.friction = 0.5;
  s.materials = {m};
  s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
  s.domain = Box{{-1, -1, -0.1}, {1, 1, 1}};
  RigidBodies b;
  for (std::uint32_t i = 0; i < 40; ++i) {
    const double column = i % 20, level = i / 20;
    b.add(i, shapes[0], 0, &m, 0,
          {std::fmod(column, 5.0) * (2 * h + 4 * eps), std::floor(column / 5) * (2 * h + 4 * eps),
           h + eps + level * (2 * h + 2 * eps)},
          {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  }
  MeshSystem sys(s, shapes, b);
  for (int step = 0; step < 2500; ++step) sys.step();
  g_allocations = 0;
  g_counting = true;
  for (int step = 0; step < 300; ++step) sys.step();
  g_counting = false;
  EXPECT_GE(sys.stats().contacts, 100u) << "the floor under each column, and the cubes on each other";
  EXPECT_EQ(g_allocations.load(), 0);
}

namespace {

// The particle models: steps (list rebuilds, births and deaths included) allocate nothing once
// their buffers have grown.
template <class System>
long allocations_in_steps(System& sys, int warm, int steps) {
  for (int k = 0; k < warm; ++k) sys.step();
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < steps; ++k) sys.step();
  g_counting = false;
  return g_allocations.load();
}

TEST(ModelAllocation, ModelStepsAllocateNothingAfterWarmUp) {
  set_thread_count(2);
  {
    models::SphSettings s;
    s.spacing = 0.01;
    s.gravity = {0, 0, -9.81};
    s.domain.box = {{0, 0, 0}, {0.2, 0.1, 0.2}};
    s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}, Wall{{0, 0, 0}, {1, 0, 0}, -1, "left"}, Wall{{0.2, 0, 0}, {-1, 0, 0}, -1, "right"}};
    s.domain.periodic = {false, true, false};
    s.dt = 1e-4;
    models::ParticleSet p;
    for (int k = 0; k < 10; ++k)
      for (int j = 0; j < 10; ++j)
        for (int i = 0; i < 5; ++i)
          p.add(static_cast<std::uint32_t>(p.size()), {0.005 + 0.01 * i, 0.005 + 0.01 * j, 0.005 + 0.01 * k}, {0, 0, 0});
    models::SphSystem sph(s, p);
    EXPECT_EQ(allocations_in_steps(sph, 300, 200), 0) << "SPH";  // after the column has slumped: the lists grow no more
    // The implicit solver's own buffers (advection, d_ii, sweeps) at 4x the step.
    s.solver = models::SphSettings::Solver::kIisph;
    s.dt = 4e-4;
    models::SphSystem iisph(s, p);
    EXPECT_EQ(allocations_in_steps(iisph, 100, 100), 0) << "IISPH";
  }
  {
    models::SpringMassSettings s;
    s.radius = 0.01, s.spring = 8000, s.damping = 0.5, s.dt = 5e-5;
    s.gravity = {0, 0, -9.81};
    s.domain.box = {{0, 0, 0}, {0.3, 0.3, 0.6}};
    s.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
    models::ParticleSet p;
    for (int k = 0; k < 10; ++k)
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i)
          p.add(static_cast<std::uint32_t>(p.size()), {0.1 + 0.021 * i, 0.1 + 0.021 * j, 0.011 + 0.021 * k}, {0, 0, 0});
    models::SpringMassSystem sm(s, p);
    EXPECT_EQ(allocations_in_steps(sm, 1000, 300), 0) << "spring-mass";
  }
  {
    models::FireSettings s;
    s.dt = 5e-3;
    s.gravity = {0, 0, -9.81};
    s.turbulence = 0.3;
    s.domain.box = {{-5, -5, -1}, {5, 5, 20}};
    models::Emitter e;
    e.kind = models::EmitterKind::kDisc;
    e.radius = 0.1, e.rate = 2000, e.lifetime = 0.5, e.temperature = 1500, e.label = "e";
    s.emitters.push_back(e);
    models::FireSystem fire(s);
    EXPECT_EQ(allocations_in_steps(fire, 400, 200), 0) << "fire";  // a steady population
  }
  {
    models::VortexSettings s;
    s.dt = 0.005, s.core = 0.05, s.volume = 4e-4;
    s.domain.box = {{-3, -3, -3}, {3, 3, 3}};
    models::Vortons v;
    for (int k = 0; k < 256; ++k) {
      const double t = 2 * 3.14159265358979 * k / 256;
      v.add(static_cast<std::uint32_t>(k), {std::cos(t), std::sin(t), 0}, {-0.0245 * std::sin(t), 0.0245 * std::cos(t), 0}, 300);
    }
    models::VortexSystem vortex(s, v);
    EXPECT_EQ(allocations_in_steps(vortex, 5, 20), 0) << "vortex";
  }
  set_thread_count(0);
}

TEST(WorldAllocation, StepsWithSphereBodyContactsAllocateNothingAfterWarmUp) {
  // Spheres resting on free cubes resting on a floor: steady sphere–body, body–floor and
  // sphere–sphere contacts through a World's coupled step.
  set_thread_count(2);
  const double h = 0.02, eps = 5e-4, r = 0.004;
  Material m;
  m.name = "wood", m.density = 700, m.youngs_modulus = 1e8, m.poisson_ratio = 0.3, m.restitution = 0.3, m.friction = 0.5;
  WorldDef def;
  def.spheres.dt = def.bodies.dt = 1e-5;
  def.spheres.gravity = def.bodies.gravity = {0, 0, -9.81};
  def.spheres.materials = def.bodies.materials = {m};
  def.spheres.domain = def.bodies.domain = Box{{-1, -1, -0.1}, {1, 1, 1}};
  def.spheres.walls = def.bodies.walls = {Wall{{0, 0, 0}, {0, 0, 1}, -1, "floor"}};
  def.shapes = {MeshShape::particle("cube", geometry::box({h, h, h}), eps)};
  std::uint32_t id = 0;
  for (int c = 0; c < 4; ++c) {
    const double x = (c % 2) * 0.06, y = (c / 2) * 0.06;
    def.rigid_bodies.add(id++, def.shapes[0], 0, &m, 0, {x, y, h + eps}, {1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0});
    for (int k = 0; k < 4; ++k)
      def.particles.add(id++, r, m, 0, {x + (k % 2 - 0.5) * 0.02, y + (k / 2 - 0.5) * 0.02, 2 * h + 2 * eps + r},
                        {0, 0, 0}, {0, 0, 0});
  }
  World world(std::move(def));
  world.advance(3000);
  g_allocations = 0;
  g_counting = true;
  world.advance(300);
  g_counting = false;
  EXPECT_GE(world.coupling().contacts().size(), 16u) << "every sphere on its cube";
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace

}  // namespace cascade
