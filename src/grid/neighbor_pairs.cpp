#include "cascade/grid/neighbor_pairs.hpp"

#include <algorithm>
#include <bit>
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
  std::vector<PerWorker<std::vector<IdPair>>> found;  // unsorted: per worker, in the grid's order
  // Sorted: per worker, per bucket of the partner (its index >> shift), lower index first.
  std::vector<PerWorker<std::vector<std::vector<IdPair>>>> by_partner_bucket;
  // Then by the partner, bucket by bucket, into by_bucket by the lower index's bucket (where
  // each bucket starts: bucket_start); emit() sorts each bucket by the lower index.
  std::vector<IdPair> by_bucket;
  std::vector<std::size_t> bucket_start, place, cursor;
  std::vector<PerWorker<std::vector<IdPair>>> scratch;
  std::vector<IdPair> listed;  // the multilevel grid's pairs (always sorted)
  std::vector<IdPair> pairs;   // what pairs() returns
  bool sorted = true, multilevel = false;
  std::size_t n = 0, count = 0;
  int shift = 0;  // the bucket of index k: k >> shift (a few hundred buckets)
  std::size_t buckets = 1;
  // Each pair k once to store(k, i, j), in the query's order, in parallel.
  template <class Store>
  void emit(Store&& store);
  void sort_by_partner();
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
  const std::size_t m = find(x, y, z, r, query);
  std::vector<IdPair>& pairs = b_->pairs;
  pairs.resize(m);
  b_->emit([&](std::size_t k, std::uint32_t i, std::uint32_t j) { pairs[k] = {i, j}; });
  return pairs;
}

void NeighborSearch::write(std::span<std::int64_t> out) {
  if (out.size() != 2 * b_->count) throw Error("neighbors: the output holds " + std::to_string(out.size()) +
                                               " values, the pairs need " + std::to_string(2 * b_->count));
  std::int64_t* w = out.data();
  b_->emit([w](std::size_t k, std::uint32_t i, std::uint32_t j) { w[2 * k] = i, w[2 * k + 1] = j; });
}

template <class Store>
void NeighborSearch::Buffers::emit(Store&& store) {
  if (multilevel) {
    for (std::size_t k = 0; k < listed.size(); ++k) store(k, listed[k].first, listed[k].second);
    return;
  }
  if (!sorted) {
    // Each worker's pairs after those of the workers before it: the grid's order.
    std::vector<std::size_t> offset(found.size() + 1, 0);
    for (std::size_t w = 0; w < found.size(); ++w) offset[w + 1] = offset[w] + found[w].size();
    run_workers(static_cast<int>(found.size()), [&](int w) {
      const std::vector<IdPair>& f = found[static_cast<std::size_t>(w)];
      for (std::size_t k = 0; k < f.size(); ++k) store(offset[static_cast<std::size_t>(w)] + k, f[k].first, f[k].second);
    });
    return;
  }
  // Each bucket of lower indices alone (its places are its own), a stable counting sort by the
  // lower index: the pairs by (i, j), each written straight to its place.
  cursor.resize(n);
  parallel_for(buckets, [&](std::size_t first_bucket, std::size_t last_bucket, int) {
    for (std::size_t k = first_bucket; k < last_bucket; ++k) {
      const std::size_t lo = k << shift, hi = std::min(n, (k + 1) << shift);
      const IdPair* begin = by_bucket.data() + bucket_start[k];
      const IdPair* end = by_bucket.data() + bucket_start[k + 1];
      std::fill(cursor.begin() + static_cast<std::ptrdiff_t>(lo), cursor.begin() + static_cast<std::ptrdiff_t>(hi),
                std::size_t{0});
      for (const IdPair* p = begin; p != end; ++p) ++cursor[p->first];
      for (std::size_t i = lo, at = bucket_start[k]; i < hi; ++i) {
        const std::size_t m = cursor[i];
        cursor[i] = at;
        at += m;
      }
      for (const IdPair* p = begin; p != end; ++p) store(cursor[p->first]++, p->first, p->second);
    }
  }, 1);
}

