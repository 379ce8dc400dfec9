"""Reads a run's frames without ParaView or Jupyter: the particles.pvd series of an output
folder (.vtp frames, or .pvtp frames in pieces from several processes) through VTK's own
readers (Debian's python3-vtk9), as NumPy arrays; prints per frame the time, the particle
count, the mean height and the largest speed.

    python3 examples/python/read_frames.py OUTPUT_DIR
"""

import argparse
import os
import xml.etree.ElementTree as ET

import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLPPolyDataReader, vtkXMLPolyDataReader


def frames(folder, series="particles.pvd"):
    """(time, path) of every frame the series names, in order."""
    root = ET.parse(os.path.join(folder, series)).getroot()
    for d in root.iter("DataSet"):
        yield float(d.get("timestep")), os.path.join(folder, d.get("file"))


def read(path):
    """Positions (n, 3) and every point array of one frame."""
    reader = vtkXMLPPolyDataReader() if path.endswith(".pvtp") else vtkXMLPolyDataReader()
    reader.SetFileName(path)
    reader.Update()
    data = reader.GetOutput()
    points = vtk_to_numpy(data.GetPoints().GetData()) if data.GetPoints() else np.zeros((0, 3))
    arrays = {data.GetPointData().GetArrayName(k): vtk_to_numpy(data.GetPointData().GetArray(k))
              for k in range(data.GetPointData().GetNumberOfArrays())}
    return points, arrays


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder")
    args = parser.parse_args()
    print(f"{'time [s]':>10} {'particles':>9} {'mean z [m]':>11} {'max speed [m/s]':>15}")
    for time, path in frames(args.folder):
        points, arrays = read(path)
        v = arrays.get("velocity", np.zeros((len(points), 3)))
        speed = np.linalg.norm(v, axis=1).max() if len(v) else 0.0
        mean_z = points[:, 2].mean() if len(points) else float("nan")
        print(f"{time:10.4g} {len(points):9d} {mean_z:11.4g} {speed:15.4g}")


if __name__ == "__main__":
    main()
