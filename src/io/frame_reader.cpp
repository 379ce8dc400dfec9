#include "cascade/io/frame_reader.hpp"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include <zlib.h>

#include <cstring>
#include <limits>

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

// The appended data of a binary file (`format="appended"` arrays): raw little-endian values,
// each array a header (UInt32 or UInt64 integers: its byte count; zlib-compressed: blocks,
// block size, the last block's size when partial, each block's compressed size) then its bytes.
// Every size is checked against the file before anything is allocated; a block inflates to at
// most its declared size, which may not exceed what deflate can give (1032 × its bytes).
class AppendedData {
 public:
  AppendedData(const std::string& path, const std::string& text, std::size_t begin, const std::string& file_tag)
      : path_(path), text_(text), begin_(begin) {
    const std::string header = attribute(file_tag, "header_type");
    if (header.empty() || header == "UInt32") word_ = 4;
    else if (header == "UInt64") word_ = 8;
    else throw Error(path + ": header_type \"" + header.substr(0, 30) + "\" is not UInt32 or UInt64");
    const std::string compressor = attribute(file_tag, "compressor");
    if (compressor == "vtkZLibDataCompressor") zlib_ = true;
    else if (!compressor.empty()) throw Error(path + ": compressor \"" + compressor.substr(0, 40) + "\" is not understood (only zlib)");
    if (attribute(file_tag, "byte_order") != "LittleEndian") throw Error(path + ": only LittleEndian binary data is understood");
  }

  /// The values of the array at `offset` of VTK type `type`, as doubles.
  std::vector<double> values(const std::string& name, const std::string& offset_text, const std::string& type) const {
    char* end = nullptr;
    errno = 0;
    const unsigned long long offset = std::strtoull(offset_text.c_str(), &end, 10);
    if (offset_text.empty() || *end != '\0' || errno == ERANGE || offset_text[0] == '-' || offset >= text_.size() - begin_)
      throw Error(path_ + ": DataArray " + name + " has offset \"" + offset_text.substr(0, 30) + "\" outside the appended data");
    std::size_t at = begin_ + offset;
    const std::vector<unsigned char> bytes = zlib_ ? inflate_blocks(name, at) : plain(name, at);
    return convert(name, bytes, type);
  }

