#!/usr/bin/env pvpython
"""A 3D spam run rendered by ParaView: the particles as spheres coloured by a point array, cut
open by a clip plane, and the fluid's free surface from its particles, one PNG per time.

Run with ParaView's pvpython (5.11), headless under a virtual X server:

    xvfb-run -a pvpython postproc/render_3d.py out/tank-3d -o out/render3d --hide walls
    xvfb-run -a pvpython postproc/render_3d.py out/tank-3d -o out/render3d --hide walls \\
        --array velocity --clip-normal 1 0 0 --no-surface --times 0 5

(Debian 12: scripts/install-paraview.sh provides pvpython and xvfb-run.)

The run is opened through its particles.pvd. The particles of the groups named by --hide (by
their names in the frames' group_names, or their indices) are left out. The clip keeps the side
of the plane (through --clip-origin, default the particles' centre, normal to --clip-normal,
default the y axis) that the normal points away from, so that the camera, placed on the normal's
side, looks into the cut; --no-clip shows every particle. The free surface is ParaView's SPH
interpolation of the particles onto a grid (SPHVolumeInterpolator, Wendland's quintic kernel at the
spacing's --smoothing multiple, each particle's volume its mass over its density) and the level
set of its Shepard sum at 1/2: 1 inside the fluid, 1/2 on a flat free surface, as
spam/include/spam/sph/probes.hpp finds a level; it is drawn half transparent over the clip.
Times: the frames nearest --times (default the first and the last). Writes OUT/render3d_NNN.png
(NNN the frame's index) and prints, per image, the time, the particles shown and the surface's
area.
"""
import argparse
import math
import os
import pathlib
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from headless import hold_x_display  # noqa: E402

_display = hold_x_display()

from paraview import servermanager  # noqa: E402
from paraview.simple import (  # noqa: E402
    Calculator, Clip, ColorBy, Contour, CreateRenderView, ForceTime, GetColorTransferFunction, GetScalarBar,
    IntegrateVariables, PVDReader, Render, SaveScreenshot, Show, SPHVolumeInterpolator, Text, Threshold,
    _DisableFirstRenderCameraReset)
from vtkmodules.numpy_interface import dataset_adapter as dsa  # noqa: E402
from vtkmodules.vtkIOImage import vtkPNGReader  # noqa: E402
import numpy as np  # noqa: E402


def fail(message):
    sys.exit(f"render_3d: {message}")


def point_arrays(data):
    pd = data.GetPointData()
    return [pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())]


def group_indices(first, names):
    """The group indices of `names` (group names in the frames' group_names, or indices)."""
    known = first.GetFieldData().GetAbstractArray("group_names")
    known = [known.GetValue(k) for k in range(known.GetNumberOfValues())] if known else []
    out = []
    for n in names:
        if n in known:
            out.append(known.index(n))
        elif n.isdigit():
            out.append(int(n))
        else:
            fail(f"no group {n!r} in the frames (groups: {', '.join(known) or 'unnamed'})")
    return out


