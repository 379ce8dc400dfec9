// The sphere DEM stepped on the CUDA device (gpu::make_dem_backend(), src/gpu/cuda/device_dem.cu)
// against the CPU's step: the piles of the gpu-host tests (test_dem_bodies.cpp), 1,000 steps in
// calls of several lengths. Hertz–Mindlin without JKR uses only operations the device rounds as
// the host does (+ − × ÷ √, compiled with --fmad=false): the same bits. The linear law with a
// derived k_n (a pow) and JKR (a cube root) go through CUDA's own pow and cbrt, which may differ
// from the host's in the last bit: within 1e-12 relative after the 1,000 steps (the issue's
// bound). Built only with CASCADE_CUDA (ctest label gpu); skipped without a device.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "cascade/dem/step_backend.hpp"
#include "cascade/gpu/gpu_backend.hpp"
#include "support/dem_pile.hpp"

namespace cascade {
namespace {

using test::PileKind;

TEST(DeviceDem, APileStepsToTheCpusResults) {
  if (std::string why; gpu::usable_devices(why) == 0) GTEST_SKIP() << why;
  for (PileKind kind : {PileKind::kWalled, PileKind::kPeriodic, PileKind::kWet, PileKind::kLinear, PileKind::kSticky}) {
    SCOPED_TRACE(test::pile_name(kind));
    const bool bitwise = kind != PileKind::kLinear && kind != PileKind::kSticky;
    DemSystem cpu = test::dense_pile(kind);
    DemSystem dev = cpu;
    dev.set_step_backend(gpu::make_dem_backend());
    for (std::uint64_t chunk : {1u, 99u, 400u, 500u}) cpu.advance(chunk), dev.advance(chunk);
    EXPECT_EQ(dev.rebuilds(), cpu.rebuilds());
    const Particles a = cpu.state().particles, b = dev.state().particles;
    ASSERT_EQ(a.size(), b.size());
    double worst = 0;
    for (const auto member : {&Particles::x, &Particles::y, &Particles::z, &Particles::vx, &Particles::vz, &Particles::wy})
      for (std::size_t i = 0; i < a.size(); ++i) {
        const double u = (a.*member)[i], v = (b.*member)[i];
        if (bitwise) {
          ASSERT_EQ(std::memcmp(&u, &v, sizeof u), 0) << "id " << a.id[i] << ": " << u << " against " << v;
        }
        const double scale = std::max(std::fabs(u), 1e-3);  // (velocities near 0: relative to 1 mm/s)
        worst = std::max(worst, std::fabs(u - v) / scale);
      }
    EXPECT_LE(worst, 1e-12);
    std::printf("%s: largest relative difference %.3g\n", test::pile_name(kind), worst);
  }
}

TEST(DeviceDem, AGpuRunStopsWithTheCpusMessage) {
  if (std::string why; gpu::usable_devices(why) == 0) GTEST_SKIP() << why;
  DemSystem cpu = test::dense_pile(PileKind::kWalled);
  const std::uint32_t id = 740;
  const double v[3] = {0.0, 0.0, 60.0};
  cpu.set_velocities({&id, 1}, {v, 3});
  DemSystem dev = cpu;
  dev.set_step_backend(gpu::make_dem_backend());
  std::string a, b;
  try {
    cpu.advance(2000);
  } catch (const std::exception& e) {
    a = e.what();
  }
  try {
    dev.advance(2000);
  } catch (const std::exception& e) {
    b = e.what();
  }
  EXPECT_NE(a.find("particle 740 left the domain"), std::string::npos) << a;
  EXPECT_EQ(a, b);
}

}  // namespace
}  // namespace cascade
