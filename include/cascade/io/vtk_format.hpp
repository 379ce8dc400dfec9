#pragma once
/// \file How VTK XML files are written: `[output] format` (docs/output.md).

namespace cascade {

/// binary: every array appended after the XML as raw little-endian bytes, zlib-compressed in
/// blocks (VTK's vtkZLibDataCompressor layout, what ParaView reads); positions as Float64,
/// the other floating-point fields as Float32. ascii: every value as text inside its
/// DataArray (positions to 17 digits, the fields to 9), as the frames were before.
enum class VtkFormat { binary, ascii };

}  // namespace cascade