def image_contents(png):
    """The number of distinct colours in a PNG and the fraction of its pixels off the background
    (the colour of its corner)."""
    r = vtkPNGReader()
    r.SetFileName(str(png))
    r.Update()
    image = r.GetOutput()
    pixels = dsa.WrapDataObject(image).PointData[0]
    pixels = np.asarray(pixels).reshape(-1, pixels.shape[-1] if len(pixels.shape) > 1 else 1)[:, :3]
    colours = np.unique(pixels, axis=0).shape[0]
    background = pixels[0]
    return colours, float(np.mean(np.any(pixels != background, axis=1)))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("run", help="output directory of a 3D spam-run run")
    p.add_argument("-o", "--out", default="out/render3d", help="directory for the PNGs")
    p.add_argument("--array", default="pressure", help="point array to colour by (a vector by its magnitude)")
    p.add_argument("--hide", nargs="*", default=[], help="groups left out (names or indices): wall particles")
    p.add_argument("--clip-normal", type=float, nargs=3, default=[0.0, 1.0, 0.0], metavar=("NX", "NY", "NZ"))
    p.add_argument("--clip-origin", type=float, nargs=3, metavar=("X", "Y", "Z"), help="default: the particles' centre")
    p.add_argument("--no-clip", action="store_true", help="show every particle")
    p.add_argument("--no-surface", action="store_true", help="leave out the free surface")
    p.add_argument("--smoothing", type=float, default=2.0, help="the surface's kernel range in particle spacings")
    p.add_argument("--times", type=float, nargs="+", help="times to show (default the first and last frames)")
    p.add_argument("--range", type=float, nargs=2, metavar=("LO", "HI"), help="colour range (default over the times shown)")
    p.add_argument("--width", type=int, default=800)
    p.add_argument("--height", type=int, default=600)
    a = p.parse_args()

    run = pathlib.Path(a.run)
    if not (run / "particles.pvd").is_file():
        fail(f"{run}: no particles.pvd (the output directory of a spam-run run)")
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    _DisableFirstRenderCameraReset()

    reader = PVDReader(FileName=str(run / "particles.pvd"))
    times = list(reader.TimestepValues) or [0.0]
    pinned = ForceTime(Input=reader, ForcedTime=times[0], IgnorePipelineTime=1)
    first = servermanager.Fetch(pinned)
    b = first.GetBounds()
    if b[5] - b[4] <= 0.0:
        fail(f"{run}: the frames are not 3D (z is flat): postproc/render_collapse.py draws 2D runs")
    names = point_arrays(first)
    if a.array not in names:
        fail(f"{run}/particles.pvd: no point array {a.array!r} (has {', '.join(names)})")

    source = pinned
    hidden = group_indices(first, a.hide)
    if hidden:
        if "group" not in names:
            fail(f"{run}/particles.pvd: no group array to hide groups by")
        # The groups kept: a 0/1 mask, then the points where it is 1.
        keep = " && ".join(f"group != {g}" for g in hidden)
        mask = Calculator(Input=source, ResultArrayName="shown", Function=f"if({keep}, 1, 0)")
        source = Threshold(Input=mask, Scalars=["POINTS", "shown"], LowerThreshold=0.5, UpperThreshold=1.5)
    fluid = source
    data = servermanager.Fetch(fluid)
    n = data.GetNumberOfPoints()
    if n == 0:
        fail("every particle is hidden")
    fb = data.GetBounds()
    # The particle spacing from the first frame's number density, each particle's cell counted
    # (the centres' bounds fall a spacing short of the body's).
    spacing = 0.0
    for _ in range(20):
        spacing = ((fb[1] - fb[0] + spacing) * (fb[3] - fb[2] + spacing) * (fb[5] - fb[4] + spacing) / n) ** (1.0 / 3.0)
    centre = [0.5 * (fb[0] + fb[1]), 0.5 * (fb[2] + fb[3]), 0.5 * (fb[4] + fb[5])]

    shown = fluid
    if not a.no_clip:
        shown = Clip(Input=fluid, ClipType="Plane", Crinkleclip=1)
        shown.ClipType.Origin = a.clip_origin or centre
        shown.ClipType.Normal = a.clip_normal
        shown.Invert = 1  # keep the side the normal points away from
    surface = None
    if not a.no_surface:
        if "density" not in names:
            fail(f"{run}/particles.pvd: the surface needs the point array density (the frames of a spam term)")
        h = a.smoothing * spacing
        weighed = fluid
        if "mass" not in names:  # one mass: the frames leave it out; the volume is then the lattice's
            weighed = Calculator(Input=fluid, ResultArrayName="mass", Function=f"density*{spacing ** 3!r}")
        grid = SPHVolumeInterpolator(Input=weighed, Source="Bounded Volume")
        grid.Kernel = "SPHWendlandQuinticKernel"
        grid.Kernel.SpatialStep = 0.5 * h  # ParaView's smoothing length: the kernel reaches twice it
        grid.DensityArray = "density"
        grid.MassArray = "mass"
        grid.ComputeShepardSum = 1
        grid.ShepardSumArrayName = "shepard"
        pad = h
        grid.Source.Origin = [fb[0] - pad, fb[2] - pad, fb[4] - pad]
        grid.Source.Scale = [fb[1] - fb[0] + 2 * pad, fb[3] - fb[2] + 2 * pad, fb[5] - fb[4] + 2 * pad]
        grid.Source.Resolution = [max(8, int(math.ceil(s / (0.5 * spacing)))) for s in grid.Source.Scale]
        surface = Contour(Input=grid, ContourBy=["POINTS", "shepard"], Isosurfaces=[0.5])

    chosen = [min(times, key=lambda t: abs(t - s)) for s in a.times] if a.times else sorted({times[0], times[-1]})
    # One colour range over the times shown: a vector by its magnitude.
    values = []
    for t in chosen:
        pinned.ForcedTime = t
        v = np.asarray(dsa.WrapDataObject(servermanager.Fetch(fluid)).PointData[a.array])
        vector = v.ndim > 1
        values.append(np.linalg.norm(v, axis=1) if vector else v)
    values = np.concatenate(values)
    lo, hi = a.range if a.range else (float(values.min()), float(values.max()))
    if hi <= lo:
        hi = lo + 1.0

    view = CreateRenderView()
    view.ViewSize = [a.width, a.height]
    view.OrientationAxesVisibility = 1
    if hasattr(view, "UseColorPaletteForBackground"):
        view.UseColorPaletteForBackground = 0
    view.Background = [1.0, 1.0, 1.0]
    display = Show(shown, view)
    display.Representation = "Point Gaussian"
    display.ShaderPreset = "Sphere"
    display.GaussianRadius = 0.45 * spacing
    ColorBy(display, ("POINTS", a.array, "Magnitude") if vector else ("POINTS", a.array))
    lut = GetColorTransferFunction(a.array)
    lut.ApplyPreset("Cool to Warm", True)
    lut.AutomaticRescaleRangeMode = "Never"
    lut.RescaleTransferFunction(lo, hi)
    display.SetScalarBarVisibility(view, True)
    bar = GetScalarBar(lut, view)
    bar.Title = a.array
    bar.ComponentTitle = ""
    bar.TitleColor = bar.LabelColor = [0.1, 0.1, 0.1]
    bar.RangeLabelFormat = "%.3g"
    if surface is not None:
        sd = Show(surface, view)
        sd.ColorArrayName = ["POINTS", ""]
        sd.AmbientColor = sd.DiffuseColor = [0.55, 0.7, 0.9]
        sd.Opacity = 0.35
    title = Text(Text="")
    td = Show(title, view)
    td.Color = [0.1, 0.1, 0.1]
    td.FontSize = 14
    td.WindowLocation = "Upper Left Corner"

    # The camera on the clip normal's side, raised above the horizon and turned a little, z up.
    nrm = np.asarray(a.clip_normal, dtype=float)
    nrm = nrm / np.linalg.norm(nrm) if np.linalg.norm(nrm) > 0 else np.array([0.0, 1.0, 0.0])
    up = np.array([0.0, 0.0, 1.0]) if abs(nrm[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    side = np.cross(up, nrm)
    look = nrm + 0.6 * up + 0.5 * side
    size = math.sqrt(sum((fb[2 * k + 1] - fb[2 * k]) ** 2 for k in range(3)))
    view.CameraFocalPoint = centre
    view.CameraPosition = list(np.asarray(centre) + 1.9 * size * look / np.linalg.norm(look))
    view.CameraViewUp = list(up)
    view.CameraViewAngle = 30

    frames = {t: k for k, t in enumerate(times)}
    for t in chosen:
        pinned.ForcedTime = t
        Render(view)
        count = servermanager.Fetch(shown).GetNumberOfPoints()
        area = 0.0
        if surface is not None:
            integrated = servermanager.Fetch(IntegrateVariables(Input=surface))
            areas = integrated.GetCellData().GetArray("Area")
            area = areas.GetValue(0) if areas else 0.0
        title.Text = f"{run.name}   t = {t:g}   {count} of {n} particles" + (f"   surface area {area:.3g}" if surface is not None else "")
        png = out / f"render3d_{frames[t]:03d}.png"
        SaveScreenshot(str(png), view, ImageResolution=[a.width, a.height])
        if not png.is_file() or png.stat().st_size == 0:
            fail(f"{png}: ParaView wrote no image")
        colours, covered = image_contents(png)
        if colours < 16 or covered < 0.02:
            fail(f"{png}: the image is nearly empty ({colours} colours, {100 * covered:.1f}% off the background)")
        print(f"{png}: t = {t:g}, {count} of {n} particles shown, {a.array} {lo:.3g}..{hi:.3g}"
              + (f", surface area {area:.4g}" if surface is not None else "") + f"; {colours} colours, {100 * covered:.0f}% drawn")


if __name__ == "__main__":
    main()
