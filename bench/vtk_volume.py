"""VTK's CPU vtkFixedPointVolumeRayCastMapper on the array and scene bench_volume_render exports.

Usage: xvfb-run -a python3 vtk_volume.py DIR   (DIR holds field.raw: float32, x fastest, and scene.json; lengths in um)
Prints one JSON line: load_s (raw file -> vtkImageData), first_s (load + first render + readback),
frame_s (one frame after an azimuth rotation), samples (ray samples across the box diagonal);
writes DIR/vtk.rgba (8-bit RGBA, top row first). Runs under xvfb-run: Debian's VTK needs an X
display for its render window even though this mapper computes on the CPU.
"""
import json
import sys
import time

import numpy as np
import vtk
from vtk.util import numpy_support


def main():
    d = sys.argv[1]
    s = json.load(open(f"{d}/scene.json"))
    nx, ny, nz = s["dims"]
    w, h = s["width"], s["height"]
    t0 = time.perf_counter()
    arr = np.fromfile(f"{d}/field.raw", dtype=np.float32)
    img = vtk.vtkImageData()
    img.SetDimensions(nx, ny, nz)
    img.SetSpacing(*s["spacing_um"])
    img.SetOrigin(*s["origin_um"])
    scalars = numpy_support.numpy_to_vtk(arr, deep=0, array_type=vtk.VTK_FLOAT)
    scalars.SetName("rho")
    img.GetPointData().SetScalars(scalars)
    load_s = time.perf_counter() - t0

    colour = vtk.vtkColorTransferFunction()
    opacity = vtk.vtkPiecewiseFunction()
    for v, r, g, b, a in s["points"]:
        colour.AddRGBPoint(v, r, g, b)
        opacity.AddPoint(v, a)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(colour)
    prop.SetScalarOpacity(opacity)
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOff()
    prop.SetScalarOpacityUnitDistance(s["reference_length_um"])
    mapper = vtk.vtkFixedPointVolumeRayCastMapper()
    mapper.SetInputData(img)
    mapper.SetAutoAdjustSampleDistances(0)
    mapper.SetSampleDistance(s["sample_distance_um"])
    mapper.SetImageSampleDistance(1.0)
    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    ren = vtk.vtkRenderer()
    ren.SetBackground(0, 0, 0)
    ren.AddVolume(volume)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.AddRenderer(ren)
    win.SetSize(w, h)
    cam = ren.GetActiveCamera()
    cam.SetPosition(*s["eye_um"])
    cam.SetFocalPoint(*s["target_um"])
    cam.SetViewUp(*s["up"])
    cam.SetViewAngle(s["fov_deg"])
    cam.SetClippingRange(s["near_um"], s["far_um"])

    def grab():
        f = vtk.vtkWindowToImageFilter()
        f.SetInput(win)
        f.SetInputBufferTypeToRGBA()
        f.ReadFrontBufferOff()
        f.Update()
        out = f.GetOutput()
        a = numpy_support.vtk_to_numpy(out.GetPointData().GetScalars()).reshape(h, w, 4)
        return np.ascontiguousarray(a[::-1])  # VTK's row 0 is the bottom row

    win.Render()
    pixels = grab()
    first_s = time.perf_counter() - t0
    cam.Azimuth(s["orbit_deg"])
    t1 = time.perf_counter()
    win.Render()
    grab()
    frame_s = time.perf_counter() - t1
    pixels[:, :, 3] = 255
    pixels.astype(np.uint8).tofile(f"{d}/vtk.rgba")
    diag = np.sqrt(sum(((n - 1) * sp) ** 2 for n, sp in zip(s["dims"], s["spacing_um"])))
    print(json.dumps({"load_s": load_s, "first_s": first_s, "frame_s": frame_s,
                      "samples": int(round(diag / s["sample_distance_um"]))}))


if __name__ == "__main__":
    main()
