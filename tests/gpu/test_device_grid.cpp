// The grid built on the CUDA device (gpu/device_grid.hpp) against UniformGrid: the same slots and
// exactly the same pairs, open and periodic. Built only with CASCADE_CUDA (ctest label gpu);
// skipped on a machine without a CUDA device.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <tuple>
#include <vector>

#include "cascade/core/random.hpp"
#include "cascade/gpu/device_grid.hpp"
#include "cascade/gpu/gpu_backend.hpp"
#include "cascade/grid/uniform_grid.hpp"

namespace cascade {
namespace {

void expect_the_cpu_pairs(std::size_t n, const GridSpec& spec, double cutoff) {
  if (std::string why; gpu::usable_devices(why) == 0) GTEST_SKIP() << why;
  Random rng(5);
  std::vector<double> x(n), y(n), z(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = rng.uniform(0, 1), y[i] = rng.uniform(0, 1), z[i] = rng.uniform(0, 0.5);
  UniformGrid grid;
  grid.build(x, y, z, spec);
  gpu::DeviceGrid device;
  device.build(x.data(), y.data(), z.data(), n, grid.layout(), cutoff);
  std::vector<std::uint32_t> order, offset, partner;
  device.download(order, offset, partner);
  for (std::size_t s = 0; s < n; ++s) ASSERT_EQ(order[s], grid.original_index(static_cast<std::uint32_t>(s))) << "slot " << s;
  std::vector<std::tuple<std::uint32_t, std::uint32_t>> cpu, gpu_pairs;
  grid.for_each_pair(cutoff, [&](const PairGeometry& g) { cpu.emplace_back(g.i, g.j); });
  for (std::uint32_t s = 0; s < n; ++s)
    for (std::uint32_t k = offset[s]; k < offset[s + 1]; ++k) gpu_pairs.emplace_back(s, partner[k]);
  std::sort(cpu.begin(), cpu.end());
  std::sort(gpu_pairs.begin(), gpu_pairs.end());
  EXPECT_EQ(device.pair_count(), cpu.size());
  EXPECT_TRUE(cpu == gpu_pairs);
}

TEST(DeviceGrid, TheCpuGridsSlotsAndPairs) {
  GridSpec spec;
  spec.cell_size = 0.01;
  expect_the_cpu_pairs(200000, spec, 0.01);
}

TEST(DeviceGrid, PeriodicTheCpuGridsSlotsAndPairs) {
  GridSpec spec;
  spec.cell_size = 0.01;
  spec.domain = Box{{0, 0, 0}, {1, 1, 0.5}};
  spec.periodic = {true, true, false};
  expect_the_cpu_pairs(200000, spec, 0.01);
}

}  // namespace
}  // namespace cascade
