// The uniform grid against brute force on adversarial and random point sets.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <vector>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/core/random.hpp"
#include "cascade/grid/uniform_grid.hpp"
#include "point_sets.hpp"
#include "support/brute_force.hpp"

namespace cascade {
namespace {

using testing::brute_force_pairs;
using testing::Pair;

struct Points {
  std::vector<double> x, y, z;
  void add(double a, double b, double c) {
    x.push_back(a);
    y.push_back(b);
    z.push_back(c);
  }
  [[nodiscard]] std::size_t size() const { return x.size(); }
};

// The grid's half-stencil pairs as sorted (input id, input id) pairs, checking on the way that
// no pair is reported twice and that the geometry handed to the callback is right.
std::vector<Pair> grid_pairs(const UniformGrid& grid, double cutoff) {
  std::vector<Pair> pairs;
  grid.for_each_pair(cutoff, [&](const PairGeometry& p) {
    EXPECT_LT(p.i, p.j);
    EXPECT_DOUBLE_EQ(p.r2, p.dx * p.dx + p.dy * p.dy + p.dz * p.dz);
    const std::uint32_t a = grid.original_index(p.i), b = grid.original_index(p.j);
    pairs.emplace_back(std::min(a, b), std::max(a, b));
  });
  std::sort(pairs.begin(), pairs.end());
  EXPECT_TRUE(std::adjacent_find(pairs.begin(), pairs.end()) == pairs.end()) << "a pair twice";
  return pairs;
}

std::vector<Pair> grid_pairs(const Points& p, const GridSpec& spec, double cutoff) {
  UniformGrid grid;
  grid.build(p.x, p.y, p.z, spec);
  return grid_pairs(grid, cutoff);
}

GridSpec spec_of(double cell) {
  GridSpec s;
  s.cell_size = cell;
  return s;
}

std::array<double, 3> periods(const GridSpec& s) {
  std::array<double, 3> L{};
  for (int a = 0; a < 3; ++a)
    if (s.periodic[a]) L[a] = s.domain->max[a] - s.domain->min[a];
  return L;
}

void expect_same_as_brute_force(const Points& p, const GridSpec& spec, double cutoff) {
  const auto expected = brute_force_pairs(p.x, p.y, p.z, cutoff, periods(spec));
  const auto found = grid_pairs(p, spec, cutoff);
  ASSERT_EQ(found.size(), expected.size());
  EXPECT_EQ(found, expected);
}

Points random_points(std::size_t n, double lo, double hi, std::uint64_t seed) {
  Random r(seed);
  Points p;
  for (std::size_t i = 0; i < n; ++i) p.add(r.uniform(lo, hi), r.uniform(lo, hi), r.uniform(lo, hi));
  return p;
}

TEST(UniformGrid, UniformRandomPointsManySeeds) {
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    Random r(seed * 977);
    const std::size_t n = 1 + r.next() % 600;
    const double cutoff = r.uniform(0.05, 0.5);
    const double cell = cutoff * r.uniform(1.0, 2.0);  // any cell >= cutoff is correct
    SCOPED_TRACE("seed " + std::to_string(seed));
    expect_same_as_brute_force(random_points(n, -1.0, 2.0, seed), spec_of(cell), cutoff);
  }
}

TEST(UniformGrid, ClusteredGaussianBlobs) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const auto c = bench::clustered_points(3000, 1.0, 1.43, seed);
    Points p{c.x, c.y, c.z};
    expect_same_as_brute_force(p, spec_of(1.0), 1.0);
  }
}

TEST(UniformGrid, EverythingInOneCell) {
  const Points p = random_points(200, 0.0, 0.1, 3);
  expect_same_as_brute_force(p, spec_of(1.0), 1.0);
  expect_same_as_brute_force(p, spec_of(1.0), 0.05);
}

TEST(UniformGrid, CoincidentPointsAreNeighboursAtZeroCutoff) {
  Points p;
  for (int i = 0; i < 5; ++i) p.add(1.5, 1.5, 1.5);
  p.add(1.5, 1.5, 1.6);
  const auto found = grid_pairs(p, spec_of(1.0), 0.0);
  EXPECT_EQ(found.size(), 10u);  // 5 choose 2
}

