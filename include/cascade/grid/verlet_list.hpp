#pragma once
/// \file A Verlet neighbour list built from the uniform grid: every particle's partners within
/// cutoff + skin, kept for as long as no particle has moved more than half the skin (LAMMPS'
/// rule), so that the 27-cell scan runs once per rebuild instead of once per step. Directed
/// (each pair in both directions, so an owner-computes force loop needs no atomics), in CSR
/// form by grid slot, partners in the grid's stencil order: a NeighborList (build_full) and the
/// positions it was built from.

#include <cstdint>
#include <span>
#include <vector>

#include "cascade/core/aligned_vector.hpp"
#include "cascade/grid/neighbor_list.hpp"
#include "cascade/grid/uniform_grid.hpp"

namespace cascade {

class VerletList {
 public:
  /// Lists the pairs of `grid` within `reach` = cutoff + skin and remembers the grid's sorted
  /// positions as the reference for moved(). Allocates only when the list outgrows its capacity.
  void build(const UniformGrid& grid, double reach);

  /// Partners of slot i.
  [[nodiscard]] std::span<const std::uint32_t> neighbors(std::size_t i) const { return list_.row(i); }
  [[nodiscard]] const std::uint32_t* begin() const { return list_.begin(); }
  [[nodiscard]] const std::uint32_t* index() const { return list_.index(); }
  [[nodiscard]] std::size_t size() const { return list_.size(); }
  [[nodiscard]] std::size_t entries() const { return list_.entries(); }
  [[nodiscard]] const NeighborList& list() const { return list_; }

  /// Whether some particle moved more than `half_skin` from its position at the last build
  /// (x, y, z indexed by slot; `period` > 0 on periodic axes for the minimum image).
  [[nodiscard]] bool moved(const double* x, const double* y, const double* z, double half_skin,
                           const double period[3]) const;

  [[nodiscard]] std::size_t memory_bytes() const;

  /// Positions (by slot) at the last build: with them a restored run rebuilds the same list.
  [[nodiscard]] std::span<const double> reference(int axis) const {
    const AlignedVector<double>& r = axis == 0 ? x0_ : axis == 1 ? y0_ : z0_;
    return {r.data(), size()};
  }

  /// The partner array is readable this many entries past its end (SIMD loads of a tail).
  static constexpr std::size_t kPadding = NeighborList::kPadding;

 private:
  NeighborList list_;
  AlignedVector<double> x0_, y0_, z0_;
};

}  // namespace cascade
