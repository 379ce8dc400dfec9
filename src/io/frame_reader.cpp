#include "cascade/io/frame_reader.hpp"

#include <cstdlib>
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

}  // namespace

Frame read_frame_vtp(const std::string& path) {
  const std::string text = slurp(path);
  if (text.find("<VTKFile type=\"PolyData\"") == std::string::npos) throw Error(path + ": not a VTK PolyData file");
  Frame f;
  std::size_t pos = 0;
  std::string section;
  for (;;) {
    const auto open = text.find('<', pos);
    if (open == std::string::npos) break;
    const auto close = text.find('>', open);
    if (close == std::string::npos) throw Error(path + ": truncated XML");
    const std::string tag = text.substr(open + 1, close - open - 1);
    pos = close + 1;
    for (const char* s : {"Points", "PointData", "CellData", "Verts", "Polys"})
      if (tag.rfind(s, 0) == 0 && (tag.size() == std::string(s).size() || tag[std::string(s).size()] == ' ')) section = s;
    if (tag.rfind("Piece", 0) == 0) f.points = std::strtoull(attribute(tag, "NumberOfPoints").c_str(), nullptr, 10);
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
    if (section == "Points" && name == "position") f.position = std::move(values);
    else if (section == "PointData") f.point_data[name] = std::move(values);
    else if (section == "CellData") f.cell_data[name] = std::move(values);
    else if (section == "Polys" && name == "connectivity") {
      if (values.size() % 3 != 0) throw Error(path + ": only triangles are understood");
      for (std::size_t k = 0; k < values.size(); k += 3)
        f.triangles.push_back({static_cast<std::uint32_t>(values[k]), static_cast<std::uint32_t>(values[k + 1]),
                               static_cast<std::uint32_t>(values[k + 2])});
    }
  }
  if (f.position.size() != 3 * f.points) throw Error(path + ": the positions do not match NumberOfPoints");
  for (const auto& t : f.triangles)
    for (std::uint32_t v : t)
      if (v >= f.points) throw Error(path + ": a triangle names a point that does not exist");
  return f;
}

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
