#include "cascade/io/points_csv.hpp"

#include "csv_text.hpp"

namespace cascade {

using csv::blank;
using csv::quoted;
using csv::split;
using csv::trim;

PointSet parse_points_csv(std::string_view text, std::string_view name) {
  PointSet points;
  csv::Lines lines(text);
  auto next_line = [&](std::string_view& line) { return lines.next(line); };

  std::string_view line;
  if (!next_line(line)) throw input_error(name, 1, "empty file: expected a header 'x,y,z' or 'x,y,z,r'");
  if (line.size() >= 3 && line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);  // UTF-8 BOM
  std::string_view fields[5];
  const int header_fields = split(line, fields, 4);
  const bool xyz = header_fields >= 3 && fields[0] == "x" && fields[1] == "y" && fields[2] == "z";
  if (!xyz || header_fields > 4 || (header_fields == 4 && fields[3] != "r"))
    throw input_error(name, lines.number(),
                      "expected the header 'x,y,z' or 'x,y,z,r', got " + quoted(trim(line)));
  const int columns = header_fields;
  points.radius_column = columns == 4;
  static constexpr const char* kNames[4] = {"x", "y", "z", "r"};

  std::size_t blank_line = 0;  // first blank line seen; an error only if points follow it
  while (next_line(line)) {
    if (blank(line)) {
      if (blank_line == 0) blank_line = lines.number();
      continue;
    }
    if (blank_line != 0) throw input_error(name, blank_line, "blank line between points");
    const int found = split(line, fields, columns);
    if (found != columns)
      throw input_error(name, lines.number(),
                        "expected " + std::to_string(columns) + " columns (" +
                            (columns == 4 ? "x,y,z,r" : "x,y,z") + "), found " +
                            (found > columns ? "more" : std::to_string(found)));
    double v[4] = {};
    for (int c = 0; c < columns; ++c) v[c] = csv::finite_number(fields[c], name, lines.number(), kNames[c]);
    if (columns == 4 && v[3] < 0.0)
      throw input_error(name, lines.number(), "column r: negative radius " + quoted(fields[3]));
    points.x.push_back(v[0]);
    points.y.push_back(v[1]);
    points.z.push_back(v[2]);
    if (columns == 4) points.r.push_back(v[3]);
  }
  if (points.size() == 0) throw input_error(name, lines.number(), "no points after the header");
  return points;
}

PointSet read_points_csv(const std::string& path) {
  return parse_points_csv(csv::read_file(path), path);
}

}  // namespace cascade
