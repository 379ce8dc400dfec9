// The multilevel grid against brute force on bidisperse and continuous size distributions with
// size ratios from 1 to 1000, open and periodic.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/core/random.hpp"
#include "cascade/grid/multilevel_grid.hpp"
#include "cascade/grid/neighbor_pairs.hpp"
#include "support/brute_force.hpp"

namespace cascade {
namespace {

struct Cloud {
  std::vector<double> x, y, z, r;
};

// n spheres in a cube of side `side`; bidisperse: a few (5 %) large ones of radius ratio·r_min,
// otherwise radii log-uniform in [r_min, ratio·r_min].
Cloud cloud(std::size_t n, double side, double r_min, double ratio, bool bidisperse, std::uint64_t seed) {
  Random rng(seed);
  Cloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.x.push_back(rng.uniform(0, side));
    c.y.push_back(rng.uniform(0, side));
    c.z.push_back(rng.uniform(0, side));
    const double r = bidisperse ? (rng.uniform() < 0.05 ? ratio * r_min : r_min)
                                : r_min * std::pow(ratio, rng.uniform());
    c.r.push_back(r);
  }
  return c;
}

std::vector<IdPair> expected(const Cloud& c, double margin, double period) {
  return testing::brute_force_pairs(c.x, c.y, c.z, {period, period, period},
                                    [&](std::size_t i, std::size_t j) { return c.r[i] + c.r[j] + margin; });
}

TEST(MultilevelGrid, SamePairsAsBruteForceForSizeRatiosUpTo1000) {
  for (double ratio : {1.0, 2.0, 10.0, 100.0, 1000.0}) {
    for (bool bidisperse : {true, false}) {
      for (bool periodic : {false, true}) {
        const double r_min = 1e-3;
        // Large enough that the largest spheres fit a periodic box (diameter <= side / 2).
        const double side = std::max(0.2, 4.5 * ratio * r_min);
        const Cloud c = cloud(1200, side, r_min, ratio, bidisperse, static_cast<std::uint64_t>(ratio * 7 + bidisperse));
        NeighborQuery q;
        q.method = BroadPhase::kMultilevel;
        q.margin = 2e-4;
        if (periodic) q.periodic_length = side;
        SCOPED_TRACE("ratio " + std::to_string(ratio) + (bidisperse ? " bidisperse" : " continuous") +
                     (periodic ? " periodic" : ""));
        const auto found = neighbor_pairs(c.x, c.y, c.z, c.r, q);
        EXPECT_EQ(found, expected(c, 2e-4, periodic ? side : 0.0));
        // The uniform grid agrees too.
        q.method = BroadPhase::kUniform;
        EXPECT_EQ(neighbor_pairs(c.x, c.y, c.z, c.r, q), found);
      }
    }
  }
}

TEST(MultilevelGrid, LevelsFollowTheSizeDistribution) {
  const Cloud c = cloud(2000, 1.0, 1e-3, 100.0, false, 3);
  std::vector<double> reach(c.r.size());
  for (std::size_t i = 0; i < reach.size(); ++i) reach[i] = 2 * c.r[i];
  MultilevelGrid g;
  g.build(c.x, c.y, c.z, reach, MultilevelSpec{});
  // Reach from about 0.002 to 0.2: cells smallest × 2^l up to 0.256 > 0.2, the top one the
  // largest reach: 8 levels, the finest exactly the smallest reach.
  const double smallest = *std::min_element(reach.begin(), reach.end());
  const double largest = *std::max_element(reach.begin(), reach.end());
  ASSERT_EQ(g.levels(), static_cast<int>(std::ceil(std::log2(largest / smallest))) + 1);
  EXPECT_DOUBLE_EQ(g.cell_size(0), smallest);
  EXPECT_DOUBLE_EQ(g.cell_size(g.levels() - 1), largest);
  std::size_t total = 0;
  for (int l = 0; l < g.levels(); ++l) {
    total += g.level_size(l);
    if (l > 0 && l < g.levels() - 1) {
      EXPECT_DOUBLE_EQ(g.cell_size(l), 2.0 * g.cell_size(l - 1));
    }
  }
  EXPECT_GT(g.cell_size(g.levels() - 1), g.cell_size(g.levels() - 2));
  EXPECT_LE(g.cell_size(g.levels() - 1), 2.0 * g.cell_size(g.levels() - 2));
  EXPECT_EQ(total, c.r.size());
  // Candidates per real pair stay small (a uniform grid at cells of the largest size would
  // examine orders of magnitude more).
  std::uint64_t pairs = 0;
  g.for_each_pair_parallel([&](int, const LevelPair&) { __atomic_add_fetch(&pairs, 1, __ATOMIC_RELAXED); });
  EXPECT_GT(pairs, 0u);
  EXPECT_LT(double(g.candidates()) / double(pairs), 20.0);
}

TEST(MultilevelGrid, RejectsInvalidInput) {
  std::vector<double> x{0, 1}, y{0, 1}, z{0, 1}, reach{0.1, -1};
  MultilevelGrid g;
  EXPECT_THROW(g.build(x, y, z, reach, MultilevelSpec{}), Error);
  MultilevelSpec bad;
  bad.ratio = 1.0;
  reach[1] = 0.1;
  EXPECT_THROW(g.build(x, y, z, reach, bad), Error);
}

}  // namespace
}  // namespace cascade
