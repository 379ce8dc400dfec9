#pragma once
/// \file Point sets as CSV: a header `x,y,z` or `x,y,z,r`, then one point per line. The id of a
/// point is its row number counted from 0 (the first line after the header).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace cascade {

/// Points in structure-of-arrays form; `r` is empty when the file has no radius column.
struct PointSet {
  std::vector<double> x, y, z, r;
  [[nodiscard]] std::size_t size() const { return x.size(); }
  [[nodiscard]] bool has_radius() const { return radius_column; }
  bool radius_column = false;  ///< the header had an `r` column
};

/// Parses CSV text; `name` (usually the path) prefixes every error message ("NAME:LINE: ...").
/// Throws cascade::Error for a wrong header, a missing or extra column, a non-number, NaN or
/// infinity, a negative radius, a blank line between points, or no points at all.
[[nodiscard]] PointSet parse_points_csv(std::string_view text, std::string_view name);

/// Reads and parses a CSV file; throws cascade::Error if it cannot be read or is malformed.
[[nodiscard]] PointSet read_points_csv(const std::string& path);

}  // namespace cascade