 private:
  std::uint64_t word(const std::string& name, std::size_t& at) const {
    if (text_.size() - at < word_) throw Error(path_ + ": DataArray " + name + ": the appended data ends inside a header");
    std::uint64_t v = 0;
    for (std::size_t k = 0; k < word_; ++k) v |= std::uint64_t(static_cast<unsigned char>(text_[at + k])) << (8 * k);
    at += word_;
    return v;
  }
  std::vector<unsigned char> plain(const std::string& name, std::size_t at) const {
    const std::uint64_t bytes = word(name, at);
    if (bytes > text_.size() - at) throw Error(path_ + ": DataArray " + name + " runs past the end of the file");
    return {text_.begin() + static_cast<std::ptrdiff_t>(at), text_.begin() + static_cast<std::ptrdiff_t>(at + bytes)};
  }
  std::vector<unsigned char> inflate_blocks(const std::string& name, std::size_t at) const {
    const std::uint64_t blocks = word(name, at), block = word(name, at), last = word(name, at);
    if (blocks > (text_.size() - at) / word_) throw Error(path_ + ": DataArray " + name + ": more blocks than the file holds");
    std::vector<std::uint64_t> packed(blocks);
    std::uint64_t total = 0;
    for (auto& c : packed) {
      c = word(name, at);
      total += c;
      if (c > text_.size()) throw Error(path_ + ": DataArray " + name + ": a block is larger than the file");
    }
    if (total > text_.size() - at) throw Error(path_ + ": DataArray " + name + " runs past the end of the file");
    if (last > block) throw Error(path_ + ": DataArray " + name + ": its last block is larger than a block");
    std::vector<unsigned char> out;
    for (std::uint64_t b = 0; b < blocks; ++b) {
      const std::uint64_t size = b + 1 == blocks && last != 0 ? last : block;
      if (size / 1032 > packed[b] + 1)
        throw Error(path_ + ": DataArray " + name + ": a block claims more bytes than zlib can inflate it to");
      const std::size_t start = out.size();
      out.resize(start + size);
      uLongf length = static_cast<uLongf>(size);
      const int status = uncompress(out.data() + start, &length, reinterpret_cast<const Bytef*>(text_.data() + at),
                                    static_cast<uLong>(packed[b]));
      if (status != Z_OK || length != size)
        throw Error(path_ + ": DataArray " + name + ": block " + std::to_string(b) + " is not the zlib data it claims to be");
      at += packed[b];
    }
    return out;
  }
  std::vector<double> convert(const std::string& name, const std::vector<unsigned char>& bytes, const std::string& type) const {
    auto as = [&](auto zero) {
      using T = decltype(zero);
      if (bytes.size() % sizeof(T) != 0)
        throw Error(path_ + ": DataArray " + name + " holds " + std::to_string(bytes.size()) + " bytes, not whole " + type + " values");
      std::vector<double> v(bytes.size() / sizeof(T));
      for (std::size_t k = 0; k < v.size(); ++k) {
        T x;
        std::memcpy(&x, bytes.data() + k * sizeof(T), sizeof(T));
        v[k] = static_cast<double>(x);
      }
      return v;
    };
    if (type == "Float64") return as(double{});
    if (type == "Float32") return as(float{});
    if (type == "UInt32") return as(std::uint32_t{});
    if (type == "Int32") return as(std::int32_t{});
    if (type == "Int64") return as(std::int64_t{});
    if (type == "UInt64") return as(std::uint64_t{});
    if (type == "UInt8") return as(std::uint8_t{});
    throw Error(path_ + ": DataArray " + name + " has type \"" + type.substr(0, 30) + "\", not one Cascade writes");
  }

  const std::string& path_;
  const std::string& text_;
  std::size_t begin_;
  std::size_t word_ = 4;
  bool zlib_ = false;
};

Frame read_polydata(const std::string& path, const std::string& text) {
  if (text.find("<VTKFile type=\"PolyData\"") == std::string::npos) throw Error(path + ": not a VTK PolyData file");
  Frame f;
  std::size_t pos = 0;
  std::string section;
  std::map<std::string, std::size_t> cell_components;
  // Binary files: the XML ends where the appended data begins (after its '_').
  std::optional<AppendedData> appended;
  std::size_t xml_end = text.size();
  if (const auto data = text.find("<AppendedData"); data != std::string::npos) {
    const auto underscore = text.find('_', data);
    const auto file_tag = text.find("<VTKFile");
    if (underscore == std::string::npos || file_tag == std::string::npos || file_tag > data)
      throw Error(path + ": AppendedData without its data");
    const auto close = text.find('>', file_tag);
    if (attribute(text.substr(data, text.find('>', data) - data), "encoding") != "raw")
      throw Error(path + ": only raw appended data is understood (encoding=\"raw\")");
    appended.emplace(path, text, underscore + 1, text.substr(file_tag, close - file_tag));
    xml_end = data;
  }
  for (;;) {
    const auto open = text.find('<', pos);
    if (open == std::string::npos || open >= xml_end) break;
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
    std::vector<double> values;
    if (attribute(tag, "format") == "appended") {
      if (!appended) throw Error(path + ": DataArray " + name + " is appended, but the file has no AppendedData");
      values = appended->values(name, attribute(tag, "offset"), attribute(tag, "type"));
    } else if (const std::string format = attribute(tag, "format"); !format.empty() && format != "ascii") {
      throw Error(path + ": DataArray " + name + " has format \"" + format.substr(0, 30) + "\" (ascii or appended are understood)");
    } else {
      const auto end = text.find("</DataArray>", pos);
      if (end == std::string::npos || end > xml_end) throw Error(path + ": unterminated DataArray " + name);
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
    }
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