TEST(UniformGrid, OneParticleAndNoParticles) {
  Points one;
  one.add(0.3, 0.4, 0.5);
  EXPECT_TRUE(grid_pairs(one, spec_of(1.0), 1.0).empty());
  Points none;
  UniformGrid grid;
  grid.build(none.x, none.y, none.z, spec_of(1.0));
  EXPECT_EQ(grid.size(), 0u);
  EXPECT_TRUE(grid_pairs(grid, 1.0).empty());
  std::size_t calls = 0;
  grid.for_each_neighbor(1.0, [&](int, const PairGeometry&) { ++calls; });
  EXPECT_EQ(calls, 0u);
}

TEST(UniformGrid, PointsExactlyOnCellFacesAndCornersAtExactlyTheCutoff) {
  // A lattice of spacing 0.5 with cells of 1.0: every point sits on a face, edge or corner,
  // and the cutoff 1.0 is hit exactly by axis neighbours two spacings apart (dyadic values,
  // so every distance is computed without rounding).
  Points p;
  for (int i = 0; i <= 8; ++i)
    for (int j = 0; j <= 8; ++j)
      for (int k = 0; k <= 8; ++k) p.add(0.5 * i, 0.5 * j, 0.5 * k);
  expect_same_as_brute_force(p, spec_of(1.0), 1.0);
  GridSpec fixed = spec_of(1.0);
  fixed.domain = Box{{0, 0, 0}, {4, 4, 4}};
  expect_same_as_brute_force(p, fixed, 1.0);
  fixed.periodic = {true, true, true};
  // With period 4 the lattice points at 4.0 coincide with those at 0.0.
  expect_same_as_brute_force(p, fixed, 1.0);
}

TEST(UniformGrid, NegativeAndLargeCoordinates) {
  for (double offset : {-1e3, -7.25, 1e6, 1e9}) {
    Points p = random_points(400, 0.0, 5.0, 11);
    for (std::size_t i = 0; i < p.size(); ++i) p.x[i] += offset, p.y[i] -= offset, p.z[i] += 0.5 * offset;
    SCOPED_TRACE(offset);
    expect_same_as_brute_force(p, spec_of(0.7), 0.7);
  }
}

TEST(UniformGrid, PointsOutsideTheDomainAreClampedNotDropped) {
  Points p = random_points(800, -3.0, 6.0, 5);
  GridSpec spec = spec_of(0.5);
  spec.domain = Box{{0, 0, 0}, {3, 3, 3}};  // most points lie outside
  UniformGrid grid;
  grid.build(p.x, p.y, p.z, spec);
  EXPECT_EQ(grid.size(), p.size());
  EXPECT_EQ(grid.cell_end(grid.cell_count() - 1), p.size());
  expect_same_as_brute_force(p, spec, 0.5);
}

TEST(UniformGrid, PeriodicWrapAgreesWithMinimumImageBruteForce) {
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    Random r(seed * 31);
    const double L = r.uniform(1.0, 4.0);
    // Cutoffs up to L/2: grids with 1, 2, 3 and more cells per axis.
    const double cutoff = r.uniform(0.05, 0.5) * L;
    GridSpec spec = spec_of(cutoff);
    spec.domain = Box{{0, 0, 0}, {L, L, L}};
    spec.periodic = {r.uniform() < 0.7, r.uniform() < 0.7, r.uniform() < 0.7};
    // Points inside and up to one period outside (unwrapped coordinates).
    Points p = random_points(1 + r.next() % 400, -L, 2 * L, seed);
    SCOPED_TRACE("seed " + std::to_string(seed));
    expect_same_as_brute_force(p, spec, cutoff);
  }
}

TEST(UniformGrid, PeriodicWithOneAndTwoCellsPerAxis) {
  const double L = 2.0;
  for (double cutoff : {1.0, 0.9, 0.6}) {  // 2 cells, 2 cells, 3 cells per axis
    GridSpec spec = spec_of(cutoff);
    spec.domain = Box{{0, 0, 0}, {L, L, L}};
    spec.periodic = {true, true, true};
    expect_same_as_brute_force(random_points(300, 0.0, L, 17), spec, cutoff);
  }
  GridSpec single = spec_of(3.0);  // one cell per axis
  single.domain = Box{{0, 0, 0}, {L, L, L}};
  single.periodic = {true, true, true};
  expect_same_as_brute_force(random_points(200, 0.0, L, 19), single, 1.0);
}

