#pragma once
/// \file The engine's one neighbour list: compressed rows (row i's partners are
/// index()[begin()[i] .. begin()[i+1])), built in place from the uniform or the multilevel
/// grid. Which pairs it holds, and in which row, is the caller's rule, given as
/// keep(i, j, r2): the sphere DEM keeps each pair within r_i + r_j + skin once, in the row of
/// its lower id (a half list); the fluid models keep every pair within a cutoff in both rows (a
/// full list, build_full); neighbor_pairs() keeps i < j. Rows can then be ordered by any key,
/// which fixes the order of every force sum whatever the thread count. The skin and the rule of
/// rebuilding after half a skin of motion belong to the callers (VerletList, DemSystem), who
/// know their positions; the list only holds the pairs. Once its capacity suffices a rebuild
/// allocates nothing. docs/grid.md.

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <span>
#include <utility>
#include <vector>

#include "cascade/core/aligned_vector.hpp"
#include "cascade/core/parallel.hpp"
#include "cascade/grid/multilevel_grid.hpp"
#include "cascade/grid/uniform_grid.hpp"

namespace cascade {

class NeighborList {
 public:
  /// The partner array is readable (zeros) this many entries past its end: SIMD loads of a tail.
  static constexpr std::size_t kPadding = 16;

  /// Rows for n particles from every ordered pair (i, j) of `grid` within `cutoff` (both
  /// directions, see UniformGrid::for_each_neighbor): j joins row slot(i) as slot(j) when
  /// keep(slot(i), slot(j), r2). `slot` maps a grid slot to a row (std::identity: rows by grid
  /// slot). Two scans (count, then fill in place); a row's partners are in the grid's stencil
  /// order, the same for any thread count.
  template <class Slot, class Keep>
  void build_directed(const UniformGrid& grid, double cutoff, std::size_t n, Slot&& slot, Keep&& keep);

  /// Rows for n particles from the pairs of a multilevel grid (each unordered pair once, in
  /// input indices): b joins row a when keep(a, b, r2), a joins row b when keep(b, a, r2). The
  /// order within a row depends on the thread count until sort_rows.
  template <class Keep>
  void build_from_levels(MultilevelGrid& grid, std::size_t n, Keep&& keep);

  /// The full list of `grid` by slot, every pair within `reach` in both rows, in stencil order
  /// (the batched scan: the fluid models' Verlet list).
  void build_full(const UniformGrid& grid, double reach);

  /// Orders each row by key(partner), ascending (std::sort: keys must be distinct in a row).
  template <class Key>
  void sort_rows(Key&& key);

  [[nodiscard]] std::size_t size() const { return begin_.empty() ? 0 : begin_.size() - 1; }
  [[nodiscard]] std::size_t entries() const { return entries_; }
  [[nodiscard]] std::span<const std::uint32_t> row(std::size_t i) const {
    return {index_.data() + begin_[i], begin_[i + 1] - begin_[i]};
  }
  [[nodiscard]] const std::uint32_t* begin() const { return begin_.data(); }
  [[nodiscard]] const std::uint32_t* index() const { return index_.data(); }
  /// The partners, writable: a caller may keep flags in bits its indices never use (the sphere
  /// DEM marks the entries whose spring is set) once the rows are built and sorted.
  [[nodiscard]] std::uint32_t* mutable_index() { return index_.data(); }
  /// Sizes the list for `n` rows of `entries` in all (the padding zeroed) for a caller that fills
  /// begin() and mutable_index() itself (a step backend's list copied back).
  void resize_rows(std::size_t n, std::size_t entries) {
    resize_with_slack(begin_, n + 1);
    entries_ = entries;
    resize_with_slack(index_, entries + kPadding);
    std::fill(index_.begin() + static_cast<std::ptrdiff_t>(entries), index_.end(), 0u);
  }
  [[nodiscard]] std::size_t memory_bytes() const {
    std::size_t bytes = (begin_.capacity() + index_.capacity()) * sizeof(std::uint32_t);
    for (const auto& w : worker_pairs_) bytes += w.capacity() * sizeof(w[0]);
    return bytes + worker_pairs_.capacity() * sizeof(worker_pairs_[0]);
  }

