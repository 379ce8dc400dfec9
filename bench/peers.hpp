#pragma once
/// \file The reference implementations the grid is raced against, on the same points and the
/// same criterion (distance <= cutoff): brute force, nanoflann's KD-tree (as given and with the
/// points pre-sorted in tree order), and a straightforward single-threaded cell list.

#include <cstdint>
#include <optional>
#include <span>

namespace cascade::bench {

/// Timing of one peer run: building its structure, then visiting every pair once.
struct PeerTiming {
  double build_s = 0.0;
  double query_s = 0.0;
  std::uint64_t pairs = 0;
};

/// All pairs by brute force, O(n²), on thread_count() threads.
[[nodiscard]] PeerTiming brute_force_peer(std::span<const double> x, std::span<const double> y,
                                          std::span<const double> z, double cutoff);

/// nanoflann KD-tree: build, then a radius search around every point (pairs counted once).
/// With `presorted`, the points are first reordered in the tree's leaf order (its best case;
/// the reordering itself is not timed). Empty when Cascade was built without nanoflann.
[[nodiscard]] std::optional<PeerTiming> nanoflann_peer(std::span<const double> x,
                                                       std::span<const double> y,
                                                       std::span<const double> z, double cutoff,
                                                       bool presorted);

/// A straightforward cell list on one thread: counting sort of indices by cell (no reordering
/// of the point data), then the 13 forward neighbour cells of every cell, cell by cell.
[[nodiscard]] PeerTiming simple_cell_list_peer(std::span<const double> x,
                                               std::span<const double> y,
                                               std::span<const double> z, double cutoff);

}  // namespace cascade::bench
