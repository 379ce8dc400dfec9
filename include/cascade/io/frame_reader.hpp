#pragma once
/// \file Reads back the frames `cascade run` writes (VTK XML PolyData, ASCII, and the .pvd
/// series), for `cascade render` and the tests. Only the subset Cascade writes is understood.

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace cascade {

struct Frame {
  std::size_t points = 0;
  std::vector<double> position;                            ///< 3 per point
  std::map<std::string, std::vector<double>> point_data;   ///< by name; vectors flattened
  std::map<std::string, std::vector<double>> cell_data;    ///< mesh frames: per triangle
  std::vector<std::array<std::uint32_t, 3>> triangles;     ///< mesh frames (Polys)
  [[nodiscard]] bool has(const std::string& name) const { return point_data.count(name) > 0; }
};

/// Throws cascade::Error naming the file when it is missing or not a frame Cascade wrote. A
/// .pvtp (a frame of several processes) gives its pieces joined, in piece order.
[[nodiscard]] Frame read_frame_vtp(const std::string& path);

/// The (time, file) entries of a particles.pvd, in order.
[[nodiscard]] std::vector<std::pair<double, std::string>> read_pvd(const std::string& path);

}  // namespace cascade
