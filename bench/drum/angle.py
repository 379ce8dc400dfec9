#!/usr/bin/python3
"""The dynamic angle of repose of a drum turning about y, from frames: Cascade's
particles_NNNNNN.vtp (or .pvtp) or LIGGGHTS dumps (`dump custom ... id radius x y z`).

For each frame between --from and --to [s] the free surface is found in the x-z plane: in
bins of --bin [m] along x over the central --span of the chord, the surface height is the mean
top (z + r) of the --top highest spheres of the bin; a least-squares line through those gives
the angle. Prints the mean and the spread (standard deviation) over the frames.

Usage: angle.py cascade OUTDIR | liggghts DUMPDIR   [--dt 1e-5] [--from 1.5] [--to 3.0]
       [--span 0.06] [--bin 0.005] [--top 3]
"""
import glob
import math
import os
import re
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from vtk_frame import read_piece  # noqa: E402  (bench/vtk_frame.py: ASCII and binary frames)


def cascade_frames(d):
    import xml.etree.ElementTree as ET
    out = []
    for path in glob.glob(os.path.join(d, "particles_*.vtp")) + glob.glob(os.path.join(d, "particles_*.pvtp")):
        step = int(re.search(r"_(\d+)\.p?vtp$", path).group(1))
        files = [path]
        if path.endswith(".pvtp"):
            files = [os.path.join(d, p.get("Source")) for p in ET.parse(path).getroot().findall("PPolyData/Piece")]
        spheres = []
        for f in files:
            piece, values = read_piece(f)
            pos = values(piece.find("Points/DataArray"))
            r = values(piece.find("PointData/DataArray[@Name='radius']"))
            spheres += [(pos[3 * i], pos[3 * i + 2], r[i]) for i in range(len(r))]
        out.append((step, spheres))
    return out


def liggghts_frames(d):
    out = []
    for path in glob.glob(os.path.join(d, "dump.*.txt")):
        step = int(re.search(r"dump\.(\d+)\.txt$", path).group(1))
        lines = open(path).read().split("\n")
        head = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
        cols = lines[head].split()[2:]
        ix, iz, ir = cols.index("x"), cols.index("z"), cols.index("radius")
        spheres = []
        for l in lines[head + 1:]:
            t = l.split()
            if t:
                spheres.append((float(t[ix]), float(t[iz]), float(t[ir])))
        out.append((step, spheres))
    return out


def angle(spheres, span, width, top):
    bins = {}
    for x, z, r in spheres:
        if abs(x) < span / 2:
            bins.setdefault(int(math.floor((x + span / 2) / width)), []).append(z + r)
    pts = []
    for k, tops in bins.items():
        tops.sort(reverse=True)
        if len(tops) >= top:
            pts.append(((k + 0.5) * width - span / 2, sum(tops[:top]) / top))
    n = len(pts)
    mx = sum(p[0] for p in pts) / n
    mz = sum(p[1] for p in pts) / n
    slope = sum((p[0] - mx) * (p[1] - mz) for p in pts) / sum((p[0] - mx) ** 2 for p in pts)
    return math.degrees(math.atan(abs(slope)))


def main(argv):
    if len(argv) < 2 or argv[0] not in ("cascade", "liggghts"):
        sys.exit(__doc__)
    opts = {"--dt": 1e-5, "--from": 1.5, "--to": 3.0, "--span": 0.06, "--bin": 0.005, "--top": 3}
    for k in range(2, len(argv), 2):
        opts[argv[k]] = float(argv[k + 1])
    frames = (cascade_frames if argv[0] == "cascade" else liggghts_frames)(argv[1])
    picked = sorted((s, f) for s, f in frames if opts["--from"] <= s * opts["--dt"] <= opts["--to"] + 1e-12)
    if not picked:
        sys.exit(f"angle.py: no frames between {opts['--from']} and {opts['--to']} s in {argv[1]}")
    angles = [angle(f, opts["--span"], opts["--bin"], int(opts["--top"])) for _, f in picked]
    mean = sum(angles) / len(angles)
    sd = (sum((a - mean) ** 2 for a in angles) / len(angles)) ** 0.5
    print(f"{argv[0]}: dynamic angle of repose {mean:.2f} deg (spread {sd:.2f} deg over {len(angles)} frames, "
          f"t = {picked[0][0] * opts['--dt']:.3g} .. {picked[-1][0] * opts['--dt']:.3g} s)")


if __name__ == "__main__":
    main(sys.argv[1:])