TEST(UniformGrid, SortIsAStableCountingSortWithFirstLastArrays) {
  const Points p = random_points(2000, 0.0, 10.0, 23);
  UniformGrid grid;
  grid.build(p.x, p.y, p.z, spec_of(1.0));
  ASSERT_EQ(grid.size(), p.size());
  std::vector<bool> seen(p.size(), false);
  std::uint32_t previous_end = 0;
  for (std::size_t c = 0; c < grid.cell_count(); ++c) {
    ASSERT_EQ(grid.cell_begin(c), previous_end);
    previous_end = grid.cell_end(c);
    for (std::uint32_t s = grid.cell_begin(c); s < grid.cell_end(c); ++s) {
      const std::uint32_t i = grid.original_index(s);
      EXPECT_FALSE(seen[i]);
      seen[i] = true;
      EXPECT_EQ(grid.cell_of(p.x[i], p.y[i], p.z[i]), c);
      EXPECT_EQ(grid.sorted_x()[s], p.x[i]);
      EXPECT_EQ(grid.sorted_y()[s], p.y[i]);
      EXPECT_EQ(grid.sorted_z()[s], p.z[i]);
      if (s > grid.cell_begin(c)) {
        EXPECT_LT(grid.original_index(s - 1), i) << "not stable";
      }
    }
  }
  EXPECT_EQ(previous_end, p.size());
  EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](bool b) { return b; }));
  for (int a = 0; a < 3; ++a) EXPECT_GE(grid.cell_edge()[a], 1.0);
}

TEST(UniformGrid, GatherReordersDataIntoSlotOrder) {
  const Points p = random_points(500, 0.0, 4.0, 29);
  UniformGrid grid;
  grid.build(p.x, p.y, p.z, spec_of(0.5));
  std::vector<int> ids(p.size()), sorted(p.size());
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = static_cast<int>(i) * 3;
  grid.gather(std::span<const int>(ids), std::span<int>(sorted));
  for (std::uint32_t s = 0; s < p.size(); ++s) EXPECT_EQ(sorted[s], ids[grid.original_index(s)]);
}

TEST(UniformGrid, SortedOrderAndPairsDoNotDependOnTheThreadCount) {
  const Points p = random_points(5000, 0.0, 12.0, 37);
  std::vector<std::uint32_t> order1;
  std::vector<Pair> serial;
  for (int threads : {1, 2, 3, 7}) {
    set_thread_count(threads);
    UniformGrid grid;
    grid.build(p.x, p.y, p.z, spec_of(1.0));
    const auto order = grid.sorted_order();
    if (threads == 1) {
      order1.assign(order.begin(), order.end());
      grid.for_each_pair(1.0, [&](const PairGeometry& q) { serial.emplace_back(q.i, q.j); });
    }
    EXPECT_TRUE(std::equal(order.begin(), order.end(), order1.begin(), order1.end()));
    // Per-worker lists concatenated in worker order reproduce the serial order exactly.
    std::vector<std::vector<Pair>> per_worker(static_cast<std::size_t>(threads));
    grid.for_each_pair_parallel(1.0, [&](int w, const PairGeometry& q) {
      per_worker[static_cast<std::size_t>(w)].emplace_back(q.i, q.j);
    });
    std::vector<Pair> joined;
    for (const auto& v : per_worker) joined.insert(joined.end(), v.begin(), v.end());
    EXPECT_EQ(joined, serial) << threads << " threads";
  }
  set_thread_count(2);
}

