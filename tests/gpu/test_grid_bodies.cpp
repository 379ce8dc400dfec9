// The GPU grid's per-element bodies (grid/grid_bodies.hpp) run on the host, one call per element
// as a launch makes them (core/host_launch.hpp): keys, the stable sort the device's radix sort
// gives, first/last, the compressed partner list. Checked against UniformGrid itself (the same
// cells, slots and pairs, bit for bit) and against brute force, open and periodic. ctest label
// gpu-host: it runs in every build, GPU or not.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <string>
#include <tuple>
#include <vector>

#include "cascade/core/host_launch.hpp"
#include "cascade/core/random.hpp"
#include "cascade/grid/grid_bodies.hpp"
#include "cascade/grid/uniform_grid.hpp"
#include "cascade/grid/verlet_list.hpp"

namespace cascade {
namespace {

struct Points {
  std::vector<double> x, y, z;
};

Points random_points(std::size_t n, std::uint64_t seed, double lo, double hi) {
  Random rng(seed);
  Points p;
  for (std::size_t i = 0; i < n; ++i)
    p.x.push_back(rng.uniform(lo, hi)), p.y.push_back(rng.uniform(lo, hi)), p.z.push_back(rng.uniform(lo, 0.5 * hi));
  return p;
}

// What the device holds after a build: the slots' input indices and keys, the cells' bounds,
// the sorted positions, and the compressed partner list (offset per slot, then partners).
struct DeviceGrid {
  std::vector<std::uint32_t> order, sorted_key, first, last, offset, partner;
  std::vector<double> x, y, z;
};

DeviceGrid build_with_bodies(const Points& p, const gpu::GridLayout& layout, double cutoff) {
  const std::size_t n = p.x.size();
  const std::size_t cells = std::size_t{layout.dims[0]} * layout.dims[1] * layout.dims[2];
  DeviceGrid d;
  std::vector<std::uint32_t> key(n);
  gpu::host_launch(n, [&](std::size_t i) { key[i] = gpu::cell_key(layout, p.x[i], p.y[i], p.z[i]); });
  // The device's sort: CUB's radix sort of (key, index) pairs, stable.
  d.order.resize(n);
  std::iota(d.order.begin(), d.order.end(), 0u);
  std::stable_sort(d.order.begin(), d.order.end(), [&](std::uint32_t a, std::uint32_t b) { return key[a] < key[b]; });
  d.sorted_key.resize(n), d.x.resize(n), d.y.resize(n), d.z.resize(n);
  gpu::host_launch(n, [&](std::size_t s) {
    const std::uint32_t i = d.order[s];
    d.sorted_key[s] = key[i], d.x[s] = p.x[i], d.y[s] = p.y[i], d.z[s] = p.z[i];
  });
  d.first.assign(cells, gpu::kEmptyCell), d.last.assign(cells, gpu::kEmptyCell);
  gpu::host_launch(n, [&](std::size_t s) {
    gpu::mark_cell_bounds(static_cast<std::uint32_t>(s), d.sorted_key.data(), static_cast<std::uint32_t>(n), d.first.data(),
                          d.last.data());
  });
  const gpu::GridView view{layout, d.first.data(), d.last.data(), d.x.data(), d.y.data(), d.z.data(),
                           static_cast<std::uint32_t>(n)};
  std::vector<std::uint32_t> count(n);
  gpu::host_launch(n, [&](std::size_t s) { count[s] = gpu::count_partners(view, static_cast<std::uint32_t>(s), cutoff * cutoff); });
  d.offset.assign(n + 1, 0);
  std::inclusive_scan(count.begin(), count.end(), d.offset.begin() + 1);
  d.partner.resize(d.offset[n]);
  gpu::host_launch(n, [&](std::size_t s) {
    gpu::write_partners(view, static_cast<std::uint32_t>(s), cutoff * cutoff, d.offset[s], d.partner.data());
  });
  return d;
}

using Pair = std::tuple<std::uint32_t, std::uint32_t>;

void expect_the_cpu_grid(const Points& p, const GridSpec& spec, double cutoff) {
  UniformGrid grid;
  grid.build(p.x, p.y, p.z, spec);
  const gpu::GridLayout layout = grid.layout();
  const DeviceGrid d = build_with_bodies(p, layout, cutoff);
  const std::size_t n = p.x.size();
  // The same cell of every point, the same slots, the same bounds.
  for (std::size_t i = 0; i < n; ++i)
    ASSERT_EQ(gpu::cell_key(layout, p.x[i], p.y[i], p.z[i]), grid.cell_of(p.x[i], p.y[i], p.z[i])) << "point " << i;
  for (std::size_t s = 0; s < n; ++s) ASSERT_EQ(d.order[s], grid.original_index(static_cast<std::uint32_t>(s))) << "slot " << s;
  for (std::size_t c = 0; c < grid.cell_count(); ++c) {
    if (grid.cell_begin(c) == grid.cell_end(c)) {
      ASSERT_EQ(d.first[c], gpu::kEmptyCell) << "cell " << c;
      ASSERT_EQ(d.last[c], gpu::kEmptyCell) << "cell " << c;
    } else {
      ASSERT_EQ(d.first[c], grid.cell_begin(c)) << "cell " << c;
      ASSERT_EQ(d.last[c], grid.cell_end(c) - 1) << "cell " << c;
    }
  }
  // The same pairs (slots, i < j), and the CPU's geometry for each.
  std::vector<Pair> cpu, bodies;
  grid.for_each_pair(cutoff, [&](const PairGeometry& g) { cpu.emplace_back(g.i, g.j); });
  for (std::uint32_t s = 0; s < n; ++s)
    for (std::uint32_t k = d.offset[s]; k < d.offset[s + 1]; ++k) bodies.emplace_back(s, d.partner[k]);
  std::sort(cpu.begin(), cpu.end());
  std::sort(bodies.begin(), bodies.end());
  EXPECT_GT(cpu.size(), n / 4);  // enough pairs to say something
  EXPECT_TRUE(cpu == bodies) << cpu.size() << " CPU pairs, " << bodies.size() << " from the bodies";
  // Brute force over the input points, minimum image on the periodic axes.
  std::vector<Pair> brute;
  const double c2 = cutoff * cutoff;
  for (std::uint32_t a = 0; a < n; ++a)
    for (std::uint32_t b = a + 1; b < n; ++b) {
      double d3[3] = {p.x[b] - p.x[a], p.y[b] - p.y[a], p.z[b] - p.z[a]};
      for (int ax = 0; ax < 3; ++ax)
        if (layout.periodic[ax]) d3[ax] = std::fma(-layout.period[ax], std::nearbyint(d3[ax] * layout.inv_period[ax]), d3[ax]);
      if (std::fma(d3[2], d3[2], std::fma(d3[1], d3[1], d3[0] * d3[0])) <= c2) brute.emplace_back(a, b);
    }
  std::vector<Pair> from_bodies;
  for (const auto& [s, t] : bodies) {
    const std::uint32_t a = d.order[s], b = d.order[t];
    from_bodies.emplace_back(std::min(a, b), std::max(a, b));
  }
  std::sort(from_bodies.begin(), from_bodies.end());
  EXPECT_TRUE(from_bodies == brute) << brute.size() << " pairs by brute force";
}

TEST(GpuGridBodies, OpenBoxGivesTheCpuGridsCellsSlotsAndPairs) {
  const Points p = random_points(3000, 7, 0.0, 1.0);
  GridSpec spec;
  spec.cell_size = 0.06;
  expect_the_cpu_grid(p, spec, 0.06);
}

TEST(GpuGridBodies, PointsOutsideTheDomainClampIntoTheBorderCells) {
  Points p = random_points(2000, 11, -0.2, 1.2);
  GridSpec spec;
  spec.cell_size = 0.07;
  spec.domain = Box{{0, 0, 0}, {1, 1, 0.5}};
  expect_the_cpu_grid(p, spec, 0.07);
}

TEST(GpuGridBodies, PeriodicAxesWrapAsTheCpuGridDoes) {
  for (double cell : {0.05, 0.3, 0.45}) {  // many cells; three; two (a wrap meets itself)
    const Points p = random_points(1500, 13, 0.0, 1.0);
    GridSpec spec;
    spec.cell_size = cell;
    spec.domain = Box{{0, 0, 0}, {1, 1, 0.5}};
    spec.periodic = {true, true, false};
    SCOPED_TRACE(cell);
    expect_the_cpu_grid(p, spec, std::min(cell, 0.25));
  }
}

// The full rows (every partner of a slot, both directions) are the CPU Verlet list's rows, in
// their order: a particle's force sum over them is the CPU's, term for term.
TEST(GpuGridBodies, FullRowsAreTheCpuVerletListsInItsOrder) {
  for (bool periodic : {false, true})
    for (double cell : {0.05, 0.3, 0.45}) {
      SCOPED_TRACE(std::to_string(cell) + (periodic ? " periodic" : " open"));
      const Points p = random_points(1500, 17, 0.0, 1.0);
      GridSpec spec;
      spec.cell_size = cell;
      spec.domain = Box{{0, 0, 0}, {1, 1, 0.5}};
      if (periodic) spec.periodic = {true, true, false};
      const double reach = std::min(cell, 0.2);
      UniformGrid grid;
      grid.build(p.x, p.y, p.z, spec);
      VerletList list;
      list.build(grid, reach);
      const DeviceGrid d = build_with_bodies(p, grid.layout(), 0.0);  // (its half list unused here)
      const gpu::GridView view{grid.layout(), d.first.data(), d.last.data(), d.x.data(), d.y.data(), d.z.data(),
                               static_cast<std::uint32_t>(p.x.size())};
      std::size_t entries = 0;
      for (std::uint32_t s = 0; s < p.x.size(); ++s) {
        std::vector<std::uint32_t> row(gpu::count_partners<true>(view, s, reach * reach));
        gpu::write_partners<true>(view, s, reach * reach, 0, row.data());
        const auto cpu = list.neighbors(s);
        ASSERT_TRUE(std::equal(row.begin(), row.end(), cpu.begin(), cpu.end())) << "slot " << s;
        entries += row.size();
      }
      EXPECT_EQ(entries, list.entries());
      EXPECT_GT(entries, p.x.size());
    }
}

TEST(GpuGridBodies, BoxQueriesVisitWhatTheCpuGridVisitsInItsOrder) {
  // Query points inside and outside the grid, the cutoff a cell edge or less, open and periodic
  // (x wraps in two runs; two cells across): the same slots, order and geometry, bit for bit.
  for (int periodic = 0; periodic < 3; ++periodic)
    for (double cell : {0.05, 0.3, 0.5}) {
      SCOPED_TRACE(std::to_string(cell) + " periodic " + std::to_string(periodic));
      const Points p = random_points(1200, 23, 0.0, 1.0);
      GridSpec spec;
      spec.cell_size = cell;
      spec.domain = Box{{0, 0, 0}, {1, 1, 0.5}};
      if (periodic == 1) spec.periodic = {true, false, false};
      if (periodic == 2) spec.periodic = {true, true, false};
      UniformGrid grid;
      grid.build(p.x, p.y, p.z, spec);
      const DeviceGrid d = build_with_bodies(p, grid.layout(), 0.0);
      const gpu::GridView view{grid.layout(), d.first.data(), d.last.data(), d.x.data(), d.y.data(), d.z.data(),
                               static_cast<std::uint32_t>(p.x.size())};
      const Points queries = random_points(300, 29, -0.2, 1.2);
      std::size_t hits = 0;
      for (std::size_t q = 0; q < queries.x.size(); ++q) {
        const double cutoff = std::min(cell, 0.25) * (0.5 + 0.5 * double(q % 2));
        using Hit = std::tuple<std::uint32_t, double, double, double, double>;
        std::vector<Hit> cpu, bodies;
        grid.for_each_in_box(queries.x[q], queries.y[q], queries.z[q], cutoff,
                             [&](const PairGeometry& g) { cpu.emplace_back(g.j, g.dx, g.dy, g.dz, g.r2); });
        gpu::visit_in_box(view, queries.x[q], queries.y[q], queries.z[q], cutoff,
                          [&](std::uint32_t j, double dx, double dy, double dz, double r2) { bodies.emplace_back(j, dx, dy, dz, r2); });
        ASSERT_TRUE(cpu == bodies) << "query " << q << ": " << cpu.size() << " on the CPU, " << bodies.size() << " from the body";
        hits += cpu.size();
      }
      EXPECT_GT(hits, 50u);  // enough to say something (69 at the smallest cells)
    }
}

TEST(GpuGridBodies, ANanCoordinateFallsInCellZeroAsOnTheCpu) {
  GridSpec spec;
  spec.cell_size = 0.1;
  spec.domain = Box{{0, 0, 0}, {1, 1, 1}};
  Points p = random_points(100, 3, 0.0, 1.0);
  UniformGrid grid;
  grid.build(p.x, p.y, p.z, spec);
  const gpu::GridLayout g = grid.layout();
  EXPECT_EQ(gpu::cell_key(g, std::nan(""), 0.55, 0.55), grid.cell_of(std::nan(""), 0.55, 0.55));
  EXPECT_EQ(gpu::axis_cell(g, std::nan(""), 0), 0u);
}

}  // namespace
}  // namespace cascade
