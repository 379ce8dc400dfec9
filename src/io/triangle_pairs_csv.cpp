#include "cascade/io/triangle_pairs_csv.hpp"

#include <array>
#include <cstdio>
#include <fstream>
#include <vector>

#include "csv_text.hpp"

namespace cascade {

namespace {
constexpr int kColumns = 18;

std::array<std::string, kColumns> column_names() {
  std::array<std::string, kColumns> n;
  for (int c = 0; c < kColumns; ++c)
    n[c] = std::string(1, c < 9 ? 'p' : 'q') + std::to_string(c % 9 / 3 + 1) + "xyz"[c % 3];
  return n;
}
}  // namespace

TrianglePairSet parse_triangle_pairs_csv(std::string_view text, std::string_view name) {
  static const auto kNames = column_names();
  csv::Lines lines(text);
  std::vector<narrowphase::Triangle> a, b;
  std::string_view line;
  std::string_view fields[kColumns + 1];
  bool first = true;
  while (lines.next(line)) {
    if (first && line.size() >= 3 && line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);
    if (csv::blank(line)) continue;
    const int found = csv::split(line, fields, kColumns);
    if (found != kColumns)
      throw input_error(name, lines.number(),
                        "expected 18 columns (p1x,p1y,p1z,...,q3z: two triangles), found " +
                            (found > kColumns ? std::string("more") : std::to_string(found)));
    if (first) {
      first = false;
      bool header = true;
      for (int c = 0; c < kColumns; ++c) header = header && fields[c] == kNames[c];
      if (header) continue;
    }
    narrowphase::Triangle t[2];
    for (int c = 0; c < kColumns; ++c)
      t[c / 9].v[c % 9 / 3][c % 3] = csv::finite_number(fields[c], name, lines.number(), kNames[c]);
    a.push_back(t[0]);
    b.push_back(t[1]);
  }
  if (a.empty()) throw input_error(name, lines.number(), "no triangle pairs");
  TrianglePairSet set;
  set.a.resize(a.size());
  set.b.resize(b.size());
  for (std::size_t i = 0; i < a.size(); ++i) set.a.set(i, a[i]), set.b.set(i, b[i]);
  return set;
}

TrianglePairSet read_triangle_pairs_csv(const std::string& path) {
  return parse_triangle_pairs_csv(csv::read_file(path), path);
}

void write_distances_csv(const std::string& path, const narrowphase::DistanceSoA& d, std::size_t n) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error(path + ": cannot open file for writing");
  std::string buffer = "dist,px,py,pz,qx,qy,qz\n";
  char number[32];
  for (std::size_t i = 0; i < n; ++i) {
    const double v[7] = {d.distance[i], d.px[i], d.py[i], d.pz[i], d.qx[i], d.qy[i], d.qz[i]};
    for (int c = 0; c < 7; ++c) {
      const int len = std::snprintf(number, sizeof number, "%.17g", v[c]);
      buffer.append(number, static_cast<std::size_t>(len));
      buffer.push_back(c == 6 ? '\n' : ',');
    }
    if (buffer.size() > (1u << 16)) out.write(buffer.data(), static_cast<std::streamsize>(buffer.size())), buffer.clear();
  }
  out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
  if (!out) throw Error(path + ": write error");
}

}  // namespace cascade
