#!/usr/bin/python3
"""Writes what LIGGGHTS needs to run Cascade's drum: the drum mesh as an ASCII STL, and the
spheres of a Cascade frame (positions, radii, velocities, spins) as a LIGGGHTS data file.

Usage: prepare.py DRUM.obj FRAME.vtp LIGGGHTS_DIR [density]
"""
import os
import sys
import xml.etree.ElementTree as ET


def obj_to_stl(obj, stl):
    vs, fs = [], []
    for line in open(obj):
        t = line.split()
        if t and t[0] == "v":
            vs.append([float(x) for x in t[1:4]])
        elif t and t[0] == "f":
            fs.append([int(x.split("/")[0]) - 1 for x in t[1:4]])
    with open(stl, "w") as f:
        f.write("solid drum\n")
        for a, b, c in fs:
            A, B, C = vs[a], vs[b], vs[c]
            u = [B[i] - A[i] for i in range(3)]
            v = [C[i] - A[i] for i in range(3)]
            n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
            length = sum(x * x for x in n) ** 0.5
            f.write(" facet normal %.9g %.9g %.9g\n  outer loop\n" % tuple(x / length for x in n))
            for P in (A, B, C):
                f.write("   vertex %.17g %.17g %.17g\n" % tuple(P))
            f.write("  endloop\n endfacet\n")
        f.write("endsolid drum\n")


def frame_to_data(vtp, data, density):
    piece = ET.parse(vtp).getroot().find("PolyData/Piece")
    pos = [float(v) for v in piece.find("Points/DataArray").text.split()]
    arrays = {a.get("Name"): a.text.split() for a in piece.findall("PointData/DataArray")}
    n = int(piece.get("NumberOfPoints"))
    ids = [int(v) + 1 for v in arrays["id"]]
    v, w = [float(x) for x in arrays["velocity"]], [float(x) for x in arrays["angular_velocity"]]
    with open(data, "w") as f:
        f.write("LIGGGHTS data file: the spheres of a Cascade frame\n\n%d atoms\n2 atom types\n\n" % n)
        f.write("-0.06 0.06 xlo xhi\n-0.03 0.03 ylo yhi\n-0.06 0.06 zlo zhi\n\nAtoms\n\n")
        for i in range(n):
            f.write("%d 1 %r %s %r %r %r\n" % (ids[i], 2 * float(arrays["radius"][i]), density,
                                                 pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]))
        f.write("\nVelocities\n\n")
        for i in range(n):
            f.write("%d %r %r %r %r %r %r\n" % ((ids[i],) + tuple(v[3 * i:3 * i + 3]) + tuple(w[3 * i:3 * i + 3])))


if __name__ == "__main__":
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    obj_to_stl(sys.argv[1], os.path.join(sys.argv[3], "drum.stl"))
    frame_to_data(sys.argv[2], os.path.join(sys.argv[3], "particles.data"),
                  sys.argv[4] if len(sys.argv) > 4 else "2500")
