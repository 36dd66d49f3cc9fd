"""Opens an .xdmf with one of ParaView's XDMF readers and prints, as JSON, what ParaView sees.

Run by tests/io/xdmf_test.cpp: pvpython read_xdmf.py FILE READER PROBES
  READER  XDMFReader (XDMF 2 library) or Xdmf3ReaderS (XDMF 3 library)
  PROBES  JSON list of [X, Y, Z] points in ParaView's coordinates (m)
Prints {"reader", "blocks": [{"name", "class", "points", "cells", "bounds", "cell_sizes",
"probes": [{"at", "point", "distance", "values": {array: [components]}}]}]}, where each probe
reports the block's point nearest to it, so the caller checks both positions and values.
"""
import json
import os
import sys

import numpy as np
from paraview import servermanager
import paraview.simple as pvs
from vtkmodules.numpy_interface import dataset_adapter as dsa
from vtkmodules.vtkCommonDataModel import vtkCompositeDataSet, vtkDataObjectTreeIterator


def leaves(data):
    """(name, dataset) for every leaf of a composite dataset, or the dataset itself."""
    if not data.IsA("vtkCompositeDataSet"):
        return [("", data)]
    it = vtkDataObjectTreeIterator()
    it.SetDataSet(data)
    it.VisitOnlyLeavesOn()
    it.InitTraversal()
    out = []
    while not it.IsDoneWithTraversal():
        meta = it.GetCurrentMetaData()
        name = meta.Get(vtkCompositeDataSet.NAME()) if meta.Has(vtkCompositeDataSet.NAME()) else ""
        out.append((name, it.GetCurrentDataObject()))
        it.GoToNextItem()
    return out


def cell_sizes(block):
    """Point count of each cell (only for the few cells of lines; empty for big grids)."""
    if block.GetNumberOfCells() > 100:
        return []
    return [block.GetCell(c).GetNumberOfPoints() for c in range(block.GetNumberOfCells())]


def describe(name, block, probes):
    wrapped = dsa.WrapDataObject(block)
    # GetPoint works for every dataset type (image data has no Points array); our test data is small.
    points = np.array([block.GetPoint(i) for i in range(block.GetNumberOfPoints())], dtype=float).reshape(-1, 3)
    arrays = {key: np.asarray(wrapped.PointData[key], dtype=float).reshape(len(points), -1)
              for key in wrapped.PointData.keys()}
    found = []
    for at in probes:
        d = np.linalg.norm(points - np.asarray(at, dtype=float), axis=1)
        i = int(np.argmin(d))
        found.append({"at": at, "point": points[i].tolist(), "distance": float(d[i]),
                      "values": {key: a[i].tolist() for key, a in arrays.items()}})
    return {"name": name, "class": block.GetClassName(), "points": int(block.GetNumberOfPoints()),
            "cells": int(block.GetNumberOfCells()), "bounds": list(block.GetBounds()),
            "cell_sizes": cell_sizes(block), "probes": found}


def main():
    # Absolute: Xdmf3ReaderS joins a bare file name to the .h5 name without a separator.
    file, reader_name, probes = os.path.abspath(sys.argv[1]), sys.argv[2], json.loads(sys.argv[3])
    # The two readers name their file property differently.
    file_property = {"XDMFReader": "FileNames"}.get(reader_name, "FileName")
    reader = getattr(pvs, reader_name)(**{file_property: [file]})
    reader.UpdatePipeline()
    data = servermanager.Fetch(reader)
    blocks = [describe(n, b, probes) for n, b in leaves(data) if b is not None and b.GetNumberOfPoints() > 0]
    print("XDMF_JSON " + json.dumps({"reader": reader_name, "blocks": blocks}))


if __name__ == "__main__":
    main()
