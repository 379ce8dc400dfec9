#include "cascade/grid/neighbor_pairs.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/grid/cell_size.hpp"
#include "cascade/grid/multilevel_grid.hpp"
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
  const int workers = thread_count();
  std::vector<std::vector<IdPair>> found(static_cast<std::size_t>(workers));
  auto collect = [&] {
    std::size_t total = 0;
    for (const auto& f : found) total += f.size();
    std::vector<IdPair> pairs;
    pairs.reserve(total);
    for (const auto& f : found) pairs.insert(pairs.end(), f.begin(), f.end());
    std::sort(pairs.begin(), pairs.end());
    return pairs;
  };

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
    grid.for_each_pair_parallel([&](int w, const LevelPair& p) {
      found[static_cast<std::size_t>(w)].emplace_back(std::min(p.i, p.j), std::max(p.i, p.j));
    });
    return collect();
  }

  UniformGrid grid;
  grid.build(x, y, z, spec);

  std::vector<double> sorted_r;
  if (radii) {
    sorted_r.resize(n);
    grid.gather(r, std::span<double>(sorted_r));
  }
  const std::span<const std::uint32_t> order = grid.sorted_order();
  grid.for_each_pair_parallel(cutoff, [&](int w, const PairGeometry& p) {
    if (radii) {
      const double reach = sorted_r[p.i] + sorted_r[p.j] + query.margin;
      if (p.r2 > reach * reach) return;
    }
    const std::uint32_t a = order[p.i], b = order[p.j];
    found[static_cast<std::size_t>(w)].emplace_back(std::min(a, b), std::max(a, b));
  });

  return collect();
}

}  // namespace cascade