TEST(UniformGrid, FullStencilSeesEveryNeighbourFromBothSides) {
  for (bool periodic : {false, true}) {
    const Points p = random_points(1500, 0.0, 6.0, periodic ? 41 : 43);
    GridSpec spec = spec_of(0.8);
    if (periodic) {
      spec.domain = Box{{0, 0, 0}, {6, 6, 6}};
      spec.periodic = {true, false, true};
    }
    UniformGrid grid;
    grid.build(p.x, p.y, p.z, spec);
    std::set<Pair> found;
    std::map<std::uint32_t, int> owner;
    std::vector<std::vector<Pair>> seen(static_cast<std::size_t>(thread_count()));
    grid.for_each_neighbor(0.8, [&](int w, const PairGeometry& q) {
      EXPECT_NE(q.i, q.j);
      seen[static_cast<std::size_t>(w)].emplace_back(q.i, q.j);
    });
    for (std::size_t w = 0; w < seen.size(); ++w)
      for (const Pair& q : seen[w]) {
        // All neighbours of one particle come from one worker.
        const auto [it, inserted] = owner.emplace(q.first, static_cast<int>(w));
        EXPECT_EQ(it->second, static_cast<int>(w));
        EXPECT_TRUE(found.emplace(grid.original_index(q.first), grid.original_index(q.second)).second);
      }
    std::set<Pair> expected;
    for (const Pair& q : brute_force_pairs(p.x, p.y, p.z, 0.8, periods(spec))) {
      expected.insert(q);
      expected.emplace(q.second, q.first);
    }
    EXPECT_EQ(found, expected);
  }
}

TEST(UniformGrid, CellCountIsCappedAndStaysCorrect) {
  Points p = random_points(300, 0.0, 1.0, 47);
  p.add(1e4, -1e4, 1e4);  // an outlier stretches the bounding box
  GridSpec spec = spec_of(0.1);
  spec.max_cells = 5000;
  UniformGrid grid;
  grid.build(p.x, p.y, p.z, spec);
  EXPECT_LE(grid.cell_count(), 5000u);
  expect_same_as_brute_force(p, spec, 0.1);
}

TEST(UniformGrid, NonFiniteCoordinatesDoNotCrash) {
  Points p = random_points(100, 0.0, 2.0, 53);
  p.add(std::numeric_limits<double>::quiet_NaN(), 1.0, 1.0);
  p.add(std::numeric_limits<double>::infinity(), 1.0, -std::numeric_limits<double>::infinity());
  UniformGrid grid;
  grid.build(p.x, p.y, p.z, spec_of(0.5));
  EXPECT_EQ(grid.size(), p.size());
  std::size_t pairs = 0;
  grid.for_each_pair(0.5, [&](const PairGeometry&) { ++pairs; });
  const Points finite{std::vector<double>(p.x.begin(), p.x.end() - 2),
                      std::vector<double>(p.y.begin(), p.y.end() - 2),
                      std::vector<double>(p.z.begin(), p.z.end() - 2)};
  EXPECT_EQ(pairs, brute_force_pairs(finite.x, finite.y, finite.z, 0.5).size());
}

TEST(UniformGrid, RejectsInvalidSpecsAndCutoffs) {
  const Points p = random_points(10, 0.0, 1.0, 59);
  UniformGrid grid;
  EXPECT_THROW(grid.build(p.x, p.y, p.z, spec_of(0.0)), Error);
  EXPECT_THROW(grid.build(p.x, p.y, p.z, spec_of(-1.0)), Error);
  EXPECT_THROW(grid.build(p.x, p.y, p.z, spec_of(std::numeric_limits<double>::quiet_NaN())), Error);
  GridSpec periodic_without_domain = spec_of(0.1);
  periodic_without_domain.periodic = {true, false, false};
  EXPECT_THROW(grid.build(p.x, p.y, p.z, periodic_without_domain), Error);
  GridSpec inverted = spec_of(0.1);
  inverted.domain = Box{{1, 0, 0}, {0, 1, 1}};
  EXPECT_THROW(grid.build(p.x, p.y, p.z, inverted), Error);
  std::vector<double> shorter(p.y.begin(), p.y.end() - 1);
  EXPECT_THROW(grid.build(p.x, shorter, p.z, spec_of(0.1)), Error);

  grid.build(p.x, p.y, p.z, spec_of(0.1));
  EXPECT_THROW(grid.for_each_pair(0.2, [](const PairGeometry&) {}), Error);  // cutoff > cell
  EXPECT_THROW(grid.for_each_pair(-1.0, [](const PairGeometry&) {}), Error);
  GridSpec small_box = spec_of(0.6);  // one cell per axis: only the L/2 rule applies
  small_box.domain = Box{{0, 0, 0}, {1, 1, 1}};
  small_box.periodic = {true, true, true};
  grid.build(p.x, p.y, p.z, small_box);
  EXPECT_THROW(grid.for_each_pair(0.6, [](const PairGeometry&) {}), Error);  // > L/2
}

}  // namespace
}  // namespace cascade

