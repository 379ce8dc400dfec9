"""Reads the arrays of the frames `cascade run` writes, in either [output] format: ASCII, or
binary (arrays appended after the XML, VTK's zlib block layout with UInt64 headers). For the
benchmark scripts, which must not depend on VTK being installed.

    piece, values = read_piece(path)      # piece: the ElementTree <Piece>; values(DataArray) -> [float]
"""
import struct
import xml.etree.ElementTree as ET
import zlib

_TYPES = {"Float64": "d", "Float32": "f", "UInt32": "I", "Int32": "i", "Int64": "q", "UInt64": "Q", "UInt8": "B"}


def read_piece(path):
    raw = open(path, "rb").read()
    at = raw.find(b"<AppendedData")
    root = ET.fromstring(raw if at < 0 else raw[:at] + b"</VTKFile>")
    data = b"" if at < 0 else raw[raw.index(b"_", at) + 1:]
    word = "Q" if root.get("header_type") == "UInt64" else "I"
    size = struct.calcsize(word)

    def values(array):
        if array.get("format") != "appended":
            return [float(v) for v in (array.text or "").split()]
        at = int(array.get("offset"))
        if root.get("compressor") == "vtkZLibDataCompressor":
            blocks = struct.unpack_from("<" + word, data, at)[0]
            packed = struct.unpack_from("<" + word * blocks, data, at + 3 * size)
            at += (3 + blocks) * size
            body = b""
            for length in packed:
                body += zlib.decompress(data[at:at + length])
                at += length
        else:
            length = struct.unpack_from("<" + word, data, at)[0]
            body = data[at + size:at + size + length]
        code = _TYPES[array.get("type")]
        return list(struct.unpack("<" + code * (len(body) // struct.calcsize(code)), body))

    piece = root.find("PolyData/Piece")
    return piece, values
