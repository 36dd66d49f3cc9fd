"""ParaView's volume rendering (paraview.simple, as a user would: 'Volume' representation, default
mapper settings) of the array and scene bench_volume_render exports.

Usage: xvfb-run -a pvbatch paraview_volume.py DIR   (Debian's ParaView has no offscreen/EGL build)
DIR holds field.raw (float32, x fastest) and scene.json (lengths in um). Prints one JSON line:
first_s (reader set-up + read + first render + capture), frame_s (one frame after an azimuth
rotation); writes DIR/paraview.rgba (8-bit RGBA, top row first).
"""
import json
import sys
import time

import numpy as np
import paraview.simple
from paraview.simple import (ColorBy, GetColorTransferFunction, GetOpacityTransferFunction,
                             GetActiveViewOrCreate, ImageReader, Render, Show)
from paraview.vtk.util import numpy_support
from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter


def main():
    d = sys.argv[1]
    s = json.load(open(f"{d}/scene.json"))
    nx, ny, nz = s["dims"]
    w, h = s["width"], s["height"]
    # Our camera, not the one paraview.simple's first Render() would fit to the data.
    paraview.simple._DisableFirstRenderCameraReset()
    t0 = time.perf_counter()
    reader = ImageReader(FileNames=[f"{d}/field.raw"])
    reader.DataScalarType = "float"
    reader.DataByteOrder = "LittleEndian"
    reader.DataExtent = [0, nx - 1, 0, ny - 1, 0, nz - 1]
    reader.DataSpacing = s["spacing_um"]
    reader.DataOrigin = s["origin_um"]
    view = GetActiveViewOrCreate("RenderView")
    view.ViewSize = [w, h]
    view.OrientationAxesVisibility = 0
    try:
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass
    view.Background = [0.0, 0.0, 0.0]
    disp = Show(reader, view)
    disp.SetRepresentationType("Volume")
    ColorBy(disp, ("POINTS", "ImageFile"))
    lut = GetColorTransferFunction("ImageFile")
    lut.AutomaticRescaleRangeMode = "Never"
    lut.RGBPoints = [x for v, r, g, b, a in s["points"] for x in (v, r, g, b)]
    pwf = GetOpacityTransferFunction("ImageFile")
    pwf.Points = [x for v, r, g, b, a in s["points"] for x in (v, a, 0.5, 0.0)]
    disp.ScalarOpacityUnitDistance = s["reference_length_um"]
    view.CameraPosition = s["eye_um"]
    view.CameraFocalPoint = s["target_um"]
    view.CameraViewUp = s["up"]
    view.CameraViewAngle = s["fov_deg"]

    def grab():
        f = vtkWindowToImageFilter()
        f.SetInput(view.GetRenderWindow())
        f.ReadFrontBufferOff()
        f.Update()
        a = numpy_support.vtk_to_numpy(f.GetOutput().GetPointData().GetScalars())
        c = a.shape[1] if a.ndim == 2 else 1
        a = a.reshape(h, w, c)[::-1]
        out = np.full((h, w, 4), 255, np.uint8)
        out[:, :, :3] = a[:, :, :3]
        return out

    Render(view)
    pixels = grab()
    first_s = time.perf_counter() - t0
    view.GetActiveCamera().Azimuth(s["orbit_deg"])
    t1 = time.perf_counter()
    Render(view)
    grab()
    frame_s = time.perf_counter() - t1
    pixels.tofile(f"{d}/paraview.rgba")
    print(json.dumps({"first_s": first_s, "frame_s": frame_s}))


if __name__ == "__main__":
    main()
