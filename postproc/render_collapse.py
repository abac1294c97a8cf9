#!/usr/bin/env pvpython
"""MD against SPAM, rendered by ParaView: the collapsing columns of cases/column-md and
cases/column-spam-collapse side by side (MD left, SPAM right) at matching scaled times, one PNG
per time and one composite of all of them.

Run with ParaView's pvpython (5.11), headless under a virtual X server:

    xvfb-run -a pvpython postproc/render_collapse.py out/column-md out/column-spam-collapse -o out/render
    xvfb-run -a pvpython postproc/render_collapse.py out/column-md out/column-spam-collapse \\
        -o out/render --composite docs/collapse_render.png

(Debian 12: scripts/install-paraview.sh provides pvpython and xvfb-run.)

Each run is opened through its particles.pvd and scaled as in postproc/compare_collapse.py
(postproc/collapse_scaling.py): lengths by the column's height H0 at the release, x from the
middle of its first frame, time t* = (t - release) / sqrt(H0 / g). For each requested t* the
frame nearest it is shown (its own t* is in the title). SPAM particles are coloured by `pressure`
(diverging, centred on 0: blue in tension); MD particles by `density` if the frames carry it, else
by their kinetic energy m |v|^2 / 2 (computed from `velocity`). Writes OUT/collapse_tNNN.png per
time (NNN = 100 t*) and OUT/collapse_render.png, all times stacked (or --composite PATH).
"""
import argparse
import math
import os
import pathlib
import sys


sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from headless import hold_x_display  # noqa: E402

_display = hold_x_display()
from collapse_scaling import Column  # noqa: E402

from paraview import servermanager  # noqa: E402
from paraview.simple import (  # noqa: E402
    Calculator, ColorBy, CreateLayout, CreateRenderView, ForceTime, GetColorTransferFunction,
    GetScalarBar, Line, PVDReader, Render, SaveScreenshot, Show, Text, Transform, _DisableFirstRenderCameraReset)
from vtkmodules.numpy_interface import dataset_adapter as dsa  # noqa: E402
from vtkmodules.vtkIOImage import vtkPNGReader, vtkPNGWriter  # noqa: E402
from vtkmodules.vtkFiltersCore import vtkImageAppend  # noqa: E402
import numpy as np  # noqa: E402


def fetch_array(source, name):
    """The values of a point array of a (small) pipeline output, on this process."""
    data = dsa.WrapDataObject(servermanager.Fetch(source))
    return np.asarray(data.PointData[name])


class Side:
    """One run in its own render view: reader -> pinned time -> [kinetic energy] -> scaled to H0."""

    def __init__(self, column, array, mass, label):
        self.column, self.label = column, label
        self.reader = PVDReader(FileName=str(column.run / "particles.pvd"))
        self.times = list(self.reader.TimestepValues)
        self.pinned = ForceTime(Input=self.reader, ForcedTime=self.times[0], IgnorePipelineTime=1)
        # x from the middle of the first frame, every length over H0
        first = servermanager.Fetch(self.pinned)
        b = first.GetBounds()
        centre = 0.5 * (b[0] + b[1])
        # the particle spacing in units of H0, from the first frame's number density
        self.spacing = math.sqrt((b[1] - b[0]) * (b[3] - b[2]) / max(first.GetNumberOfPoints(), 1)) / column.H0
        names = [first.GetPointData().GetArrayName(i) for i in range(first.GetPointData().GetNumberOfArrays())]
        source = self.pinned
        if array is None:
            array = "density" if "density" in names else "kinetic_energy"
        if array not in names:
            if array != "kinetic_energy" or "velocity" not in names:
                sys.exit(f"render_collapse: {column.run}/particles.pvd: no point array {array!r} (has {', '.join(names)})")
            source = Calculator(Input=source, ResultArrayName="kinetic_energy", Function=f"0.5*{mass}*mag(velocity)^2")
        self.array = array
        self.scaled = Transform(Input=source)
        self.scaled.Transform = "Transform"
        self.scaled.Transform.Scale = [1.0 / column.H0, 1.0 / column.H0, 1.0]
        self.scaled.Transform.Translate = [-centre / column.H0, 0.0, 0.0]  # applied after the scaling

    def frame_near(self, s):
        """The frame time nearest the scaled time s."""
        return min(self.times, key=lambda t: abs(self.column.star(t) - s))

    def show(self, times, view, colour_range, preset, pixels_per_H0):
        self.pinned.ForcedTime = times[0]
        self.display = Show(self.scaled, view)
        self.display.Representation = "Points"
        # Points about a spacing across: spheres where they are several pixels wide (SPAM), flat
        # squares filling the body where they are a pixel or two (MD), so that voids show white.
        px = self.spacing * pixels_per_H0
        self.display.PointSize = max(1.0, 0.8 * px if px > 4 else px)
        self.display.RenderPointsAsSpheres = int(px > 4)
        ColorBy(self.display, ("POINTS", self.array))
        lut = GetColorTransferFunction(self.array)
        lut.ApplyPreset(preset, True)
        lut.AutomaticRescaleRangeMode = "Never"
        lut.RescaleTransferFunction(*colour_range)
        self.display.SetScalarBarVisibility(view, True)
        bar = GetScalarBar(lut, view)
        bar.Title = {"pressure": "SPAM pressure", "kinetic_energy": "MD kinetic energy"}.get(self.array, self.array)
        bar.ComponentTitle = ""
        bar.TitleColor = bar.LabelColor = [0.1, 0.1, 0.1]
        bar.TitleFontSize = bar.LabelFontSize = 12
        bar.Orientation = "Horizontal"
        bar.WindowLocation = "Any Location"
        bar.Position = [0.64, 0.74]
        bar.ScalarBarLength = 0.33
        bar.ScalarBarThickness = 10
        bar.RangeLabelFormat = "%.3g"
        self.title = Text(Text=self.label)
        td = Show(self.title, view)
        td.Color = [0.1, 0.1, 0.1]
        td.FontSize = 14
        td.WindowLocation = "Upper Left Corner"
        floor = Line(Point1=[-10.0, 0.0, 0.0], Point2=[10.0, 0.0, 0.0])  # y = 0
        fd = Show(floor, view)
        fd.AmbientColor = fd.DiffuseColor = [0.5, 0.5, 0.5]
        fd.LineWidth = 1.0
        fd.ColorArrayName = ["POINTS", ""]

    def at(self, t):
        """Shows the frame at time t."""
        self.pinned.ForcedTime = t
        self.title.Text = f"{self.label}   t* = {self.column.star(t):.2f}  (t = {t:g})"

    def range_over(self, times):
        values = []
        for t in times:
            self.pinned.ForcedTime = t
            values.append(fetch_array(self.scaled, self.array))
        return np.concatenate(values)


