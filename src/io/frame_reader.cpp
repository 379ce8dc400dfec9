#include "cascade/io/frame_reader.hpp"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cascade/core/error.hpp"

namespace cascade {

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string attribute(const std::string& tag, const std::string& name) {
  const std::string key = name + "=\"";
  const auto at = tag.find(key);
  if (at == std::string::npos) return "";
  const auto end = tag.find('"', at + key.size());
  return tag.substr(at + key.size(), end - at - key.size());
}

Frame read_polydata(const std::string& path, const std::string& text);

// A .pvtp (several processes' frame): its pieces, read and joined in order. Only sphere
// frames come in pieces (points and point data; no triangles).
Frame read_pieces(const std::string& path, const std::string& text) {
  Frame f;
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  std::size_t pos = 0, pieces = 0;
  while ((pos = text.find("<Piece", pos)) != std::string::npos) {
    const auto close = text.find('>', pos);
    if (close == std::string::npos) throw Error(path + ": truncated XML");
    const std::string source = attribute(text.substr(pos, close - pos), "Source");
    pos = close;
    if (source.empty() || source.front() == '/' || source.find("..") != std::string::npos)
      throw Error(path + ": a Piece's Source \"" + source.substr(0, 60) + "\" is not a file beside it");
    const std::string file = (dir / source).string();
    const Frame piece = read_polydata(file, slurp(file));  // a piece is never an index itself
    if (!piece.triangles.empty()) throw Error(path + ": piece " + source + " holds triangles (only sphere frames come in pieces)");
    if (pieces++ > 0 && piece.point_data.size() != f.point_data.size())
      throw Error(path + ": piece " + source + " holds other arrays than the first piece");
    f.points += piece.points;
    f.position.insert(f.position.end(), piece.position.begin(), piece.position.end());
    for (const auto& [name, values] : piece.point_data) {
      if (pieces > 1 && !f.has(name)) throw Error(path + ": piece " + source + " holds other arrays than the first piece");
      std::vector<double>& all = f.point_data[name];
      all.insert(all.end(), values.begin(), values.end());
    }
  }
  if (pieces == 0) throw Error(path + ": no pieces");
  return f;
}

}  // namespace

Frame read_frame_vtp(const std::string& path) {
  const std::string text = slurp(path);
  if (text.find("<VTKFile type=\"PPolyData\"") != std::string::npos) return read_pieces(path, text);
  return read_polydata(path, text);
}

namespace {

Frame read_polydata(const std::string& path, const std::string& text) {
  if (text.find("<VTKFile type=\"PolyData\"") == std::string::npos) throw Error(path + ": not a VTK PolyData file");
  Frame f;
  std::size_t pos = 0;
  std::string section;
  std::map<std::string, std::size_t> cell_components;
  for (;;) {
    const auto open = text.find('<', pos);
    if (open == std::string::npos) break;
    const auto close = text.find('>', open);
    if (close == std::string::npos) throw Error(path + ": truncated XML");
    const std::string tag = text.substr(open + 1, close - open - 1);
    pos = close + 1;
    for (const char* s : {"Points", "PointData", "CellData", "Verts", "Polys"})
      if (tag.rfind(s, 0) == 0 && (tag.size() == std::string(s).size() || tag[std::string(s).size()] == ' ')) section = s;
    if (tag.rfind("Piece", 0) == 0) {
      const std::string count = attribute(tag, "NumberOfPoints");
      char* end = nullptr;
      errno = 0;
      f.points = std::strtoull(count.c_str(), &end, 10);
      if (count.empty() || *end != '\0' || errno == ERANGE || count[0] == '-')
        throw Error(path + ": NumberOfPoints \"" + count.substr(0, 30) + "\" is not a count");
    }
    if (tag.rfind("DataArray", 0) != 0) continue;
    const std::string name = attribute(tag, "Name");
    const auto end = text.find("</DataArray>", pos);
    if (end == std::string::npos) throw Error(path + ": unterminated DataArray " + name);
    std::vector<double> values;
    const char* p = text.c_str() + pos;
    const char* stop = text.c_str() + end;
    while (p < stop) {
      char* next = nullptr;
      const double v = std::strtod(p, &next);
      if (next == p) break;
      values.push_back(v);
      p = next;
    }
    pos = end + 12;
    const std::string comps_text = attribute(tag, "NumberOfComponents");
    const int comps = comps_text.empty() ? 1 : std::atoi(comps_text.c_str());
    if (comps < 1 || comps > 9) throw Error(path + ": DataArray " + name + " has NumberOfComponents \"" + comps_text.substr(0, 30) + "\"");
    const std::size_t per = std::size_t(comps);
    if (section == "PointData" && (values.size() % per != 0 || values.size() / per != f.points))
      throw Error(path + ": point array " + name + " holds " + std::to_string(values.size()) + " values for " +
                    std::to_string(f.points) + " points of " + std::to_string(comps) + " components");
    if (section == "CellData") cell_components[name] = per;
    if (section == "Points" && name == "position") f.position = std::move(values);
    else if (section == "PointData") f.point_data[name] = std::move(values);
    else if (section == "CellData") f.cell_data[name] = std::move(values);
    else if (section == "Polys" && name == "connectivity") {
      if (values.size() % 3 != 0) throw Error(path + ": only triangles are understood");
      for (std::size_t k = 0; k < values.size(); k += 3) {
        std::array<std::uint32_t, 3> t;
        for (std::size_t c = 0; c < 3; ++c) {
          const double v = values[k + c];  // checked before the cast: NaN, -1 or 1e300 would be undefined
          if (!(v >= 0.0 && v < 4294967296.0) || v != std::floor(v))
            throw Error(path + ": connectivity holds " + std::to_string(v) + ", not a point index");
          t[c] = static_cast<std::uint32_t>(v);
        }
        f.triangles.push_back(t);
      }
    } else if (section == "Polys" && name == "offsets") {
      for (std::size_t k = 0; k < values.size(); ++k)
        if (values[k] != 3.0 * double(k + 1)) throw Error(path + ": only triangles are understood (offsets)");
    }
  }
  if (f.position.size() % 3 != 0 || f.position.size() / 3 != f.points)
    throw Error(path + ": the positions do not match NumberOfPoints");
  for (const auto& t : f.triangles)
    for (std::uint32_t v : t)
      if (v >= f.points) throw Error(path + ": a triangle names a point that does not exist");
  if (!f.triangles.empty())
    for (const auto& [name, values] : f.cell_data)
      if (values.size() != f.triangles.size() * cell_components[name])
        throw Error(path + ": cell array " + name + " holds " + std::to_string(values.size()) + " values for " +
                    std::to_string(f.triangles.size()) + " triangles");
  return f;
}

}  // namespace

std::vector<std::pair<double, std::string>> read_pvd(const std::string& path) {
  const std::string text = slurp(path);
  std::vector<std::pair<double, std::string>> out;
  std::size_t pos = 0;
  while ((pos = text.find("<DataSet", pos)) != std::string::npos) {
    const auto close = text.find('>', pos);
    const std::string tag = text.substr(pos, close - pos);
    out.emplace_back(std::strtod(attribute(tag, "timestep").c_str(), nullptr), attribute(tag, "file"));
    pos = close;
  }
  if (out.empty()) throw Error(path + ": no frames in the series");
  return out;
}

}  // namespace cascade