namespace cascade {
namespace {

TEST(UniformGrid, RepairingThePreviousOrderGivesTheFullSortsResult) {
  // A simulation's rebuild: the input in the previous sorted order, a fraction of the
  // particles moved to other cells. The repaired order and cell starts must equal a fresh
  // full counting sort's, whichever path the build takes.
  // Worker counts 1, 2 and 7: the parallel merge splits the movers between input chunks.
  const int threads_before = thread_count();
  for (int threads : {1, 2, 7})
  for (bool periodic : {false, true}) {
    for (double moved : {0.0, 0.001, 0.02, 0.3}) {
      set_thread_count(threads);
      Random rng(17);
      const std::size_t n = 20000;
      std::vector<double> x(n), y(n), z(n);
      for (std::size_t i = 0; i < n; ++i) x[i] = rng.uniform(0, 10), y[i] = rng.uniform(0, 10), z[i] = rng.uniform(0, 10);
      GridSpec spec;
      spec.cell_size = 0.5;
      spec.domain = Box{{0, 0, 0}, {10, 10, 10}};
      spec.periodic = {periodic, periodic, periodic};
      spec.previous_order = true;
      spec.adaptive_fraction = 0.05;
      UniformGrid adaptive;
      adaptive.build(x, y, z, spec);
      // Reorder into grid order (as the DEM does), then move some particles; four rebuilds in a
      // row, so that repairs also start from a repaired build.
      std::vector<double> sx(n), sy(n), sz(n);
      adaptive.gather<double>(x, sx), adaptive.gather<double>(y, sy), adaptive.gather<double>(z, sz);
      for (int round = 0; round < 4; ++round) {
      if (round > 0) {
        std::vector<double> tx(n), ty(n), tz(n);
        adaptive.gather<double>(sx, tx), adaptive.gather<double>(sy, ty), adaptive.gather<double>(sz, tz);
        sx = tx, sy = ty, sz = tz;
      }
      for (std::size_t i = 0; i < n; ++i) {
        if (rng.uniform() < moved) sx[i] = rng.uniform(0, 10), sz[i] = rng.uniform(0, 10);
        else sx[i] += rng.uniform(-1e-3, 1e-3) * (periodic ? 1.0 : 0.0);  // tiny moves, mostly same cell
      }
      adaptive.build(sx, sy, sz, spec);
      UniformGrid full;
      GridSpec plain = spec;
      plain.previous_order = false;
      full.build(sx, sy, sz, plain);
      EXPECT_EQ(adaptive.last_build_repaired(), moved <= 0.02) << moved;
      ASSERT_TRUE(std::equal(adaptive.sorted_order().begin(), adaptive.sorted_order().end(), full.sorted_order().begin()))
          << "moved " << moved << " periodic " << periodic << " round " << round << " threads " << threads;
      for (std::size_t c = 0; c < full.cell_count(); ++c) {
        ASSERT_EQ(adaptive.cell_begin(c), full.cell_begin(c)) << c;
        ASSERT_EQ(adaptive.cell_end(c), full.cell_end(c)) << c;
      }
      std::size_t pairs_a = 0, pairs_f = 0;
      adaptive.for_each_pair(0.5, [&](const PairGeometry&) { ++pairs_a; });
      full.for_each_pair(0.5, [&](const PairGeometry&) { ++pairs_f; });
      EXPECT_EQ(pairs_a, pairs_f);
      }
    }
  }
  set_thread_count(threads_before);
}

}  // namespace
}  // namespace cascade
