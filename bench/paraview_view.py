"""ParaView's way to the first volume picture of a file, for bench/bench_editor.sh: pvpython opens
the XDMF that WriteHDF5 wrote beside lwfa.h5, shows it as a Volume (ParaView's defaults: the
first point array, its default colour map), renders once and saves the picture.

Usage: pvpython paraview_view.py FILE.xdmf OUT.png   (under the Xvfb the bench started)
"""
import sys

import paraview.simple as pvs


def main():
    reader = pvs.OpenDataFile(sys.argv[1])
    view = pvs.GetActiveViewOrCreate("RenderView")
    view.ViewSize = [1400, 860]
    display = pvs.Show(reader, view)
    display.SetRepresentationType("Volume")
    view.ResetCamera()
    pvs.Render(view)
    pvs.SaveScreenshot(sys.argv[2], view, ImageResolution=[1400, 860])


if __name__ == "__main__":
    main()