def make_view(width, height):
    view = CreateRenderView()
    view.ViewSize = [width, height]
    view.OrientationAxesVisibility = 0
    if hasattr(view, "UseColorPaletteForBackground"):
        view.UseColorPaletteForBackground = 0
    view.Background = [1.0, 1.0, 1.0]
    return view


def frame_camera(view, width, height, xmax, ymax):
    """A parallel projection showing -xmax..xmax and -0.03..ymax (in H0) in a view width x height;
    returns the pixels per H0. Set after Show, which resets the camera."""
    lo = -0.03
    scale = max(0.5 * (ymax - lo), xmax * height / width)  # half the height shown
    cy = lo + scale
    view.CameraParallelProjection = 1
    view.CameraPosition = [0.0, cy, 10.0]
    view.CameraFocalPoint = [0.0, cy, 0.0]
    view.CameraViewUp = [0.0, 1.0, 0.0]
    view.CameraParallelScale = scale
    return height / (2 * scale)


def compose(paths, output):
    """Stacks the PNGs (same width) into one, top to bottom."""
    append = vtkImageAppend()
    append.SetAppendAxis(1)
    for path in reversed(paths):  # VTK's image y axis points up
        r = vtkPNGReader()
        r.SetFileName(str(path))
        r.Update()
        append.AddInputData(r.GetOutput())
    append.Update()
    w = vtkPNGWriter()
    w.SetCompressionLevel(9)
    w.SetFileName(str(output))
    w.SetInputData(append.GetOutput())
    w.Write()


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("md", help="output directory of a cases/column-md run")
    p.add_argument("spam", help="output directory of a cases/column-spam-collapse run")
    p.add_argument("-o", "--out", default="out/render", help="directory for the PNGs")
    p.add_argument("--composite", help="path of the composite image (default OUT/collapse_render.png)")
    p.add_argument("--md-release", type=float, default=190.0, help="time of the release in the MD run")
    p.add_argument("--md-g", type=float, default=0.5)
    p.add_argument("--spam-release", type=float, default=100.0, help="time of the release in the SPAM run")
    p.add_argument("--spam-g", type=float, default=0.02)
    p.add_argument("--times", type=float, nargs="+", default=[0.0, 0.4, 0.8], help="scaled times t*")
    p.add_argument("--md-array", help="MD point array to colour by (default: density if present, else kinetic_energy)")
    p.add_argument("--md-mass", type=float, default=1.0, help="particle mass for the MD kinetic energy")
    p.add_argument("--spam-array", default="pressure", help="SPAM point array to colour by")
    p.add_argument("--md-range", type=float, nargs=2, metavar=("LO", "HI"), help="MD colour range")
    p.add_argument("--spam-range", type=float, nargs=2, metavar=("LO", "HI"), help="SPAM colour range")
    p.add_argument("--width", type=int, default=500, help="width of each side in pixels")
    p.add_argument("--height", type=int, default=200, help="height of each side in pixels")
    a = p.parse_args()

    for run in (a.md, a.spam):
        if not (pathlib.Path(run) / "particles.pvd").is_file() or not (pathlib.Path(run) / "thermo.csv").is_file():
            sys.exit(f"render_collapse: {run}: no particles.pvd and thermo.csv (the output directory of a spam-run run)")
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    _DisableFirstRenderCameraReset()  # keep the cameras set below
    md = Side(Column(a.md, a.md_release, a.md_g, "MD"), a.md_array, a.md_mass, "MD")
    sp = Side(Column(a.spam, a.spam_release, a.spam_g, "SPAM"), a.spam_array, a.md_mass, "SPAM")
    md_times = [md.frame_near(s) for s in a.times]
    sp_times = [sp.frame_near(s) for s in a.times]

    # One colour scale per side over all the times shown. SPAM pressure: symmetric about 0 out to
    # the strongest tension (the compression at the base, larger, saturates). MD kinetic energy:
    # from 0 to the 99th percentile (a few hot evaporated atoms would wash the rest out).
    mv, sv = md.range_over(md_times), sp.range_over(sp_times)
    md_range = (0.0, float(np.percentile(mv, 99))) if md.array == "kinetic_energy" else (float(mv.min()), float(mv.max()))
    if sp.array == "pressure":
        lim = float(-sv.min()) if sv.min() < 0 else float(np.abs(sv).max())
        sp_range = (-lim, lim)
    else:
        sp_range = (float(sv.min()), float(sv.max()))
    md_range = tuple(a.md_range) if a.md_range else md_range
    sp_range = tuple(a.spam_range) if a.spam_range else sp_range
    # Room for the widest column shown, in units of H0.
    xmax, ymax = 0.0, 0.0
    for side, times in ((md, md_times), (sp, sp_times)):
        for t in times:
            side.pinned.ForcedTime = t
            side.scaled.UpdatePipeline()
            b = side.scaled.GetDataInformation().GetBounds()
            xmax = max(xmax, abs(b[0]), abs(b[1]))
            ymax = max(ymax, b[3])
    xmax, ymax = 1.05 * xmax, 1.05 * ymax + 0.3  # a band above the columns for the titles and scales

    views = [make_view(a.width, a.height) for _ in range(2)]
    pixels = frame_camera(views[0], a.width, a.height, xmax, ymax)
    md.show(md_times, views[0], md_range, "Viridis (matplotlib)" if md.array == "kinetic_energy" else "Cool to Warm", pixels)
    sp.show(sp_times, views[1], sp_range, "Cool to Warm", pixels)
    for v in views:
        frame_camera(v, a.width, a.height, xmax, ymax)
    layout = CreateLayout("collapse")
    layout.SplitHorizontal(0, 0.5)
    layout.AssignView(1, views[0])
    layout.AssignView(2, views[1])
    layout.SetSize(2 * a.width, a.height)

    pngs = []
    for s, tm, ts in zip(a.times, md_times, sp_times):
        md.at(tm)
        sp.at(ts)
        for v in views:
            Render(v)
        png = out / f"collapse_t{int(round(100 * s)):03d}.png"
        SaveScreenshot(str(png), layout, ImageResolution=[2 * a.width, a.height], SeparatorWidth=2,
                       SeparatorColor=[0.6, 0.6, 0.6])
        if not png.is_file() or png.stat().st_size == 0:
            sys.exit(f"render_collapse: {png}: ParaView wrote no image")
        pngs.append(png)
        print(f"{png}: MD t* = {md.column.star(tm):.2f} (t = {tm:g}), SPAM t* = {sp.column.star(ts):.2f} (t = {ts:g})")
    composite = pathlib.Path(a.composite) if a.composite else out / "collapse_render.png"
    composite.parent.mkdir(parents=True, exist_ok=True)
    compose(pngs, composite)
    if not composite.is_file() or composite.stat().st_size == 0:
        sys.exit(f"render_collapse: {composite}: no composite image written")
    print(f"{composite}: {len(pngs)} times; MD coloured by {md.array} {md_range[0]:.3g}..{md_range[1]:.3g}, "
          f"SPAM by {sp.array} {sp_range[0]:.3g}..{sp_range[1]:.3g}; x within +-{xmax:.2f} H0")


if __name__ == "__main__":
    main()
