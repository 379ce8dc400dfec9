// neighbor_pairs (the engine of `cascade neighbors`) against brute force.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/core/random.hpp"
#include "cascade/grid/neighbor_pairs.hpp"
#include "support/brute_force.hpp"

namespace cascade {
namespace {

using testing::brute_force_pairs;

struct Cloud {
  std::vector<double> x, y, z, r;
};

Cloud random_cloud(std::size_t n, double side, double r_min, double r_max, std::uint64_t seed) {
  Random rng(seed);
  Cloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.x.push_back(rng.uniform(0, side));
    c.y.push_back(rng.uniform(0, side));
    c.z.push_back(rng.uniform(0, side));
    // Log-uniform radii: a few large particles among many small ones.
    c.r.push_back(r_min * std::pow(r_max / r_min, rng.uniform()));
  }
  return c;
}

std::vector<IdPair> expected_with_radii(const Cloud& c, double margin, double period = 0) {
  return brute_force_pairs(c.x, c.y, c.z, {period, period, period},
                           [&](std::size_t i, std::size_t j) { return c.r[i] + c.r[j] + margin; });
}

TEST(NeighborPairs, FixedRadiusEqualsBruteForce) {
  const Cloud c = random_cloud(1500, 8.0, 0.1, 0.1, 3);
  NeighborQuery q;
  q.radius = 0.6;
  EXPECT_EQ(neighbor_pairs(c.x, c.y, c.z, {}, q), brute_force_pairs(c.x, c.y, c.z, 0.6));
  q.margin = 0.15;  // without radii the margin widens the radius
  EXPECT_EQ(neighbor_pairs(c.x, c.y, c.z, {}, q), brute_force_pairs(c.x, c.y, c.z, 0.75));
}

TEST(NeighborPairs, VeryDifferentRadiiWithMargin) {
  for (double ratio : {1.0, 10.0, 100.0}) {
    const Cloud c = random_cloud(800, 10.0, 0.02, 0.02 * ratio, 7);
    NeighborQuery q;
    q.margin = 0.01;
    SCOPED_TRACE(ratio);
    EXPECT_EQ(neighbor_pairs(c.x, c.y, c.z, c.r, q), expected_with_radii(c, 0.01));
  }
}

TEST(NeighborPairs, PeriodicCube) {
  const Cloud c = random_cloud(1000, 5.0, 0.1, 0.4, 11);
  NeighborQuery q;
  q.periodic_length = 5.0;
  EXPECT_EQ(neighbor_pairs(c.x, c.y, c.z, c.r, q), expected_with_radii(c, 0.0, 5.0));
  NeighborQuery fixed;
  fixed.radius = 2.5;  // exactly half the period: still unambiguous
  fixed.periodic_length = 5.0;
  EXPECT_EQ(neighbor_pairs(c.x, c.y, c.z, {}, fixed),
            brute_force_pairs(c.x, c.y, c.z, 2.5, {5.0, 5.0, 5.0}));
}

TEST(NeighborPairs, PairsAreSortedWithSmallerIdFirst) {
  const Cloud c = random_cloud(600, 4.0, 0.1, 0.1, 13);
  NeighborQuery q;
  q.radius = 0.5;
  const auto pairs = neighbor_pairs(c.x, c.y, c.z, {}, q);
  ASSERT_FALSE(pairs.empty());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    EXPECT_LT(pairs[k].first, pairs[k].second);
    if (k > 0) {
      EXPECT_LT(pairs[k - 1], pairs[k]);
    }
  }
}

TEST(NeighborPairs, RejectsInvalidQueries) {
  const Cloud c = random_cloud(10, 1.0, 0.1, 0.2, 17);
  NeighborQuery q;
  q.radius = -1.0;
  EXPECT_THROW((void)neighbor_pairs(c.x, c.y, c.z, {}, q), Error);
  q.radius = 0.6;
  q.periodic_length = 1.0;  // 0.6 > 1/2
  EXPECT_THROW((void)neighbor_pairs(c.x, c.y, c.z, {}, q), Error);
  NeighborQuery m;
  m.margin = std::nan("");
  EXPECT_THROW((void)neighbor_pairs(c.x, c.y, c.z, c.r, m), Error);
  std::vector<double> short_r(c.r.begin(), c.r.end() - 1);
  EXPECT_THROW((void)neighbor_pairs(c.x, c.y, c.z, short_r, NeighborQuery{}), Error);
}

// A search kept for the next gives the same pairs as a fresh one (its buffers only grow and
// shrink), sorted or in the grid's order, and the grid's order does not depend on the threads.
TEST(NeighborPairs, ARepeatedSearchAndTheUnsortedOrderGiveTheSamePairsOnAnyThreadCount) {
  const int threads = thread_count();
  NeighborSearch search;
  const Cloud big = random_cloud(3000, 6.0, 0.05, 0.2, 17), small = random_cloud(200, 3.0, 0.05, 0.2, 19);
  NeighborQuery q;
  q.margin = 0.02;
  std::vector<IdPair> unsorted_one_thread;
  for (int t : {1, 2, 3}) {
    set_thread_count(t);
    SCOPED_TRACE(t);
    for (const Cloud* c : {&big, &small, &big}) {
      const std::vector<IdPair> expected = expected_with_radii(*c, 0.02);
      q.sorted = true;
      const std::span<const IdPair> sorted = search.pairs(c->x, c->y, c->z, c->r, q);
      EXPECT_EQ(std::vector<IdPair>(sorted.begin(), sorted.end()), expected);
      // find() + write(): the same pairs into the caller's storage as i, j, i, j, ...
      const std::size_t m = search.find(c->x, c->y, c->z, c->r, q);
      ASSERT_EQ(m, expected.size());
      std::vector<std::int64_t> flat(2 * m);
      search.write(flat);
      for (std::size_t k = 0; k < m; ++k)
        ASSERT_TRUE(flat[2 * k] == expected[k].first && flat[2 * k + 1] == expected[k].second) << k;
      flat.push_back(0);
      EXPECT_THROW(search.write(flat), Error);  // not the pairs' size
      q.sorted = false;
      const std::span<const IdPair> found = search.pairs(c->x, c->y, c->z, c->r, q);
      std::vector<IdPair> unsorted(found.begin(), found.end());
      for (const IdPair& p : unsorted) EXPECT_LT(p.first, p.second);
      if (c == &big && t == 1) unsorted_one_thread = unsorted;
      if (c == &big) {
        EXPECT_EQ(unsorted, unsorted_one_thread);  // the grid's order, whatever the threads
      }
      std::sort(unsorted.begin(), unsorted.end());
      EXPECT_EQ(unsorted, expected);
    }
  }
  set_thread_count(threads);
}

}  // namespace
}  // namespace cascade
