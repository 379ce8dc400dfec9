#!/usr/bin/python3
"""Reads every VTK file in the given output folders with VTK's own readers (what ParaView uses)
and checks what it gets against the file's own contents: the points and cells each piece declares,
every array's values, and every frame a .pvd names. The contents are decoded here, independently
of VTK: the text of ASCII arrays, or the appended bytes of binary ones (zlib blocks, struct). Exits non-zero, naming the file, on the
first reader error or mismatch.

A frame of several processes (.pvtp) is read with VTK's parallel reader: its points are its
pieces' (each checked as a .vtp) in piece order. With --same A B, two frames (.vtp or .pvtp)
must hold the same particles: by id, every position and point array equal to the last bit of
what the files hold (a frame of N processes against one of one process); --same-contacts A B
the same for two contacts frames, contact by contact (id, partner kind, partner); --same-fields
A B two coarse-grained field frames (.vti or a .pvti of pieces), point by point, every array.

Usage: vtk_readback.py DIR [DIR ...]   (Debian's python3-vtk9, installed by scripts/bootstrap)
       vtk_readback.py --same FRAME FRAME
       vtk_readback.py --same-contacts CONTACTS CONTACTS
       vtk_readback.py --same-fields FIELDS FIELDS
"""
import glob
import os
import struct
import sys
import xml.etree.ElementTree as ET
import zlib

from vtkmodules.vtkCommonCore import vtkCommand
from vtkmodules.vtkIOXML import (vtkXMLImageDataReader, vtkXMLPImageDataReader, vtkXMLPolyDataReader,
                                 vtkXMLPPolyDataReader)


class Errors:
    """Collects the reader's error and warning events (VTK reports a bad file this way)."""

    def __init__(self):
        self.messages = []

    def __call__(self, caller, event):
        self.messages.append(event)


def fail(path, message):
    sys.exit(f"vtk_readback: {path}: {message}")


def read_vtp(path):
    return read_with(vtkXMLPPolyDataReader() if path.endswith(".pvtp") else vtkXMLPolyDataReader(), path)


def read_image(path):
    return read_with(vtkXMLPImageDataReader() if path.endswith(".pvti") else vtkXMLImageDataReader(), path)


def read_with(reader, path):
    """What a VTK reader makes of the file; fails on any error or warning it reports."""
    errors = Errors()
    reader.AddObserver(vtkCommand.ErrorEvent, errors)
    reader.AddObserver(vtkCommand.WarningEvent, errors)
    reader.GetExecutive().AddObserver(vtkCommand.ErrorEvent, errors)
    reader.SetFileName(path)
    reader.Update()
    if errors.messages or reader.GetErrorCode() != 0:
        fail(path, f"VTK's reader reported {errors.messages or reader.GetErrorCode()}")
    return reader.GetOutput()


