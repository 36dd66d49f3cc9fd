#!/usr/bin/python3
"""Reference for bench_isosurface: VTK's vtkFlyingEdges3D or scikit-image's marching_cubes on the
same float32 array (written by the benchmark as .npy, C order, axis 0 = x). Best of 3 runs of the
extraction only (the array is loaded and wrapped first). Prints one JSON line:
  {"seconds": ..., "triangles": ..., "vertices": ..., "peak_mb": ..., "backend": ...}
Usage: iso_reference.py vtk|skimage FILE.npy ISO SPACING
VTK: normals on, gradients and scalars off; vtkSMPTools' STDThread backend on every core (Debian's
build has no TBB backend; its default is Sequential). The C-order array is handed to VTK as is, so
VTK sees the axes as (z, y, x):
the same surface, mirrored in its axis order, with the same triangle count.
scikit-image: marching_cubes (Lewiner), one thread, normals always computed.
"""
import json
import resource
import sys
import time

import numpy as np


def run_vtk(a, iso, h):
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonCore import vtkSMPTools
    from vtkmodules.vtkCommonDataModel import vtkImageData
    from vtkmodules.vtkFiltersCore import vtkFlyingEdges3D

    # Debian's VTK has the Sequential (default) and STDThread backends: threads on every core.
    vtkSMPTools.SetBackend("STDThread")
    vtkSMPTools.Initialize(0)
    img = vtkImageData()
    img.SetDimensions(a.shape[2], a.shape[1], a.shape[0])
    img.SetSpacing(h, h, h)
    img.GetPointData().SetScalars(numpy_to_vtk(a.ravel(order="C"), deep=0))
    best, out = float("inf"), None
    for _ in range(3):
        fe = vtkFlyingEdges3D()
        fe.SetInputData(img)
        fe.SetValue(0, iso)
        fe.ComputeNormalsOn()
        fe.ComputeGradientsOff()
        fe.ComputeScalarsOff()
        t0 = time.perf_counter()
        fe.Update()
        best = min(best, time.perf_counter() - t0)
        out = fe.GetOutput()
    backend = "vtkSMPTools %s, %d threads" % (vtkSMPTools.GetBackend(), vtkSMPTools.GetEstimatedNumberOfThreads())
    return best, out.GetNumberOfPolys(), out.GetNumberOfPoints(), backend


def run_skimage(a, iso, h):
    from skimage.measure import marching_cubes

    best, tris, verts = float("inf"), 0, 0
    for _ in range(3):
        t0 = time.perf_counter()
        v, f, _, _ = marching_cubes(a, level=iso, spacing=(h, h, h))
        best = min(best, time.perf_counter() - t0)
        tris, verts = len(f), len(v)
        del v, f
    return best, tris, verts, "skimage lewiner"


def main():
    method, path, iso, h = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
    a = np.load(path)
    seconds, tris, verts, backend = (run_vtk if method == "vtk" else run_skimage)(a, iso, h)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(json.dumps({"seconds": seconds, "triangles": tris, "vertices": verts, "peak_mb": peak, "backend": backend}))


if __name__ == "__main__":
    main()