 private:
  // Counts in begin_[i + 1] -> row starts; sizes the partner array (with its padding).
  void start_rows(std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) begin_[i + 1] += begin_[i];
    entries_ = begin_[n];
    resize_with_slack(index_, entries_ + kPadding);
    std::fill(index_.begin() + static_cast<std::ptrdiff_t>(entries_), index_.end(), 0u);
  }
  // After a fill that advanced every row's start to the next row's: shift them back.
  void rewind_rows(std::size_t n) {
    for (std::size_t i = n; i > 0; --i) begin_[i] = begin_[i - 1];
    begin_[0] = 0;
  }
  void clear_rows(std::size_t n) {
    resize_with_slack(begin_, n + 1);
    std::fill(begin_.begin(), begin_.end(), 0u);
  }

  AlignedVector<std::uint32_t> begin_, index_;
  std::size_t entries_ = 0;
  std::vector<PerWorker<std::vector<std::pair<std::uint32_t, std::uint32_t>>>> worker_pairs_;  // build_from_levels
  struct alignas(64) Cursor {  // per worker, one cache line each: where its row's partners go
    std::uint32_t i = ~std::uint32_t{0}, at = 0;
  };
  std::vector<Cursor> cursor_;  // build_full
};

template <class Slot, class Keep>
void NeighborList::build_directed(const UniformGrid& grid, double cutoff, std::size_t n, Slot&& slot, Keep&& keep) {
  clear_rows(n);
  std::uint32_t* begin = begin_.data();
  grid.for_each_neighbor(cutoff, [&](int, const PairGeometry& q) {
    const std::uint32_t i = slot(q.i), j = slot(q.j);
    if (keep(i, j, q.r2)) ++begin[i + 1];
  });
  start_rows(n);
  std::uint32_t* list = index_.data();
  // All partners of one particle come from the same worker: its row is written by one thread.
  grid.for_each_neighbor(cutoff, [&](int, const PairGeometry& q) {
    const std::uint32_t i = slot(q.i), j = slot(q.j);
    if (keep(i, j, q.r2)) list[begin[i]++] = j;
  });
  rewind_rows(n);
}

template <class Keep>
void NeighborList::build_from_levels(MultilevelGrid& grid, std::size_t n, Keep&& keep) {
  worker_pairs_.resize(static_cast<std::size_t>(thread_count()));
  for (auto& w : worker_pairs_) w.clear();
  grid.for_each_pair_parallel([&](int w, const LevelPair& q) {
    const bool ab = keep(q.i, q.j, q.r2), ba = keep(q.j, q.i, q.r2);
    if (ab) worker_pairs_[static_cast<std::size_t>(w)].emplace_back(q.i, q.j);
    if (ba) worker_pairs_[static_cast<std::size_t>(w)].emplace_back(q.j, q.i);
  });
  clear_rows(n);
  std::uint32_t* begin = begin_.data();
  for (const auto& w : worker_pairs_)
    for (const auto& [a, b] : w) ++begin[a + 1];
  start_rows(n);
  std::uint32_t* list = index_.data();
  for (const auto& w : worker_pairs_)
    for (const auto& [a, b] : w) list[begin[a]++] = b;
  rewind_rows(n);
}

template <class Key>
void NeighborList::sort_rows(Key&& key) {
  const std::uint32_t* begin = begin_.data();
  std::uint32_t* list = index_.data();
  parallel_for(size(), [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i)
      std::sort(list + begin[i], list + begin[i + 1], [&key](std::uint32_t u, std::uint32_t v) { return key(u) < key(v); });
  });
}

}  // namespace cascade