// The first of the two stable counting sorts (radix sort's order: by the partner, then by the
// lower index): worker w takes a range of partner buckets, sorts each by the partner in its
// scratch (in cache) and appends it to by_bucket in the lower index's bucket, after the pairs of
// the workers before it — so each lower-index bucket holds its pairs by ascending partner.
void NeighborSearch::Buffers::sort_by_partner() {
  const int workers = static_cast<int>(by_partner_bucket.size());
  const std::size_t nw = by_partner_bucket.size();
  place.assign(nw * buckets, 0);  // [worker][lower-index bucket]: its count, then its next place
  run_workers(workers, [&](int w) {
    std::size_t* counts = place.data() + static_cast<std::size_t>(w) * buckets;
    const IndexRange mine = chunk_of(buckets, workers, w);
    for (std::size_t k = mine.begin; k < mine.end; ++k)
      for (const auto& of_worker : by_partner_bucket)
        for (const IdPair& p : of_worker[k]) ++counts[p.first >> shift];
  });
  bucket_start.assign(buckets + 1, 0);
  for (std::size_t k = 0, at = 0; k < buckets; ++k) {
    bucket_start[k] = at;
    for (std::size_t w = 0; w < nw; ++w) {
      const std::size_t m = place[w * buckets + k];
      place[w * buckets + k] = at;
      at += m;
    }
  }
  bucket_start[buckets] = count;
  by_bucket.resize(count);
  cursor.resize(n);
  scratch.resize(nw);
  run_workers(workers, [&](int w) {
    std::size_t* next = place.data() + static_cast<std::size_t>(w) * buckets;
    std::vector<IdPair>& sorted_bucket = scratch[static_cast<std::size_t>(w)];
    const IndexRange mine = chunk_of(buckets, workers, w);
    for (std::size_t k = mine.begin; k < mine.end; ++k) {
      const std::size_t lo = k << shift, hi = std::min(n, (k + 1) << shift);
      std::fill(cursor.begin() + static_cast<std::ptrdiff_t>(lo), cursor.begin() + static_cast<std::ptrdiff_t>(hi),
                std::size_t{0});
      std::size_t size = 0;
      for (const auto& of_worker : by_partner_bucket) {
        size += of_worker[k].size();
        for (const IdPair& p : of_worker[k]) ++cursor[p.second];
      }
      for (std::size_t i = lo, at = 0; i < hi; ++i) {
        const std::size_t m = cursor[i];
        cursor[i] = at;
        at += m;
      }
      sorted_bucket.resize(size);
      for (const auto& of_worker : by_partner_bucket)
        for (const IdPair& p : of_worker[k]) sorted_bucket[cursor[p.second]++] = p;
      for (const IdPair& p : sorted_bucket) by_bucket[next[p.first >> shift]++] = p;
    }
  });
}

std::size_t NeighborSearch::find(std::span<const double> x, std::span<const double> y, std::span<const double> z,
                                 std::span<const double> r, const NeighborQuery& query) {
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
  Buffers& b = *b_;
  b.sorted = query.sorted;
  b.multilevel = query.method == BroadPhase::kMultilevel;
  if (b.multilevel) {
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
    list.build_from_levels(grid, n, [](std::uint32_t a, std::uint32_t c, double) { return a < c; });
    list.sort_rows([](std::uint32_t k) { return k; });
    b.listed.clear();
    b.listed.reserve(list.entries());
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t j : list.row(i)) b.listed.emplace_back(static_cast<std::uint32_t>(i), j);
    return b.count = b.listed.size();
  }
  // One grid, each pair once (the half stencil, as `cascade bench grid` times it), collected per
  // worker in input indices with the lower first: in the grid's order, or for sorted pairs by
  // the partner's bucket, then sorted by (i, j) in two stable counting sorts (by the partner,
  // then by the lower index: radix sort's order) that stay in cache — whatever the thread
  // count, with no comparison sort. The second's last pass is emit()'s.
  UniformGrid& grid = b.grid;
  grid.build(x, y, z, spec);
  const std::span<const std::uint32_t> order = grid.sorted_order();
  const auto workers = static_cast<std::size_t>(thread_count());
  b.n = n;
  b.shift = std::max(0, static_cast<int>(std::bit_width(std::max<std::size_t>(n, 1) - 1)) - 8);
  b.buckets = ((std::max<std::size_t>(n, 1) - 1) >> b.shift) + 1;
  auto& found = b.found;
  auto& by_partner_bucket = b.by_partner_bucket;
  if (query.sorted) {
    by_partner_bucket.resize(workers);
    for (auto& of_worker : by_partner_bucket) {
      of_worker.resize(b.buckets);
      for (auto& bucket : of_worker) bucket.clear();
    }
  } else {
    found.resize(workers);
    for (auto& f : found) f.clear();
  }
  const int shift = b.shift;
  const bool sorted = query.sorted;
  grid.for_each_pair_parallel(cutoff, [&](int w, const PairGeometry& q) {
    std::uint32_t a = order[q.i], c = order[q.j];
    if (radii) {
      const double reach = r[a] + r[c] + query.margin;
      if (q.r2 > reach * reach) return;
    }
    if (c < a) std::swap(a, c);
    if (sorted)
      by_partner_bucket[static_cast<std::size_t>(w)][c >> shift].emplace_back(a, c);
    else
      found[static_cast<std::size_t>(w)].emplace_back(a, c);
  });
  b.count = 0;
  if (sorted) {
    for (const auto& of_worker : by_partner_bucket)
      for (const auto& bucket : of_worker) b.count += bucket.size();
    b.sort_by_partner();
  } else {
    for (const auto& f : found) b.count += f.size();
  }
  return b.count;
}

}  // namespace cascade
