#include "cascade/io/points_csv.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "cascade/core/error.hpp"

namespace cascade {

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

bool blank(std::string_view s) { return trim(s).empty(); }

// Splits `line` at commas into at most `max` fields; returns the number of fields found
// (max + 1 when there are more).
int split(std::string_view line, std::string_view* fields, int max) {
  int count = 0;
  for (;;) {
    const std::size_t comma = line.find(',');
    if (count == max) return max + 1;
    fields[count++] = trim(line.substr(0, comma));
    if (comma == std::string_view::npos) return count;
    line.remove_prefix(comma + 1);
  }
}

std::string quoted(std::string_view s) {
  constexpr std::size_t kShown = 40;
  std::string q = "'";
  q.append(s.substr(0, kShown));
  if (s.size() > kShown) q.append("...");
  return q + "'";
}

}  // namespace

PointSet parse_points_csv(std::string_view text, std::string_view name) {
  PointSet points;
  std::size_t line_no = 0;
  std::size_t pos = 0;
  auto next_line = [&](std::string_view& line) {
    if (pos >= text.size()) return false;
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    return true;
  };

  std::string_view line;
  if (!next_line(line)) throw input_error(name, 1, "empty file: expected a header 'x,y,z' or 'x,y,z,r'");
  if (line.size() >= 3 && line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);  // UTF-8 BOM
  std::string_view fields[5];
  const int header_fields = split(line, fields, 4);
  const bool xyz = header_fields >= 3 && fields[0] == "x" && fields[1] == "y" && fields[2] == "z";
  if (!xyz || header_fields > 4 || (header_fields == 4 && fields[3] != "r"))
    throw input_error(name, line_no,
                      "expected the header 'x,y,z' or 'x,y,z,r', got " + quoted(trim(line)));
  const int columns = header_fields;
  points.radius_column = columns == 4;
  static constexpr const char* kNames[4] = {"x", "y", "z", "r"};

  std::size_t blank_line = 0;  // first blank line seen; an error only if points follow it
  while (next_line(line)) {
    if (blank(line)) {
      if (blank_line == 0) blank_line = line_no;
      continue;
    }
    if (blank_line != 0) throw input_error(name, blank_line, "blank line between points");
    const int found = split(line, fields, columns);
    if (found != columns)
      throw input_error(name, line_no,
                        "expected " + std::to_string(columns) + " columns (" +
                            (columns == 4 ? "x,y,z,r" : "x,y,z") + "), found " +
                            (found > columns ? "more" : std::to_string(found)));
    double v[4] = {};
    for (int c = 0; c < columns; ++c) {
      const std::string_view f = fields[c];
      const char* end = f.data() + f.size();
      const char* begin = f.data();
      if (!f.empty() && *begin == '+') ++begin;  // from_chars rejects a leading '+'
      const auto [ptr, ec] = std::from_chars(begin, end, v[c]);
      if (f.empty() || ec != std::errc{} || ptr != end)
        throw input_error(name, line_no,
                          std::string("column ") + kNames[c] + ": " +
                              (f.empty() ? std::string("missing value") : quoted(f) + " is not a number"));
      if (!std::isfinite(v[c]))
        throw input_error(name, line_no, std::string("column ") + kNames[c] + ": " + quoted(f) +
                                             " is not a finite number");
    }
    if (columns == 4 && v[3] < 0.0)
      throw input_error(name, line_no, "column r: negative radius " + quoted(fields[3]));
    points.x.push_back(v[0]);
    points.y.push_back(v[1]);
    points.z.push_back(v[2]);
    if (columns == 4) points.r.push_back(v[3]);
  }
  if (points.size() == 0) throw input_error(name, line_no, "no points after the header");
  return points;
}

PointSet read_points_csv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open file for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw Error(path + ": read error");
  return parse_points_csv(buffer.str(), path);
}

}  // namespace cascade
