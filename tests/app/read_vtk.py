#!/usr/bin/python3
"""Read a VTK XML file that tiledem wrote and print what it holds as JSON on stdout.

usage: /usr/bin/python3 tests/app/read_vtk.py FILE.vtp
       /usr/bin/python3 tests/app/read_vtk.py FILE.pvd

A .vtp is read with VTK's own vtkXMLPolyDataReader (python3-vtk9), the reader ParaView uses, so a
file that passes here opens in ParaView. Prints points, cell counts, every point, cell and field
data array (all values, flattened) and the polygon connectivity. A .pvd is parsed as XML and each
dataset it lists is read as a .vtp. Exits 1 with a message on stderr when VTK reports an error.
Used by tests/app/test_vtk_writer.cpp.
"""
import json
import os
import sys
import xml.etree.ElementTree as ET

import vtk


class ErrorObserver:
    def __init__(self):
        self.messages = []

    def __call__(self, obj, event):
        self.messages.append(event)


def array_values(a):
    if isinstance(a, vtk.vtkStringArray):
        return {"type": "String", "components": 1,
                "values": [a.GetValue(i) for i in range(a.GetNumberOfValues())]}
    n, k = a.GetNumberOfTuples(), a.GetNumberOfComponents()
    return {"type": a.GetDataTypeAsString(), "components": k,
            "values": [a.GetComponent(i, c) for i in range(n) for c in range(k)]}


def arrays(data):
    return {data.GetAbstractArray(i).GetName(): array_values(data.GetAbstractArray(i))
            for i in range(data.GetNumberOfArrays())}


def read_vtp(path):
    if not os.path.exists(path):
        raise RuntimeError("no such file: " + path)
    errors = ErrorObserver()
    reader = vtk.vtkXMLPolyDataReader()
    reader.AddObserver("ErrorEvent", errors)
    reader.GetExecutive().AddObserver("ErrorEvent", errors)
    reader.SetFileName(path)
    reader.Update()
    if errors.messages or reader.GetErrorCode() != 0:
        raise RuntimeError("VTK could not read " + path)
    out = reader.GetOutput()
    pts = out.GetPoints()
    polys = []
    ids = vtk.vtkIdList()
    cells = out.GetPolys()
    cells.InitTraversal()
    while cells.GetNextCell(ids):
        polys.append([ids.GetId(j) for j in range(ids.GetNumberOfIds())])
    return {
        "points": out.GetNumberOfPoints(),
        "verts": out.GetNumberOfVerts(),
        "polys": out.GetNumberOfPolys(),
        "coordinates": [c for i in range(out.GetNumberOfPoints()) for c in pts.GetPoint(i)] if pts else [],
        "polygons": polys,
        "point_data": arrays(out.GetPointData()),
        "cell_data": arrays(out.GetCellData()),
        "field_data": arrays(out.GetFieldData()),
    }


def read_pvd(path):
    root = ET.parse(path).getroot()
    if root.get("type") != "Collection":
        raise RuntimeError(path + " is not a Collection")
    folder = os.path.dirname(os.path.abspath(path))
    datasets = []
    for ds in root.iter("DataSet"):
        d = read_vtp(os.path.join(folder, ds.get("file")))
        datasets.append({"timestep": float(ds.get("timestep")), "part": int(ds.get("part", "0")),
                         "file": ds.get("file"), "points": d["points"]})
    return {"datasets": datasets}


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    path = sys.argv[1]
    try:
        result = read_pvd(path) if path.endswith(".pvd") else read_vtp(path)
    except (RuntimeError, ET.ParseError, OSError) as e:
        print("read_vtk.py: " + str(e), file=sys.stderr)
        return 1
    json.dump(result, sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
