#pragma once
/// \file Axis-aligned boxes binned into the cells of a uniform grid they overlap: the cell of a
/// point then lists every box that can hold it, in one lookup, however large or small the boxes
/// are. The sphere–mesh contacts bin each triangle's box grown by the reach of a contact (the
/// largest sphere radius plus the mesh's margin): a sphere's centre cell lists every triangle
/// it may touch — a drum's long mantle triangles, a hopper's cone or an STL of 10^5 small ones.
/// Built in two passes (counts, then entries in box order); allocates only to grow.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace cascade {

class BoxBins {
 public:
  /// Bins the boxes [min_i, max_i] (structure of arrays) into cubic cells of edge at least
  /// `cell` over their union; the edge grows so that there are at most `max_cells` cells.
  /// Boxes with a non-finite corner are left out.
  void build(std::span<const double> min_x, std::span<const double> min_y, std::span<const double> min_z,
             std::span<const double> max_x, std::span<const double> max_y, std::span<const double> max_z,
             double cell, std::size_t max_cells = std::size_t{1} << 18);

  /// The boxes of the cell that holds (x, y, z), ascending; empty outside every box's cells.
  /// A superset of the boxes that contain the point.
  [[nodiscard]] std::span<const std::uint32_t> at(double x, double y, double z) const;

  [[nodiscard]] std::size_t cell_count() const { return begin_.empty() ? 0 : begin_.size() - 1; }
  [[nodiscard]] std::size_t entries() const { return box_.size(); }
  [[nodiscard]] double cell_edge() const { return edge_; }
  [[nodiscard]] std::size_t memory_bytes() const { return (begin_.capacity() + box_.capacity()) * sizeof(std::uint32_t); }

 private:
  // Cell range [lo, hi] of a box along each axis.
  void range(double lo_x, double lo_y, double lo_z, double hi_x, double hi_y, double hi_z,
             std::array<std::uint32_t, 3>& lo, std::array<std::uint32_t, 3>& hi) const;

  std::array<double, 3> origin_{};
  std::array<std::uint32_t, 3> dims_{};
  double edge_ = 0, inv_edge_ = 0;
  std::vector<std::uint32_t> begin_, box_;
};

}  // namespace cascade
