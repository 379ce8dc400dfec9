#include "cascade/grid/neighbor_pairs.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/grid/cell_size.hpp"
#include "cascade/grid/multilevel_grid.hpp"
#include "cascade/grid/neighbor_list.hpp"
#include "cascade/grid/uniform_grid.hpp"

namespace cascade {

std::vector<IdPair> neighbor_pairs(std::span<const double> x, std::span<const double> y,
                                   std::span<const double> z, std::span<const double> r,
                                   const NeighborQuery& query) {
  const std::size_t n = x.size();
  const bool radii = !r.empty();
  if (radii && r.size() != n) throw Error("neighbors: one radius per point is needed");
  if (!std::isfinite(query.margin) || query.margin < 0.0)
    throw Error("neighbors: the margin must be a finite number >= 0");
  if (!radii && (!std::isfinite(query.radius) || query.radius < 0.0))
    throw Error("neighbors: the radius must be a finite number >= 0");
  double max_radius = 0.0;
  for (double v : r) max_radius = std::max(max_radius, v);
  const double cutoff = radii ? cell_size::dem(max_radius, query.margin) : query.radius + query.margin;

  GridSpec spec;
  // A zero cutoff still needs cells of positive size: coincident points are neighbours.
  spec.cell_size = cutoff > 0.0 ? cutoff : 1.0;
  if (query.periodic_length) {
    const double length = *query.periodic_length;
    if (!std::isfinite(length) || !(length > 0.0))
      throw Error("neighbors: the periodic length must be a positive number");
    if (2.0 * cutoff > length)
      throw Error("neighbors: the search distance " + std::to_string(cutoff) +
                  " exceeds half the periodic length " + std::to_string(length));
    spec.domain = Box{{0.0, 0.0, 0.0}, {length, length, length}};
    spec.periodic = {true, true, true};
    spec.cell_size = std::min(spec.cell_size, length / 2.0);
  }
  // Each pair once, in the row of its lower index, rows ascending: the rows, read in order,
  // are the sorted pairs.
  NeighborList list;
  auto lower_first = [](std::uint32_t a, std::uint32_t b) { return a < b; };
  if (query.method == BroadPhase::kMultilevel) {
    // Reach = interaction diameter: pairs within (reach_i + reach_j) / 2.
    std::vector<double> reach(n, cutoff);
    if (radii)
      for (std::size_t i = 0; i < n; ++i) reach[i] = 2.0 * r[i] + query.margin;
    MultilevelSpec ms;
    ms.domain = spec.domain;
    ms.periodic = spec.periodic;
    MultilevelGrid grid;
    grid.build(x, y, z, reach, ms);
    list.build_from_levels(grid, n, [&](std::uint32_t a, std::uint32_t b, double) { return lower_first(a, b); });
  } else {
    UniformGrid grid;
    grid.build(x, y, z, spec);
    const std::span<const std::uint32_t> order = grid.sorted_order();
    list.build_directed(grid, cutoff, n, [order](std::uint32_t k) { return order[k]; },
                        [&](std::uint32_t a, std::uint32_t b, double r2) {
                          if (!lower_first(a, b)) return false;
                          if (!radii) return true;
                          const double reach = r[a] + r[b] + query.margin;
                          return r2 <= reach * reach;
                        });
  }
  list.sort_rows([](std::uint32_t k) { return k; });
  std::vector<IdPair> pairs;
  pairs.reserve(list.entries());
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t j : list.row(i)) pairs.emplace_back(static_cast<std::uint32_t>(i), j);
  return pairs;
}

}  // namespace cascade
