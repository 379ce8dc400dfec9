// The weakly compressible SPH step's bodies (models/sph_bodies.hpp) on the host, through the
// emulated device backend (gpu/host_emulation.hpp: its own copy of every array, the bodies
// through host_launch, backwards): a dam break ends in the CPU step's bits (its sums eight
// partners at a time in SIMD lanes), densities, pressures and the walls' pressures included,
// through the sorts and both lists rebuilt on the backend (the host rebuilding the same lists from
// its order), the gravity ramp, uploads and downloads; a particle that leaves stops the run with
// the CPU's message; what the backend does not step is refused.
#include <gtest/gtest.h>

#include <memory>
#include <span>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/gpu/host_emulation.hpp"
#include "support/error_message.hpp"
#include "support/same_bits.hpp"
#include "water_scenes.hpp"

namespace cascade::models {
namespace {

using test::expect_same_bits;

void expect_same_bits(const SphSystem& a, const SphSystem& b, const std::string& what) {
  const ParticleSet& p = a.particles();
  const ParticleSet& q = b.particles();
  ASSERT_EQ(p.id, q.id) << what;
  for (const auto member : {&ParticleSet::x, &ParticleSet::y, &ParticleSet::z, &ParticleSet::vx, &ParticleSet::vy,
                            &ParticleSet::vz, &ParticleSet::ax, &ParticleSet::ay, &ParticleSet::az})
    expect_same_bits(p.*member, q.*member, what + ": a particle array");
  expect_same_bits(a.density(), b.density(), what + ": density");
  expect_same_bits(a.pressure(), b.pressure(), what + ": pressure");
  expect_same_bits(a.boundary_pressure(), b.boundary_pressure(), what + ": wall pressure");
}

TEST(SphBodies, AStepBackendEndsADamBreakInTheCpuStepsBits) {
  for (bool periodic : {false, true}) {
    const std::string scene = periodic ? "periodic" : "walled";
    SphSystem cpu = test::sph_dam_break(periodic);
    SphSystem dev = cpu;
    auto backend = std::make_shared<gpu::HostSphBackend>();
    dev.set_step_backend(backend);
    const std::uint64_t rebuilds_before = dev.rebuilds();
    for (std::uint64_t chunk : {1u, 7u, 142u, 1u, 149u}) {
      cpu.advance(chunk);
      dev.advance(chunk);
      expect_same_bits(cpu, dev, scene + " at step " + std::to_string(cpu.step_count()));
    }
    EXPECT_EQ(dev.step_count(), 300u);
    EXPECT_EQ(dev.time(), cpu.time());
    EXPECT_EQ(dev.rebuilds(), cpu.rebuilds());
    EXPECT_GT(cpu.rebuilds() - rebuilds_before, 3u);
    EXPECT_EQ(backend->force_passes, 300);
    // One upload a call: the sort and the lists were rebuilt on the backend, the host took them.
    EXPECT_EQ(backend->uploads, 5);
    EXPECT_EQ(backend->rebuilds, static_cast<int>(dev.rebuilds() - rebuilds_before));
    // The water moved and pressed on the walls: the sums did the work.
    const SphStats st = cpu.stats();
    EXPECT_GT(st.max_speed, 0.3) << scene;
    double wall_pressure = 0;
    for (double pb : cpu.boundary_pressure()) wall_pressure = std::max(wall_pressure, pb);
    EXPECT_GT(wall_pressure, 500.0) << scene;  // ρ g H = 1,370 Pa at the column's foot
    dev.set_step_backend(nullptr);  // back on the CPU's loops: the same run goes on
    cpu.advance(20), dev.advance(20);
    expect_same_bits(cpu, dev, scene + " after the backend");
  }
}

TEST(SphBodies, ABackendRunStopsWithTheCpusMessage) {
  SphSystem cpu = test::sph_dam_break(false);
  SphSettings s = cpu.settings();
  s.domain.max_speed = 0.35;  // the front runs faster than this soon
  SphSystem slow(s, cpu.particles());
  SphSystem dev = slow;
  dev.set_step_backend(std::make_shared<gpu::HostSphBackend>());
  const std::string a = test::error_message([&] { slow.advance(2000); });
  const std::string b = test::error_message([&] { dev.advance(2000); });
  EXPECT_NE(a.find("particle"), std::string::npos) << "[" << a << "]";
  EXPECT_EQ(b, a);
  expect_same_bits(slow, dev, "at the error");
}

TEST(SphBodies, TheIncompressibleSolverIsRefusedNamingIt) {
  SphSettings s = test::sph_dam_break(false).settings();
  s.solver = SphSettings::Solver::kIisph;
  s.dt = 2e-4;
  SphSystem iisph(s, test::sph_dam_break(false).particles());
  try {
    iisph.set_step_backend(std::make_shared<gpu::HostSphBackend>());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("iisph"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace cascade::models
