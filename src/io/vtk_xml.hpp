#pragma once
// Private to src/io: one VTK XML file being written, its arrays as text (ascii) or appended
// after the XML, zlib-compressed (binary). Every writer of frames, walls, contacts and fields
// goes through it, so the two formats stay one choice.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <string>
#include <type_traits>
#include <vector>

#include "cascade/core/parallel.hpp"
#include "cascade/io/vtk_format.hpp"

namespace cascade::io_detail {

/// What an array holds, which fixes its VTK type in each format.
enum class VtkValues {
  position,  ///< Float64 in both formats, 17 digits as text: the bits of the state
  field,     ///< Float32 binary, Float64 to 9 digits as text: velocities, forces, stresses…
  u32,       ///< UInt32 (ids)
  i32,       ///< Int32 (materials, flags)
  i64        ///< Int64 (connectivity, offsets)
};

/// The VTK type name of `values` in `format` (what a .pvtp index declares as well).
const char* vtk_type(VtkValues values, VtkFormat format);

class VtkXmlFile {
 public:
  /// Writes the XML declaration and the VTKFile element of `type` ("PolyData", "ImageData").
  VtkXmlFile(std::FILE* f, VtkFormat format, const char* type);

  [[nodiscard]] std::FILE* file() const { return f_; }
  void text(const char* s) const { std::fputs(s, f_); }

  /// A DataArray of n tuples of `components`; value(i, c) gives component c of tuple i.
  template <class Value>
  void array(VtkValues values, const char* name, int components, std::size_t n, Value&& value) {
    const std::size_t count = n * static_cast<std::size_t>(components);
    if (format_ == VtkFormat::ascii) {
      begin_text_array(values, name, components);
      for (std::size_t i = 0; i < n; ++i) {
        std::fputs("          ", f_);
        for (int c = 0; c < components; ++c) put_text(values, static_cast<double>(value(i, c)));
        std::fputc('\n', f_);
      }
      std::fputs("        </DataArray>\n", f_);
      return;
    }
    switch (values) {
      case VtkValues::position: append<double>(values, name, components, count, value); break;
      case VtkValues::field: append<float>(values, name, components, count, value); break;
      case VtkValues::u32: append<std::uint32_t>(values, name, components, count, value); break;
      case VtkValues::i32: append<std::int32_t>(values, name, components, count, value); break;
      case VtkValues::i64: append<std::int64_t>(values, name, components, count, value); break;
    }
  }

  /// Closes the file's element: the appended data (binary), then </VTKFile>.
  void finish();

 private:
  static constexpr std::size_t kBlockBytes = std::size_t{1} << 18;  ///< see vtk_xml.cpp

  // The array in VTK's compressed layout: its blocks filled and compressed by the workers, each
  // with its own scratch (no serial pass over the values, no copy of the whole array). The first
  // block decides how the others are packed: a floating-point array it does not shrink by a
  // fifth is noise in its low bytes, and its other blocks are stored (zlib level 0).
  template <class T, class Value>
  void append(VtkValues values, const char* name, int components, std::size_t count, Value& value) {
    static_assert(kBlockBytes % sizeof(T) == 0);
    constexpr std::size_t kPerBlock = kBlockBytes / sizeof(T);
    const std::size_t blocks = (count + kPerBlock - 1) / kPerBlock, per = static_cast<std::size_t>(components);
    std::vector<std::vector<unsigned char>> packed(blocks);
    std::vector<int> status(blocks, 0);  // no exception may leave a worker thread
    Packing packing = values == VtkValues::position || values == VtkValues::field ? Packing::entropy : Packing::matches;
    auto pack = [&](std::size_t b, std::vector<T>& scratch) {
      const std::size_t first = b * kPerBlock, size = std::min(kPerBlock, count - first);
      std::size_t i = first / per;
      int c = static_cast<int>(first % per);
      for (std::size_t k = 0; k < size; ++k) {
        scratch[k] = static_cast<T>(value(i, c));
        if (++c == components) c = 0, ++i;
      }
      status[b] = deflate_block(scratch.data(), size * sizeof(T), packed[b], packing);
      return size * sizeof(T);
    };
    if (blocks > 0) {
      std::vector<T> scratch(std::min(kPerBlock, count));
      const std::size_t bytes = pack(0, scratch);
      if (packing == Packing::entropy && 5 * packed[0].size() > 4 * bytes) packing = Packing::stored;
    }
    parallel_for(blocks > 0 ? blocks - 1 : 0, [&](std::size_t begin, std::size_t end, int) {
      std::vector<T> scratch(std::min(kPerBlock, count));
      for (std::size_t b = begin; b < end; ++b) pack(b + 1, scratch);
    }, 1);
    add_array(values, name, components, count * sizeof(T), std::move(packed), status);
  }
  /// How a block is deflated: level 1 with matches (integers), Huffman codes only (floats), or
  /// stored as it is (floats whose first block did not shrink).
  enum class Packing { matches, entropy, stored };
  static int deflate_block(const void* in, std::size_t bytes, std::vector<unsigned char>& out, Packing packing);
  void add_array(VtkValues values, const char* name, int components, std::size_t bytes,
                 std::vector<std::vector<unsigned char>> packed, const std::vector<int>& status);
  void begin_text_array(VtkValues values, const char* name, int components) const;
  void put_text(VtkValues values, double v) const;

  std::FILE* f_;
  VtkFormat format_;
  std::vector<std::vector<unsigned char>> appended_;  ///< every appended array so far: headers and blocks
  std::size_t appended_bytes_ = 0;
};

}  // namespace cascade::io_detail
