#pragma once
/// \file All pairs of points within a distance, through the uniform grid: the engine behind
/// `cascade neighbors` and a convenient entry point for contact networks and coordination
/// numbers.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <utility>
#include <vector>

namespace cascade {

/// A pair of point ids (indices into the caller's arrays).
using IdPair = std::pair<std::uint32_t, std::uint32_t>;

/// The broad phase behind a query.
enum class BroadPhase {
  kUniform,     ///< one uniform grid with cells of the largest search distance
  kMultilevel,  ///< a cascade of grids by particle size (for very different radii)
};

/// Which pairs to find.
struct NeighborQuery {
  BroadPhase method = BroadPhase::kUniform;
  /// Without radii: pairs with |x_i - x_j| <= radius + margin.
  double radius = 0.0;
  /// With radii: pairs with |x_i - x_j| <= r_i + r_j + margin.
  double margin = 0.0;
  /// Periodic cube [0, L)^3 with minimum-image distances; absent: open space.
  std::optional<double> periodic_length;
  /// false: the same pairs (i < j) in the order the grid finds them — fixed by the points, not
  /// the thread count — without the sort by (i, j) (uniform grid only; the multilevel grid's
  /// pairs are always sorted).
  bool sorted = true;
};

/// Every pair (i, j), i < j, within the query's distance, sorted by (i, j). `r` is either empty
/// (no radii) or holds one radius per point. Throws cascade::Error on an invalid query (for
/// example a distance above half the periodic length).
[[nodiscard]] std::vector<IdPair> neighbor_pairs(std::span<const double> x,
                                                 std::span<const double> y,
                                                 std::span<const double> z,
                                                 std::span<const double> r,
                                                 const NeighborQuery& query);

/// neighbor_pairs for a caller that searches again and again (the Python module): the grid and
/// every buffer are kept from one search to the next, so a repeated search of a similar size
/// allocates nothing. The pairs are valid until the next search. Not for concurrent use.
class NeighborSearch {
 public:
  NeighborSearch();
  ~NeighborSearch();
  NeighborSearch(NeighborSearch&&) noexcept;
  NeighborSearch& operator=(NeighborSearch&&) noexcept;
  std::span<const IdPair> pairs(std::span<const double> x, std::span<const double> y, std::span<const double> z,
                                std::span<const double> r, const NeighborQuery& query);
  /// The same search in two parts, for a caller with storage of its own (a NumPy array): find()
  /// returns the number of pairs, write() puts them there as i, j, i, j, … (2 × count values),
  /// in the query's order — in one parallel pass, without a copy of its own.
  std::size_t find(std::span<const double> x, std::span<const double> y, std::span<const double> z,
                   std::span<const double> r, const NeighborQuery& query);
  void write(std::span<std::int64_t> out);

 private:
  struct Buffers;
  std::unique_ptr<Buffers> b_;
};

}  // namespace cascade
