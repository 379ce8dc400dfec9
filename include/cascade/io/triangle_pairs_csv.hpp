#pragma once
/// \file Triangle pairs as CSV, for `cascade bench narrowphase --pairs/--dump`: one pair a line,
/// `p1x,p1y,p1z,p2x,p2y,p2z,p3x,p3y,p3z,q1x,…,q3z` (the vertices of the first triangle, then
/// of the second), after an optional header line naming the columns; distances out as
/// `dist,px,py,pz,qx,qy,qz`.

#include <string>
#include <string_view>

#include "cascade/narrowphase/triangle_distance.hpp"

namespace cascade {

struct TrianglePairSet {
  narrowphase::TriangleSoA a, b;
  [[nodiscard]] std::size_t size() const { return a.size(); }
};

/// Parses CSV text; errors read "NAME:LINE: ..." (wrong column count, a non-number, NaN or
/// infinity, no pairs).
[[nodiscard]] TrianglePairSet parse_triangle_pairs_csv(std::string_view text, std::string_view name);
[[nodiscard]] TrianglePairSet read_triangle_pairs_csv(const std::string& path);

/// Writes the header `dist,px,py,pz,qx,qy,qz` and the first n answers, full precision.
void write_distances_csv(const std::string& path, const narrowphase::DistanceSoA& d, std::size_t n);

}  // namespace cascade