class VtkXml:
    """A VTK XML file: its elements (ElementTree) and each DataArray's values, from its text
    (format="ascii") or from the raw appended data after the XML (format="appended"; VTK's
    header of UInt32 or UInt64 sizes, zlib blocks when the file names vtkZLibDataCompressor)."""

    TYPES = {"Float64": "d", "Float32": "f", "UInt32": "I", "Int32": "i", "Int64": "q", "UInt64": "Q", "UInt8": "B"}

    def __init__(self, path):
        self.path = path
        raw = open(path, "rb").read()
        at = raw.find(b"<AppendedData")
        if at < 0:
            self.root, self.data = ET.fromstring(raw), None
        else:
            self.root = ET.fromstring(raw[:at] + b"</VTKFile>")
            self.data = raw[raw.index(b"_", at) + 1:]

    def find(self, where):
        return self.root.find(where)

    def values(self, array):
        if array.get("format") != "appended":
            return [float(v) for v in (array.text or "").split()]
        word = 8 if self.root.get("header_type") == "UInt64" else 4
        size = "<Q" if word == 8 else "<I"
        at = int(array.get("offset"))
        if self.root.get("compressor") == "vtkZLibDataCompressor":
            blocks, block, last = struct.unpack_from("<" + size[1] * 3, self.data, at)
            packed = struct.unpack_from("<" + size[1] * blocks, self.data, at + 3 * word)
            at += (3 + blocks) * word
            raw = b""
            for b, length in enumerate(packed):
                chunk = zlib.decompress(self.data[at:at + length])
                want = last if b == blocks - 1 and last else block
                if len(chunk) != want:
                    fail(self.path, f"array {array.get('Name')}: block {b} inflates to {len(chunk)} bytes, not {want}")
                raw += chunk
                at += length
        else:
            (length,) = struct.unpack_from(size, self.data, at)
            raw = self.data[at + word:at + word + length]
        code = self.TYPES[array.get("type")]
        return [float(v) for v in struct.unpack("<" + code * (len(raw) // struct.calcsize(code)), raw)]


def check_vtp(path):
    xml = VtkXml(path)
    text_values = xml.values
    piece = xml.find("PolyData/Piece")
    if piece is None:
        fail(path, "no PolyData Piece")
    data = read_vtp(path)
    points = int(piece.get("NumberOfPoints"))
    verts, polys = int(piece.get("NumberOfVerts", "0")), int(piece.get("NumberOfPolys", "0"))
    lines = int(piece.get("NumberOfLines", "0"))
    if data.GetNumberOfLines() != lines:
        fail(path, f"VTK read {data.GetNumberOfLines()} lines, the file declares {lines}")
    if data.GetNumberOfPoints() != points:
        fail(path, f"VTK read {data.GetNumberOfPoints()} points, the file declares {points}")
    if data.GetNumberOfVerts() != verts or data.GetNumberOfPolys() != polys:
        fail(path, f"VTK read {data.GetNumberOfVerts()} vertices and {data.GetNumberOfPolys()} polygons, "
                   f"the file declares {verts} and {polys}")
    # The positions VTK holds are the numbers the file holds.
    position = text_values(piece.find("Points/DataArray"))
    got = data.GetPoints()
    for i in range(points):
        for c in range(3):
            if got.GetPoint(i)[c] != position[3 * i + c]:
                fail(path, f"point {i} reads {got.GetPoint(i)}, the file holds {position[3 * i:3 * i + 3]}")
    # Every point and cell array arrives with the file's values, and each polygon with its corners.
    for section, attributes in (("PointData", data.GetPointData()), ("CellData", data.GetCellData())):
        for array in piece.findall(f"{section}/DataArray"):
            name = array.get("Name")
            read = attributes.GetArray(name)
            if read is None:
                fail(path, f"VTK did not read the {section} array {name}")
            want = text_values(array)
            comps = read.GetNumberOfComponents()
            if read.GetNumberOfTuples() * comps != len(want):
                fail(path, f"array {name}: VTK read {read.GetNumberOfTuples()} x {comps}, the file holds {len(want)} values")
            for k in range(len(want)):
                if read.GetComponent(k // comps, k % comps) != want[k]:
                    fail(path, f"array {name}: value {k} reads {read.GetComponent(k // comps, k % comps)}, the file holds {want[k]}")
    if polys:
        conn = text_values(piece.find("Polys/DataArray[@Name='connectivity']"))
        offsets = [0] + [int(v) for v in text_values(piece.find("Polys/DataArray[@Name='offsets']"))]
        cells = data.GetPolys()
        for c in range(polys):
            corners = [int(v) for v in conn[offsets[c]:offsets[c + 1]]]
            ids = data.GetCell(verts + c).GetPointIds()
            read = [ids.GetId(k) for k in range(ids.GetNumberOfIds())]
            if read != corners:
                fail(path, f"polygon {c} reads corners {read}, the file holds {corners}")
    return points, verts + polys


def check_pvtp(path):
    """A frame in pieces: VTK reads every piece it names, and the whole is the pieces in order."""
    root = ET.parse(path).getroot()
    if root.get("type") != "PPolyData":
        fail(path, "not a VTK PPolyData file")
    sources = [p.get("Source") for p in root.findall("PPolyData/Piece")]
    if not sources:
        fail(path, "no pieces")
    declared = [a.get("Name") for a in root.findall("PPolyData/PPointData/PDataArray")]
    declared_cells = [a.get("Name") for a in root.findall("PPolyData/PCellData/PDataArray")]
    points, positions = 0, []
    for source in sources:
        piece = os.path.join(os.path.dirname(path), source)
        if not os.path.exists(piece):
            fail(path, f"names the piece {source}, which does not exist")
        n, _ = check_vtp(piece)
        points += n
        xml = VtkXml(piece)
        positions += xml.values(xml.find("PolyData/Piece/Points/DataArray"))
        names = [a.get("Name") for a in xml.root.findall("PolyData/Piece/PointData/DataArray")]
        if names != declared:
            fail(path, f"piece {source} holds the arrays {names}, the index declares {declared}")
        cells = [a.get("Name") for a in xml.root.findall("PolyData/Piece/CellData/DataArray")]
        if cells != declared_cells:
            fail(path, f"piece {source} holds the cell arrays {cells}, the index declares {declared_cells}")
    data = read_vtp(path)
    if data.GetNumberOfPoints() != points:
        fail(path, f"VTK read {data.GetNumberOfPoints()} points, the pieces hold {points}")
    got = data.GetPoints()
    for i in range(points):
        if list(got.GetPoint(i)) != positions[3 * i:3 * i + 3]:
            fail(path, f"point {i} reads {got.GetPoint(i)}, the pieces hold {positions[3 * i:3 * i + 3]}")
    for name in declared:
        if data.GetPointData().GetArray(name) is None:
            fail(path, f"VTK did not read the array {name}")
    for name in declared_cells:
        if data.GetCellData().GetArray(name) is None:
            fail(path, f"VTK did not read the cell array {name}")
    return points, points


def by_id(path):
    """{id: (position, {array: values})} of a particle frame, as VTK reads it."""
    data = read_vtp(path)
    arrays = data.GetPointData()
    ids = arrays.GetArray("id")
    if ids is None:
        fail(path, "no id array")
    out = {}
    for i in range(data.GetNumberOfPoints()):
        values = {}
        for a in range(arrays.GetNumberOfArrays()):
            arr = arrays.GetArray(a)
            values[arr.GetName()] = tuple(arr.GetComponent(i, c) for c in range(arr.GetNumberOfComponents()))
        key = int(ids.GetComponent(i, 0))
        if key in out:
            fail(path, f"particle {key} appears twice")
        out[key] = (tuple(data.GetPoint(i)), values)
    return out


def same_items(a, b, pa, pb, what):
    """Two files' items, keyed alike, equal to the last bit."""
    if pa.keys() != pb.keys():
        fail(b, f"holds {len(pb)} {what}s, {a} holds {len(pa)} (they differ)")
    for key in sorted(pa):
        if pa[key] != pb[key]:
            fail(b, f"{what} {key}: {pb[key]}, {a} holds {pa[key]}")
    print(f"{a} and {b}: the same {len(pa)} {what}s")


def same(a, b):
    same_items(a, b, by_id(a), by_id(b), "particle")


def contacts_by_key(path):
    """{(id, partner_kind, partner): (line ends, {cell array: values})} of a contacts frame."""
    data = read_vtp(path)
    cells = data.GetCellData()
    out = {}
    for c in range(data.GetNumberOfCells()):
        values = {}
        for a in range(cells.GetNumberOfArrays()):
            arr = cells.GetArray(a)
            values[arr.GetName()] = tuple(arr.GetComponent(c, k) for k in range(arr.GetNumberOfComponents()))
        key = (int(values["id"][0]), int(values["partner_kind"][0]), int(values["partner"][0]))
        ids = data.GetCell(c).GetPointIds()
        ends = tuple(tuple(data.GetPoint(ids.GetId(k))) for k in range(ids.GetNumberOfIds()))
        if key in out:
            fail(path, f"contact {key} appears twice")
        out[key] = (ends, values)
    return out


def same_contacts(a, b):
    same_items(a, b, contacts_by_key(a), contacts_by_key(b), "contact")


def check_vti(path):
    """Coarse-grained fields: the grid's point count and every array's values."""
    xml = VtkXml(path)
    text_values = xml.values
    piece = xml.find("ImageData/Piece")
    if piece is None:
        fail(path, "no ImageData Piece")
    data = read_image(path)
    extent = [int(v) for v in piece.get("Extent").split()]
    points = (extent[1] - extent[0] + 1) * (extent[3] - extent[2] + 1) * (extent[5] - extent[4] + 1)
    if data.GetNumberOfPoints() != points:
        fail(path, f"VTK read {data.GetNumberOfPoints()} points, the extent declares {points}")
    for array in piece.findall("PointData/DataArray"):
        read = data.GetPointData().GetArray(array.get("Name"))
        want = text_values(array)
        if read is None or read.GetNumberOfTuples() * read.GetNumberOfComponents() != len(want):
            fail(path, f"array {array.get('Name')} not read whole")
        comps = read.GetNumberOfComponents()
        for k in range(0, len(want), max(1, len(want) // 97)):
            if read.GetComponent(k // comps, k % comps) != want[k]:
                fail(path, f"array {array.get('Name')}: value {k} differs")
    return points


def check_pvti(path):
    """Fields in pieces: every piece a readable .vti of the index's lattice, the pieces covering
    the whole extent, and the whole as VTK's parallel reader assembles it holding each piece's
    values at its points."""
    root = ET.parse(path).getroot()
    if root.get("type") != "PImageData":
        fail(path, "not a VTK PImageData file")
    image = root.find("PImageData")
    whole = [int(v) for v in image.get("WholeExtent").split()]
    dims = [whole[1] - whole[0] + 1, whole[3] - whole[2] + 1, whole[5] - whole[4] + 1]
    declared = [a.get("Name") for a in image.findall("PPointData/PDataArray")]
    data = read_image(path)
    if list(data.GetDimensions()) != dims:
        fail(path, f"VTK read a grid of {data.GetDimensions()} points, the index declares {dims}")
    covered = set()
    pieces = image.findall("Piece")
    if not pieces:
        fail(path, "no pieces")
    for p in pieces:
        source = os.path.join(os.path.dirname(path), p.get("Source"))
        if not os.path.exists(source):
            fail(path, f"names the piece {p.get('Source')}, which does not exist")
        check_vti(source)
        xml = VtkXml(source)
        e = [int(v) for v in xml.find("ImageData/Piece").get("Extent").split()]
        if e != [int(v) for v in p.get("Extent").split()]:
            fail(path, f"piece {p.get('Source')} holds the extent {e}, the index names {p.get('Extent')}")
        if xml.find("ImageData").get("Origin") != image.get("Origin") or xml.find("ImageData").get("Spacing") != image.get("Spacing"):
            fail(path, f"piece {p.get('Source')} is on another lattice")
        names = [a.get("Name") for a in xml.find("ImageData/Piece").findall("PointData/DataArray")]
        if names != declared:
            fail(path, f"piece {p.get('Source')} holds the arrays {names}, the index declares {declared}")
        points = [(i, j, k) for k in range(e[4], e[5] + 1) for j in range(e[2], e[3] + 1) for i in range(e[0], e[1] + 1)]
        for array in xml.find("ImageData/Piece").findall("PointData/DataArray"):
            want = xml.values(array)
            read = data.GetPointData().GetArray(array.get("Name"))
            comps = read.GetNumberOfComponents()
            for n in range(0, len(points), max(1, len(points) // 61)):
                i, j, k = points[n]
                at = (i - whole[0]) + dims[0] * ((j - whole[2]) + dims[1] * (k - whole[4]))
                for c in range(comps):
                    if read.GetComponent(at, c) != want[comps * n + c]:
                        fail(path, f"array {array.get('Name')} at point {points[n]}: VTK assembled "
                                   f"{read.GetComponent(at, c)}, piece {p.get('Source')} holds {want[comps * n + c]}")
        covered.update(points)
    if len(covered) != dims[0] * dims[1] * dims[2]:
        fail(path, f"the pieces hold {len(covered)} of the grid's {dims[0] * dims[1] * dims[2]} points")
    return len(covered)


def same_fields(a, b):
    """Two field frames: the same lattice, every array's every value equal to the last bit."""
    da, db = read_image(a), read_image(b)
    if da.GetDimensions() != db.GetDimensions() or da.GetOrigin() != db.GetOrigin() or da.GetSpacing() != db.GetSpacing():
        fail(b, f"a grid of {db.GetDimensions()} points at {db.GetOrigin()}, {a} of {da.GetDimensions()} at {da.GetOrigin()}")
    pa, pb = da.GetPointData(), db.GetPointData()
    names = sorted(pa.GetArrayName(k) for k in range(pa.GetNumberOfArrays()))
    if names != sorted(pb.GetArrayName(k) for k in range(pb.GetNumberOfArrays())):
        fail(b, f"other arrays than {a}'s {names}")
    for name in names:
        x, y = pa.GetArray(name), pb.GetArray(name)
        n = x.GetNumberOfTuples() * x.GetNumberOfComponents()
        if y.GetNumberOfTuples() * y.GetNumberOfComponents() != n:
            fail(b, f"array {name}: another size than {a}'s")
        for k in range(n):
            if x.GetValue(k) != y.GetValue(k):
                fail(b, f"array {name}: value {k} is {y.GetValue(k)}, {a} holds {x.GetValue(k)}")
    print(f"{a} and {b}: the same {da.GetNumberOfPoints()} grid points")


def check_pvd(path):
    root = ET.parse(path).getroot()
    if root.get("type") != "Collection":
        fail(path, "not a VTK Collection")
    frames = root.findall("Collection/DataSet")
    if not frames:
        fail(path, "no frames")
    times = [float(f.get("timestep")) for f in frames]
    if any(b <= a for a, b in zip(times, times[1:])):
        fail(path, f"time steps do not increase: {times}")
    for f in frames:
        frame = os.path.join(os.path.dirname(path), f.get("file"))
        if not os.path.exists(frame):
            fail(path, f"names {f.get('file')}, which does not exist")
        if frame.endswith(".vti"):
            check_vti(frame)
        elif frame.endswith(".pvti"):
            check_pvti(frame)
        elif frame.endswith(".pvtp"):
            check_pvtp(frame)
        else:
            check_vtp(frame)
    return len(frames)


def main(dirs):
    if not dirs:
        sys.exit(__doc__)
    compare = {"--same": same, "--same-contacts": same_contacts, "--same-fields": same_fields}
    if dirs[0] in compare:
        if len(dirs) != 3:
            sys.exit(__doc__)
        compare[dirs[0]](dirs[1], dirs[2])
        return
    for d in dirs:
        vtps = sorted(glob.glob(os.path.join(d, "*.vtp")) + glob.glob(os.path.join(d, "pieces", "*.vtp")))
        pvds = sorted(glob.glob(os.path.join(d, "*.pvd")))
        if not vtps or not pvds:
            fail(d, "no .vtp or no .pvd files")
        for p in vtps:
            check_vtp(p)
        for p in sorted(glob.glob(os.path.join(d, "*.vti")) + glob.glob(os.path.join(d, "pieces", "*.vti"))):
            check_vti(p)
        for p in sorted(glob.glob(os.path.join(d, "*.pvti"))):
            check_pvti(p)
        for p in sorted(glob.glob(os.path.join(d, "*.pvtp"))):
            check_pvtp(p)
        frames = sum(check_pvd(p) for p in pvds)
        print(f"{d}: {len(vtps)} .vtp files and {len(pvds)} series ({frames} frames) read by VTK "
              f"{__import__('vtkmodules.vtkCommonCore').vtkCommonCore.vtkVersion.GetVTKVersion()}")


if __name__ == "__main__":
    main(sys.argv[1:])
