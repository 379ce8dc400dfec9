// Weakly compressible SPH stepped on the CUDA device (gpu::make_sph_backend(),
// src/gpu/cuda/device_sph.cu) against the CPU's step: the dam breaks of the gpu-host tests
// (test_sph_bodies.cpp), 600 steps in calls of several lengths, the sort and both lists rebuilt on
// the device. The fluid's sums use only + − × ÷ √ and rounding to an integer, which the device
// does as the host (--fmad=false); the walls' densities take CUDA's pow, whose last bit may differ
// from the host's, and the flow carries such a difference on: 1e-9 relative is asked (the
// gpu-host test holds the bodies to the CPU's bits). Built only with CASCADE_CUDA (ctest label
// gpu); skipped without a device.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <span>
#include <string>

#include "cascade/gpu/gpu_backend.hpp"
#include "cascade/models/sph_backend.hpp"
#include "water_scenes.hpp"

namespace cascade::models {
namespace {

void expect_close(std::span<const double> a, std::span<const double> b, double scale, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]) / scale);
  EXPECT_LE(worst, 1e-9) << what << ": largest difference over the field's scale";
}

TEST(DeviceSph, ADamBreakStepsToTheCpusResult) {
  if (std::string why; gpu::usable_devices(why) == 0) GTEST_SKIP() << why;
  for (bool periodic : {false, true}) {
    SCOPED_TRACE(periodic ? "periodic" : "walled");
    SphSystem cpu = test::sph_dam_break(periodic);
    SphSystem dev = cpu;
    dev.set_step_backend(gpu::make_sph_backend());
    for (std::uint64_t chunk : {1u, 99u, 200u, 300u}) cpu.advance(chunk), dev.advance(chunk);
    EXPECT_EQ(dev.rebuilds(), cpu.rebuilds());
    const ParticleSet& a = cpu.particles();
    const ParticleSet& b = dev.particles();
    ASSERT_EQ(a.id, b.id);  // the same sorts: no particle moved differently across a cell edge
    expect_close(a.x, b.x, 0.3, "x"), expect_close(a.z, b.z, 0.3, "z");
    expect_close(a.vx, b.vx, 1.0, "vx"), expect_close(a.vz, b.vz, 1.0, "vz");
    expect_close(cpu.density(), dev.density(), 1000.0, "density");
    expect_close(cpu.boundary_pressure(), dev.boundary_pressure(), 1000.0, "wall pressure");
  }
}

}  // namespace
}  // namespace cascade::models
