// The spring-mass step's bodies (models/spring_mass_bodies.hpp) on the host, through the
// emulated device backend (gpu/host_emulation.hpp: its own copy of every array, the bodies
// through host_launch, backwards): water with a jelly cube falling into it ends in the CPU step's bits
// (its contacts eight particles side by side in SIMD lanes), through the sorts and list rebuilds
// on the backend (the host taking their order and list), uploads and downloads, and a particle
// that blows up stops the run with the CPU's message.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/gpu/host_emulation.hpp"
#include "water_scenes.hpp"
#include "support/error_message.hpp"

namespace cascade::models {
namespace {

void expect_same_bits(const ParticleSet& a, const ParticleSet& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  ASSERT_EQ(a.id, b.id) << what;
  for (const auto member : {&ParticleSet::x, &ParticleSet::y, &ParticleSet::z, &ParticleSet::vx, &ParticleSet::vy,
                            &ParticleSet::vz, &ParticleSet::ax, &ParticleSet::ay, &ParticleSet::az})
    for (std::size_t i = 0; i < a.size(); ++i)
      ASSERT_EQ(std::memcmp(&(a.*member)[i], &(b.*member)[i], sizeof(double)), 0)
          << what << ": particle id " << a.id[i] << " differs: " << (a.*member)[i] << " against " << (b.*member)[i];
}

TEST(SpringMassBodies, AStepBackendEndsJellyInWaterInTheCpuStepsBits) {
  for (bool periodic : {false, true}) {
    SpringMassSystem cpu = test::jelly_in_water(periodic);
    SpringMassSystem dev = cpu;
    auto backend = std::make_shared<gpu::HostSpringMassBackend>();
    dev.set_step_backend(backend);
    const std::uint64_t rebuilds_before = dev.rebuilds();
    for (std::uint64_t chunk : {1u, 9u, 390u, 1u, 599u}) {
      cpu.advance(chunk);
      dev.advance(chunk);
      expect_same_bits(cpu.particles(), dev.particles(),
                       std::string(periodic ? "periodic" : "walled") + " at step " + std::to_string(cpu.step_count()));
    }
    EXPECT_EQ(dev.step_count(), 1000u);
    EXPECT_EQ(dev.time(), cpu.time());
    EXPECT_EQ(dev.rebuilds(), cpu.rebuilds());
    EXPECT_GT(cpu.rebuilds() - rebuilds_before, 3u);
    EXPECT_GT(cpu.stats().contacts, cpu.particles().size() / 2);  // the law did the work
    EXPECT_EQ(backend->force_passes, 1000);
    // One upload a call: the sort and the list were rebuilt on the backend, the host took them.
    EXPECT_EQ(backend->uploads, 5);
    EXPECT_EQ(backend->rebuilds, static_cast<int>(dev.rebuilds() - rebuilds_before));
    dev.set_step_backend(nullptr);  // back on the CPU's loops: the same run goes on
    cpu.advance(50), dev.advance(50);
    expect_same_bits(cpu.particles(), dev.particles(), "after the backend");
  }
}

TEST(SpringMassBodies, ABackendRunStopsWithTheCpusMessage) {
  SpringMassSystem cpu = test::jelly_in_water(false);
  SpringMassSettings s = cpu.settings();
  s.domain.max_speed = 1.2;  // the jelly falls faster than this soon
  SpringMassSystem slow(s, cpu.particles(), {});
  SpringMassSystem dev = slow;
  dev.set_step_backend(std::make_shared<gpu::HostSpringMassBackend>());
  const std::string a = test::error_message([&] { slow.advance(3000); });
  const std::string b = test::error_message([&] { dev.advance(3000); });
  EXPECT_NE(a.find("blew up"), std::string::npos) << "[" << a << "]";
  EXPECT_EQ(b, a);
  expect_same_bits(slow.particles(), dev.particles(), "at the error");
}

}  // namespace
}  // namespace cascade::models
