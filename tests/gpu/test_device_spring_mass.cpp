// Spring-mass water stepped on the CUDA device (gpu::make_spring_mass_backend(),
// src/gpu/cuda/device_spring_mass.cu) against the CPU's step: the scenes of the gpu-host tests
// (test_spring_mass_bodies.cpp), 1,000 steps in calls of several lengths. The law uses only + − ×
// ÷ √ and rounding to an integer, which the device does as the host (--fmad=false): the same
// bits. Built only with CASCADE_CUDA (ctest label gpu); skipped without a device.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "cascade/gpu/gpu_backend.hpp"
#include "cascade/models/spring_mass_backend.hpp"
#include "water_scenes.hpp"

namespace cascade::models {
namespace {

TEST(DeviceSpringMass, JellyInWaterStepsToTheCpusBits) {
  if (std::string why; gpu::usable_devices(why) == 0) GTEST_SKIP() << why;
  for (bool periodic : {false, true}) {
    SCOPED_TRACE(periodic ? "periodic" : "walled");
    SpringMassSystem cpu = test::jelly_in_water(periodic);
    SpringMassSystem dev = cpu;
    dev.set_step_backend(gpu::make_spring_mass_backend());
    for (std::uint64_t chunk : {1u, 99u, 400u, 500u}) cpu.advance(chunk), dev.advance(chunk);
    EXPECT_EQ(dev.rebuilds(), cpu.rebuilds());
    const ParticleSet& a = cpu.particles();
    const ParticleSet& b = dev.particles();
    ASSERT_EQ(a.id, b.id);
    for (const auto member : {&ParticleSet::x, &ParticleSet::y, &ParticleSet::z, &ParticleSet::vx, &ParticleSet::vz,
                              &ParticleSet::az})
      for (std::size_t i = 0; i < a.size(); ++i)
        ASSERT_EQ(std::memcmp(&(a.*member)[i], &(b.*member)[i], sizeof(double)), 0)
            << "id " << a.id[i] << ": " << (a.*member)[i] << " against " << (b.*member)[i];
  }
}

}  // namespace
}  // namespace cascade::models
