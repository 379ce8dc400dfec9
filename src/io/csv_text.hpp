#pragma once
/// \file Private helpers of the CSV readers: line splitting, trimming, number parsing with
/// messages that quote the offending field.

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>

#include "cascade/core/error.hpp"

namespace cascade::csv {

inline std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

inline bool blank(std::string_view s) { return trim(s).empty(); }

/// Splits `line` at commas into at most `max` fields; returns the number of fields found
/// (max + 1 when there are more).
inline int split(std::string_view line, std::string_view* fields, int max) {
  int count = 0;
  for (;;) {
    const std::size_t comma = line.find(',');
    if (count == max) return max + 1;
    fields[count++] = trim(line.substr(0, comma));
    if (comma == std::string_view::npos) return count;
    line.remove_prefix(comma + 1);
  }
}

/// The field in quotes, shortened to 40 characters.
inline std::string quoted(std::string_view s) {
  constexpr std::size_t kShown = 40;
  std::string q = "'";
  q.append(s.substr(0, kShown));
  if (s.size() > kShown) q.append("...");
  return q + "'";
}

/// Parses a finite number; otherwise throws "NAME:LINE: column COLUMN: ...".
inline double finite_number(std::string_view f, std::string_view name, std::size_t line,
                            std::string_view column) {
  const char* begin = f.data();
  const char* end = f.data() + f.size();
  if (!f.empty() && *begin == '+') ++begin;  // from_chars rejects a leading '+'
  double v = 0;
  const auto [ptr, ec] = std::from_chars(begin, end, v);
  const std::string where = "column " + std::string(column) + ": ";
  if (f.empty()) throw input_error(name, line, where + "missing value");
  if (ec != std::errc{} || ptr != end) throw input_error(name, line, where + quoted(f) + " is not a number");
  if (!std::isfinite(v)) throw input_error(name, line, where + quoted(f) + " is not a finite number");
  return v;
}

/// Iterates over the lines of a text, counting them from 1.
class Lines {
 public:
  explicit Lines(std::string_view text) : text_(text) {}
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    std::size_t end = text_.find('\n', pos_);
    if (end == std::string_view::npos) end = text_.size();
    line = text_.substr(pos_, end - pos_);
    pos_ = end + 1;
    ++number_;
    return true;
  }
  [[nodiscard]] std::size_t number() const { return number_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t number_ = 0;
};

/// The whole file; throws cascade::Error naming the path if it cannot be read.
inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open file for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw Error(path + ": read error");
  return buffer.str();
}

}  // namespace cascade::csv
