// The one neighbour list, every builder against brute force: the directed scan of the uniform
// grid, the multilevel grid and the full (fluid) list, on the same clouds — monodisperse,
// polydisperse 1:30, clustered with coincident points, periodic — as half lists (each pair
// once, in the lower row, the sphere DEM's rule) and full lists (both rows), and the lists'
// bits independent of the thread count.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "cascade/core/parallel.hpp"
#include "cascade/core/random.hpp"
#include "cascade/grid/neighbor_list.hpp"
#include "cascade/grid/verlet_list.hpp"
#include "support/brute_force.hpp"

namespace cascade {
namespace {

using testing::brute_force_pairs;
using testing::Pair;

struct Cloud {
  std::string name;
  std::vector<double> x, y, z, r;
  double side = 1;
  bool periodic = false;
  double skin = 0.05;
};

Cloud make_cloud(const std::string& name, std::size_t n, double r_min, double r_max, bool clustered, bool periodic,
                 std::uint64_t seed) {
  Random rng(seed);
  Cloud c;
  c.name = name, c.periodic = periodic, c.side = 1.0;
  for (std::size_t i = 0; i < n; ++i) {
    double p[3];
    for (double& v : p) v = clustered ? 0.5 + 0.08 * (rng.uniform() - 0.5) : rng.uniform(0, c.side);
    if (clustered && i % 7 == 3) p[0] = c.x.back(), p[1] = c.y.back(), p[2] = c.z.back();  // coincident
    c.x.push_back(p[0]), c.y.push_back(p[1]), c.z.push_back(p[2]);
    c.r.push_back(r_min * std::pow(r_max / r_min, rng.uniform()));
  }
  return c;
}

std::vector<Cloud> clouds() {
  return {make_cloud("monodisperse", 1500, 0.02, 0.02, false, false, 1),
          make_cloud("polydisperse 1:30", 1200, 0.002, 0.06, false, false, 2),
          make_cloud("clustered, coincident points", 600, 0.004, 0.01, true, false, 3),
          make_cloud("periodic cube", 1500, 0.01, 0.03, false, true, 4)};
}

double period(const Cloud& c) { return c.periodic ? c.side : 0.0; }

std::vector<Pair> expected(const Cloud& c) {
  return brute_force_pairs(c.x, c.y, c.z, {period(c), period(c), period(c)},
                           [&](std::size_t i, std::size_t j) { return c.r[i] + c.r[j] + c.skin; });
}

// The half list's pairs as (row, partner) in input indices, sorted.
std::vector<Pair> pairs_of(const NeighborList& list, const std::vector<std::uint32_t>& input_of) {
  std::vector<Pair> pairs;
  for (std::size_t i = 0; i < list.size(); ++i)
    for (std::uint32_t j : list.row(i)) pairs.emplace_back(input_of[i], input_of[j]);
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

double max_radius(const Cloud& c) { return *std::max_element(c.r.begin(), c.r.end()); }

GridSpec spec_for(const Cloud& c) {
  GridSpec spec;
  spec.cell_size = 2 * max_radius(c) + c.skin;
  if (c.periodic) {
    spec.domain = Box{{0, 0, 0}, {c.side, c.side, c.side}};
    spec.periodic = {true, true, true};
  }
  return spec;
}

// The uniform grid's directed scan with the DEM's rule: within r_i + r_j + skin, in the row of
// the lower input index; rows by grid slot.
struct UniformHalf {
  UniformGrid grid;
  NeighborList list;
  std::vector<std::uint32_t> input_of;
  void build(const Cloud& c) {
    const std::size_t n = c.x.size();
    const GridSpec spec = spec_for(c);
    grid.build(c.x, c.y, c.z, spec);
    const auto order = grid.sorted_order();
    input_of.assign(order.begin(), order.end());
    list.build_directed(grid, spec.cell_size, n, [](std::uint32_t k) { return k; },
                        [&](std::uint32_t i, std::uint32_t j, double r2) {
                          const double reach = c.r[order[i]] + c.r[order[j]] + c.skin;
                          return r2 <= reach * reach && order[i] < order[j];
                        });
    list.sort_rows([&](std::uint32_t k) { return order[k]; });
  }
};

// The multilevel grid with the same rule, rows by input index.
struct LevelsHalf {
  MultilevelGrid grid;
  NeighborList list;
  std::vector<std::uint32_t> input_of;
  void build(const Cloud& c) {
    const std::size_t n = c.x.size();
    std::vector<double> reach(n);
    for (std::size_t i = 0; i < n; ++i) reach[i] = 2 * c.r[i] + c.skin;
    MultilevelSpec ms;
    if (c.periodic) {
      ms.domain = Box{{0, 0, 0}, {c.side, c.side, c.side}};
      ms.periodic = {true, true, true};
    }
    grid.build(c.x, c.y, c.z, reach, ms);
    input_of.resize(n);
    for (std::size_t i = 0; i < n; ++i) input_of[i] = static_cast<std::uint32_t>(i);
    list.build_from_levels(grid, n, [](std::uint32_t i, std::uint32_t j, double) { return i < j; });
    list.sort_rows([](std::uint32_t k) { return k; });
  }
};

class EveryBuilder : public ::testing::TestWithParam<int> {};

TEST_P(EveryBuilder, HalfListsHoldEveryPairOnceInTheLowerRow) {
  for (const Cloud& c : clouds()) {
    SCOPED_TRACE(c.name);
    const std::vector<Pair> want = expected(c);
    ASSERT_GT(want.size(), c.x.size() / 2) << "the cloud should be dense enough to mean something";
    if (GetParam() == 0) {
      UniformHalf b;
      b.build(c);
      EXPECT_EQ(pairs_of(b.list, b.input_of), want);
      EXPECT_EQ(b.list.entries(), want.size());
    } else {
      LevelsHalf b;
      b.build(c);
      EXPECT_EQ(pairs_of(b.list, b.input_of), want);
      EXPECT_EQ(b.list.entries(), want.size());
    }
  }
}

TEST_P(EveryBuilder, RowsAreSortedAndTheListIsTheSameOnAnyThreadCount) {
  const int threads = thread_count();
  for (const Cloud& c : clouds()) {
    SCOPED_TRACE(c.name);
    auto snapshot = [&](int workers) {
      set_thread_count(workers);
      std::vector<std::uint32_t> bits;
      auto take = [&](const NeighborList& l, const std::vector<std::uint32_t>& input_of) {
        bits.assign(l.begin(), l.begin() + l.size() + 1);
        for (std::size_t i = 0; i < l.size(); ++i) {
          const auto row = l.row(i);
          for (std::size_t k = 0; k < row.size(); ++k) {
            if (k > 0) {
              EXPECT_LT(input_of[row[k - 1]], input_of[row[k]]) << "row " << i;
            }
            bits.push_back(row[k]);
          }
        }
      };
      if (GetParam() == 0) {
        UniformHalf b;
        b.build(c);
        take(b.list, b.input_of);
      } else {
        LevelsHalf b;
        b.build(c);
        take(b.list, b.input_of);
      }
      return bits;
    };
    const auto one = snapshot(1), three = snapshot(3);
    EXPECT_EQ(one, three);
  }
  set_thread_count(threads);
}

INSTANTIATE_TEST_SUITE_P(Builders, EveryBuilder, ::testing::Values(0, 1),
                         [](const ::testing::TestParamInfo<int>& p) { return p.param == 0 ? "UniformGrid" : "MultilevelGrid"; });

// The full list (fluids' Verlet list): every pair within a fixed reach, in both rows, by slot,
// and readable kPadding entries past its end.
TEST(NeighborListFull, EveryPairWithinTheReachInBothRows) {
  for (const Cloud& c : clouds()) {
    SCOPED_TRACE(c.name);
    const double reach = 0.06;
    GridSpec spec = spec_for(c);
    spec.cell_size = reach;
    UniformGrid grid;
    grid.build(c.x, c.y, c.z, spec);
    NeighborList list;
    list.build_full(grid, reach);
    std::vector<Pair> got;
    const auto order = grid.sorted_order();
    for (std::size_t i = 0; i < list.size(); ++i)
      for (std::uint32_t j : list.row(i)) got.emplace_back(order[i], order[j]);
    std::sort(got.begin(), got.end());
    std::vector<Pair> want;
    for (const Pair& p : brute_force_pairs(c.x, c.y, c.z, reach, {period(c), period(c), period(c)}))
      want.push_back(p), want.emplace_back(p.second, p.first);
    std::sort(want.begin(), want.end());
    EXPECT_EQ(got, want);
    for (std::size_t k = 0; k < NeighborList::kPadding; ++k) EXPECT_EQ(list.index()[list.entries() + k], 0u);
  }
}

TEST(NeighborListFull, TheVerletListIsTheFullList) {
  const Cloud c = clouds()[1];
  UniformGrid grid;
  GridSpec spec = spec_for(c);
  grid.build(c.x, c.y, c.z, spec);
  NeighborList list;
  list.build_full(grid, 0.05);
  VerletList verlet;
  verlet.build(grid, 0.05);
  ASSERT_EQ(verlet.entries(), list.entries());
  EXPECT_TRUE(std::equal(list.begin(), list.begin() + list.size() + 1, verlet.begin()));
  EXPECT_TRUE(std::equal(list.index(), list.index() + list.entries(), verlet.index()));
  // The half-skin rule: nothing moved, then one particle by just over half the skin.
  std::vector<double> x(grid.sorted_x(), grid.sorted_x() + grid.size());
  const double none[3] = {0, 0, 0};
  EXPECT_FALSE(verlet.moved(x.data(), grid.sorted_y(), grid.sorted_z(), 0.01, none));
  x[17] += 0.0101;
  EXPECT_TRUE(verlet.moved(x.data(), grid.sorted_y(), grid.sorted_z(), 0.01, none));
}

// A rebuild of the same size reuses the storage: the rows' addresses do not change.
TEST(NeighborListFull, RebuildsKeepTheirStorage) {
  const Cloud c = clouds()[0];
  UniformHalf b;
  b.build(c);
  const std::uint32_t* begin = b.list.begin();
  const std::uint32_t* index = b.list.index();
  b.build(c);
  EXPECT_EQ(begin, b.list.begin());
  EXPECT_EQ(index, b.list.index());
}

TEST(NeighborListFull, NoParticlesGiveAnEmptyList) {
  UniformGrid grid;
  std::vector<double> none;
  GridSpec spec;
  spec.cell_size = 1;
  grid.build(none, none, none, spec);
  NeighborList list;
  list.build_full(grid, 1);
  EXPECT_EQ(list.size(), 0u);
  EXPECT_EQ(list.entries(), 0u);
  list.build_directed(grid, 1, 0, [](std::uint32_t k) { return k; }, [](std::uint32_t, std::uint32_t, double) { return true; });
  EXPECT_EQ(list.entries(), 0u);
}

}  // namespace
}  // namespace cascade
