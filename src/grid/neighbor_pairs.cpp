#include "cascade/grid/neighbor_pairs.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "cascade/core/error.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/grid/cell_size.hpp"
#include "cascade/grid/multilevel_grid.hpp"
#include "cascade/grid/neighbor_list.hpp"
#include "cascade/grid/uniform_grid.hpp"

namespace cascade {

struct NeighborSearch::Buffers {
  UniformGrid grid;
  std::vector<PerWorker<std::vector<IdPair>>> found;
  std::vector<std::size_t> start;
  std::vector<IdPair> pairs;
};

NeighborSearch::NeighborSearch() : b_(std::make_unique<Buffers>()) {}
NeighborSearch::~NeighborSearch() = default;
NeighborSearch::NeighborSearch(NeighborSearch&&) noexcept = default;
NeighborSearch& NeighborSearch::operator=(NeighborSearch&&) noexcept = default;

std::vector<IdPair> neighbor_pairs(std::span<const double> x, std::span<const double> y, std::span<const double> z,
                                   std::span<const double> r, const NeighborQuery& query) {
  NeighborSearch search;
  const std::span<const IdPair> pairs = search.pairs(x, y, z, r, query);
  return {pairs.begin(), pairs.end()};
}

std::span<const IdPair> NeighborSearch::pairs(std::span<const double> x, std::span<const double> y,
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
  if (query.method == BroadPhase::kMultilevel) {
    // Each pair once, in the row of its lower index, rows ascending: the rows, read in order,
    // are the sorted pairs. Reach = interaction diameter: pairs within (reach_i + reach_j) / 2.
    std::vector<double> reach(n, cutoff);
    if (radii)
      for (std::size_t i = 0; i < n; ++i) reach[i] = 2.0 * r[i] + query.margin;
    MultilevelSpec ms;
    ms.domain = spec.domain;
    ms.periodic = spec.periodic;
    MultilevelGrid grid;
    grid.build(x, y, z, reach, ms);
    NeighborList list;
    list.build_from_levels(grid, n, [](std::uint32_t a, std::uint32_t b, double) { return a < b; });
    list.sort_rows([](std::uint32_t k) { return k; });
    std::vector<IdPair>& pairs = b_->pairs;
    pairs.clear();
    pairs.reserve(list.entries());
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t j : list.row(i)) pairs.emplace_back(static_cast<std::uint32_t>(i), j);
    return pairs;
  }
  // One grid, each pair once (the half stencil, as `cascade bench grid` times it), collected per
  // worker in input indices with the lower first; then a counting sort by the lower index and
  // each row by the higher: the sorted pairs, whatever the thread count.
  UniformGrid& grid = b_->grid;
  grid.build(x, y, z, spec);
  const std::span<const std::uint32_t> order = grid.sorted_order();
  auto& found = b_->found;
  found.resize(static_cast<std::size_t>(thread_count()));
  for (auto& f : found) f.clear();
  grid.for_each_pair_parallel(cutoff, [&](int w, const PairGeometry& q) {
    std::uint32_t a = order[q.i], b = order[q.j];
    if (radii) {
      const double reach = r[a] + r[b] + query.margin;
      if (q.r2 > reach * reach) return;
    }
    if (b < a) std::swap(a, b);
    found[static_cast<std::size_t>(w)].emplace_back(a, b);
  });
  if (!query.sorted) {
    std::vector<IdPair>& pairs = b_->pairs;
    pairs.clear();
    for (const auto& f : found) pairs.insert(pairs.end(), f.begin(), f.end());
    return pairs;
  }
  std::vector<std::size_t>& start = b_->start;
  start.assign(n + 1, 0);
  for (const auto& f : found)
    for (const IdPair& p : f) ++start[p.first + 1];
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<IdPair>& pairs = b_->pairs;
  pairs.resize(start[n]);
  for (const auto& f : found)
    for (const IdPair& p : f) pairs[start[p.first]++] = p;
  // (start[i] is now the end of row i.) Rows are mostly short: insertion sort by the partner,
  // std::sort for long ones (clustered points); rows in parallel (each sorts the same alone).
  parallel_for(n, [&](std::size_t first, std::size_t last, int) {
    for (std::size_t i = first; i < last; ++i) {
      const std::size_t row_begin = i == 0 ? 0 : start[i - 1], row_end = start[i];
      if (row_end - row_begin > 16) {
        std::sort(pairs.begin() + static_cast<std::ptrdiff_t>(row_begin), pairs.begin() + static_cast<std::ptrdiff_t>(row_end));
        continue;
      }
      for (std::size_t k = row_begin + 1; k < row_end; ++k)
        for (std::size_t m = k; m > row_begin && pairs[m].second < pairs[m - 1].second; --m) std::swap(pairs[m], pairs[m - 1]);
    }
  });
  return pairs;
}

}  // namespace cascade
