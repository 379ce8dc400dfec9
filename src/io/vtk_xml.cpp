#include "vtk_xml.hpp"

#include <zlib.h>

#include <algorithm>
#include <cinttypes>
#include <cstring>

#include "cascade/core/error.hpp"

namespace cascade::io_detail {

namespace {

// Blocks compressed independently (VTK's layout allows it; kBlockBytes = 256 KiB): large
// enough that their headers cost nothing, small enough to share among threads. Integer arrays
// (ids, materials, connectivity) repeat and shrink to a fifth with level 1's matching. For
// floating-point arrays matching is wasted (their low bytes never repeat): Huffman codes alone
// take a third of its time for the same size, and a noisy array (velocities of a flowing
// granulate) still shrinks by under a tenth, which does not pay for the time — measured on a
// 10^6-sphere frame, docs/benchmarks.md "Frame writing".

void append_u64(std::vector<unsigned char>& out, std::uint64_t v) {
  unsigned char b[8];
  for (int k = 0; k < 8; ++k) b[k] = static_cast<unsigned char>(v >> (8 * k));  // little-endian on any host
  out.insert(out.end(), b, b + 8);
}

}  // namespace

const char* vtk_type(VtkValues values, VtkFormat format) {
  switch (values) {
    case VtkValues::position: return "Float64";
    case VtkValues::field: return format == VtkFormat::binary ? "Float32" : "Float64";
    case VtkValues::u32: return "UInt32";
    case VtkValues::i32: return "Int32";
    case VtkValues::i64: return "Int64";
  }
  return "Float64";
}

VtkXmlFile::VtkXmlFile(std::FILE* f, VtkFormat format, const char* type) : f_(f), format_(format) {
  std::fprintf(f_, "<?xml version=\"1.0\"?>\n<VTKFile type=\"%s\" version=\"%s\" byte_order=\"LittleEndian\"%s>\n", type,
               format_ == VtkFormat::binary ? "1.0" : "0.1",
               format_ == VtkFormat::binary ? " header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\"" : "");
}

void VtkXmlFile::begin_text_array(VtkValues values, const char* name, int components) const {
  std::fprintf(f_, "        <DataArray type=\"%s\" Name=\"%s\" NumberOfComponents=\"%d\" format=\"ascii\">\n",
               vtk_type(values, format_), name, components);
}

void VtkXmlFile::put_text(VtkValues values, double v) const {
  switch (values) {
    case VtkValues::position: std::fprintf(f_, "%.17g ", v); break;
    case VtkValues::field: std::fprintf(f_, "%.9g ", v); break;
    case VtkValues::u32: std::fprintf(f_, "%" PRIu32 " ", static_cast<std::uint32_t>(v)); break;
    case VtkValues::i32: std::fprintf(f_, "%" PRId32 " ", static_cast<std::int32_t>(v)); break;
    case VtkValues::i64: std::fprintf(f_, "%" PRId64 " ", static_cast<std::int64_t>(v)); break;
  }
}

int VtkXmlFile::deflate_block(const void* in, std::size_t bytes, std::vector<unsigned char>& out, Packing packing) {
  z_stream z{};
  int status = deflateInit2(&z, packing == Packing::stored ? 0 : 1, Z_DEFLATED, 15, 8,
                            packing == Packing::entropy ? Z_HUFFMAN_ONLY : Z_DEFAULT_STRATEGY);
  if (status != Z_OK) return status;
  out.resize(deflateBound(&z, static_cast<uLong>(bytes)));
  z.next_in = static_cast<Bytef*>(const_cast<void*>(in));
  z.avail_in = static_cast<uInt>(bytes);
  z.next_out = out.data();
  z.avail_out = static_cast<uInt>(out.size());
  status = deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  return status == Z_STREAM_END ? Z_OK : status;
}

// One array in VTK's compressed layout: UInt64 header [blocks, block size, size of the last
// block if partial (else 0), each block's compressed size], then the blocks, each a zlib stream.
void VtkXmlFile::add_array(VtkValues values, const char* name, int components, std::size_t bytes,
                           std::vector<std::vector<unsigned char>> packed, const std::vector<int>& status) {
  for (int s : status)
    if (s != Z_OK) throw Error(std::string("zlib could not compress the array ") + name + " (out of memory)");
  std::fprintf(f_, "        <DataArray type=\"%s\" Name=\"%s\" NumberOfComponents=\"%d\" format=\"appended\" offset=\"%zu\"/>\n",
               vtk_type(values, format_), name, components, appended_bytes_);
  std::vector<unsigned char> header;
  append_u64(header, packed.size());
  append_u64(header, kBlockBytes);
  append_u64(header, bytes % kBlockBytes);
  for (const auto& p : packed) append_u64(header, p.size());
  appended_bytes_ += header.size();
  appended_.push_back(std::move(header));
  for (auto& p : packed) {
    appended_bytes_ += p.size();
    appended_.push_back(std::move(p));
  }
}

void VtkXmlFile::finish() {
  if (format_ == VtkFormat::binary) {
    std::fputs("  <AppendedData encoding=\"raw\">\n   _", f_);
    for (const auto& chunk : appended_) std::fwrite(chunk.data(), 1, chunk.size(), f_);
    std::fputs("\n  </AppendedData>\n", f_);
  }
  std::fputs("</VTKFile>\n", f_);
}

}  // namespace cascade::io_detail
