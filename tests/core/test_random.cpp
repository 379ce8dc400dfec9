#include <gtest/gtest.h>

#include <cmath>

#include "cascade/core/random.hpp"

namespace cascade {
namespace {

TEST(Random, SameSeedSameStreamOtherSeedOtherStream) {
  Random a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) {
    const auto va = a.next();
    EXPECT_EQ(va, b.next());
    EXPECT_NE(va, c.next());
  }
}

TEST(Random, KnownFirstValueOfSplitMix64) {
  // Reference value of SplitMix64 with seed 0 (Vigna's splitmix64.c).
  Random r(0);
  EXPECT_EQ(r.next(), 0xE220A8397B1DCDAFull);
}

TEST(Random, UniformAndNormalMoments) {
  Random r(7);
  constexpr int kN = 200000;
  double sum = 0, sum2 = 0, nsum = 0, nsum2 = 0;
  for (int i = 0; i < kN; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum2 += u * u;
    const double g = r.normal();
    nsum += g;
    nsum2 += g * g;
  }
  EXPECT_NEAR(sum / kN, 0.5, 0.005);
  EXPECT_NEAR(sum2 / kN - 0.25, 1.0 / 12.0, 0.002);
  EXPECT_NEAR(nsum / kN, 0.0, 0.01);
  EXPECT_NEAR(nsum2 / kN, 1.0, 0.01);
}

}  // namespace
}  // namespace cascade
