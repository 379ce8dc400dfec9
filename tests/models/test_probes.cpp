#include <gtest/gtest.h>

#include <cmath>

#include "cascade/models/probes.hpp"

namespace cascade::models {
namespace {

TEST(Probes, ReduceOverTheParticlesInTheRegion) {
  const double x[] = {0, 1, 2, 3}, y[] = {0, 0, 1, 1}, z[] = {5, 6, 7, 8};
  const double vx[] = {1, 0, 0, 2}, vy[] = {0, 0, 0, 0}, vz[] = {0, 0, 0, 0};
  const double inv_mass[] = {0.5, 1, 1, 0};  // particle 3 is fixed: left out
  ProbeInput in{4, x, y, z, vx, vy, vz, inv_mass, 0, {0, 0, -10}};
  std::vector<Probe> probes = {{"front", ProbeKind::kMax, 0, std::nullopt},
                               {"low", ProbeKind::kMin, 2, std::nullopt},
                               {"c", ProbeKind::kCentroid, -1, Box{{0.5, -1, 0}, {5, 5, 10}}},
                               {"n", ProbeKind::kCount, -1, Box{{0.5, -1, 0}, {5, 5, 10}}},
                               {"e", ProbeKind::kEnergy, -1, std::nullopt},
                               {"empty", ProbeKind::kMax, 1, Box{{10, 10, 10}, {11, 11, 11}}}};
  EXPECT_EQ(probe_columns(probes), (std::vector<std::string>{"front", "low", "c_x", "c_y", "c_z", "n", "e", "empty"}));
  std::vector<double> v;
  evaluate_probes(probes, in, v);
  ASSERT_EQ(v.size(), 8u);
  EXPECT_EQ(v[0], 2.0);
  EXPECT_EQ(v[1], 5.0);
  EXPECT_EQ(v[2], 1.5);
  EXPECT_EQ(v[3], 0.5);
  EXPECT_EQ(v[4], 6.5);
  EXPECT_EQ(v[5], 2.0);
  // ½ 2 1² + 2·10·5 + 1·10·6 + 1·10·7
  EXPECT_DOUBLE_EQ(v[6], 1.0 + 100 + 60 + 70);
  EXPECT_TRUE(std::isnan(v[7]));
}

}  // namespace
}  // namespace cascade::models
