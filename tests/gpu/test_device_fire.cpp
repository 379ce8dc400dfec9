// Fire particles stepped on the CUDA device (gpu::make_fire_backend(), src/gpu/cuda/device_fire.cu)
// against the CPU's step: a campfire with a puff, wind and curl noise, 250 steps in calls of
// several lengths, deaths compacted and sorts into grid order on the device, births from the host.
// The curl noise takes CUDA's cos, whose last bit may differ from the host's; the particles do not
// interact, so a difference stays that small: the same particles in the same order, positions and
// temperatures within 1e-10 relative. Built only with CASCADE_CUDA (ctest label gpu); skipped
// without a device.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <span>
#include <string>

#include "cascade/gpu/gpu_backend.hpp"
#include "cascade/models/fire.hpp"

namespace cascade::models {
namespace {

double largest_difference(std::span<const double> a, std::span<const double> b, double scale) {
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]) / scale);
  return worst;
}

TEST(DeviceFire, ACampfireStepsToTheCpusResult) {
  if (std::string why; gpu::usable_devices(why) == 0) GTEST_SKIP() << why;
  FireSettings s;
  s.dt = 0.01;
  s.wind = {0.4, 0.1, 0};
  s.turbulence = 0.3, s.turbulence_scale = 0.2;
  s.domain.box = {{-0.6, -1, 0}, {0.6, 1, 1.2}};
  Emitter fire;
  fire.kind = EmitterKind::kDisc;
  fire.position = {0, 0, 0.05}, fire.radius = 0.2, fire.rate = 3000, fire.lifetime = 1.5, fire.temperature = 1200;
  fire.velocity = {0, 0, 0.5}, fire.velocity_spread = 0.2, fire.label = "fire";
  s.emitters = {fire};
  FireSystem cpu(s);
  FireSystem dev = cpu;
  dev.set_step_backend(gpu::make_fire_backend());
  for (std::uint64_t chunk : {1u, 15u, 34u, 200u}) cpu.advance(chunk), dev.advance(chunk);
  const ParticleSet& a = cpu.particles();
  const ParticleSet& b = dev.particles();
  ASSERT_EQ(a.id, b.id);
  EXPECT_GT(a.size(), 2000u);
  EXPECT_LE(largest_difference(a.x, b.x, 1.0), 1e-10);
  EXPECT_LE(largest_difference(a.z, b.z, 1.0), 1e-10);
  EXPECT_LE(largest_difference(a.vz, b.vz, 1.0), 1e-10);
  EXPECT_LE(largest_difference(cpu.temperature(), dev.temperature(), 1000.0), 1e-10);
}

}  // namespace
}  // namespace cascade::models
