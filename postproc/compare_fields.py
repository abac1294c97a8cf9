#!/usr/bin/env python3
"""MD against SPAM, field by field: the collapse of the gravitational column (Hoover & Hoover,
Am. J. Phys. 76, 481 (2008), Secs. VI and X) on one scaled grid and one scaled time axis.

Reads each run's grid fields (OUT/fields.pvd and its .vti frames, written by `[fields]` with
`stress = true`) and thermo.csv. Each column is scaled by its own state at the release, as in
compare_collapse.py: x from the box's centre over the half-width W0, y over the height H0, time
t* = (t - release) / sqrt(H0 / g); densities over the column's mean density at the release
rho0 (its mass over 2 W0 H0), speeds over sqrt(g H0), pressures over rho0 g H0. Both runs'
fields are interpolated (bilinearly) onto one grid of the scaled plane, x* in [-X, X], y* in
[0, Y].

Draws, at chosen scaled times, the scaled density, pressure and speed of both runs side by side
with their difference (SPAM - MD), and writes the RMS difference of each field over time (over
the grid points where either run's scaled density exceeds 0.05) as a CSV table and as a Markdown
table on standard output. The MD temperature, in units of g H0, is drawn beside them (the SPAM
fluid of Eq. 37 has no thermal energy).

    build/bin/spam-run cases/column-md -o out/column-md
    build/bin/spam-run cases/column-spam-collapse -o out/column-spam-collapse
    python3 postproc/compare_fields.py out/column-md out/column-spam-collapse -o docs/collapse_fields.png

Both shipped cases write stress fields. --check also checks each run at the release: its scaled
density integrates to 2 (the column's scaled area) within 2% just after the release, and across
a lateral period its scaled P_yy at the release is the weight of the column above within 0.08
(hydrostatic balance, less the MD column's breathing).
"""
import argparse
import csv
import math
import pathlib
import sys
import xml.etree.ElementTree as ET

import numpy as np
from vtk import vtkXMLImageDataReader
from vtk.util.numpy_support import vtk_to_numpy

from collapse_scaling import Column
from figures import plt, save
from vtk_frames import read_frame


def field_frames(run):
    """(time, path) of every frame in RUN/fields.pvd."""
    run = pathlib.Path(run)
    pvd = run / "fields.pvd"
    if not pvd.exists():
        sys.exit(f"compare_fields: {pvd} is missing: the case needs a [fields] table with stress = true")
    root = ET.parse(pvd).getroot()
    return [(float(d.get("timestep")), run / d.get("file")) for d in root.iter("DataSet")]


class Fields:
    """One .vti frame: the grid and its arrays, as 2D arrays indexed [iy, ix]."""

    def __init__(self, path):
        r = vtkXMLImageDataReader()
        r.SetFileName(str(path))
        r.Update()
        image = r.GetOutput()
        nx, ny, _ = image.GetDimensions()
        self.origin, self.spacing = image.GetOrigin()[:2], image.GetSpacing()[:2]
        self.n = (nx, ny)
        data = image.GetPointData()
        self.arrays = {}
        for k in range(data.GetNumberOfArrays()):
            a = vtk_to_numpy(data.GetArray(k))
            self.arrays[data.GetArrayName(k)] = a.reshape((ny, nx) + a.shape[1:])
        if "pressure" not in self.arrays:
            sys.exit(f"compare_fields: {path} holds no pressure: give the case's [fields] stress = true")

    def at(self, name, x, y):
        """The array bilinearly interpolated at the points (x, y); zero outside the grid."""
        a = self.arrays[name]
        fx = (x - self.origin[0]) / self.spacing[0]
        fy = (y - self.origin[1]) / self.spacing[1]
        i0, j0 = np.floor(fx).astype(int), np.floor(fy).astype(int)
        tx, ty = fx - i0, fy - j0
        out = np.zeros(np.shape(x) + a.shape[2:])
        for di, dj, w in ((0, 0, (1 - tx) * (1 - ty)), (1, 0, tx * (1 - ty)), (0, 1, (1 - tx) * ty), (1, 1, tx * ty)):
            i, j = i0 + di, j0 + dj
            ok = (i >= 0) & (i < self.n[0]) & (j >= 0) & (j < self.n[1])
            v = np.zeros(out.shape)
            v[ok] = a[j[ok], i[ok]]
            out += (w[..., None] if a.ndim > 2 else w) * v
        return out


class Run:
    """A column run's scales and its field frames in scaled time."""

    def __init__(self, path, release, g, label):
        self.column = Column(path, release, g, label)
        self.label, self.g = label, g
        frames = [(self.column.star(t), p) for t, p in field_frames(path)]
        c = self.column
        # The release frame ends the laterally periodic equilibration: a grid wider than the
        # period shows the column's images there, so the mass is taken from the first frame
        # after the release, and the snapshots and differences from t* > 0 on.
        self.release_frame = Fields(min(frames, key=lambda f: abs(f[0]))[1])
        self.frames = [f for f in frames if f[0] > 1e-9]
        if not self.frames:
            sys.exit(f"compare_fields: {path} has no field frame after the release at t = {release}")
        f1 = Fields(self.frames[0][1])
        self.mass = f1.arrays["density"].sum() * f1.spacing[0] * f1.spacing[1]
        self.rho0 = self.mass / (2.0 * c.W0 * c.H0)
        points, _ = read_frame(c.frames()[0][1])
        self.centre = float(points[:, 0].mean())  # the column's axis (it starts symmetric)

    def frame_near(self, s):
        return min(self.frames, key=lambda f: abs(f[0] - s))

    def scaled(self, fields, X, Y):
        """The scaled density, pressure, speed and temperature on the scaled grid (X, Y)."""
        c = self.column
        x, y = self.centre + X * c.W0, Y * c.H0
        rho = fields.at("density", x, y) / self.rho0
        p = fields.at("pressure", x, y) / (self.rho0 * self.g * c.H0)
        u = fields.at("velocity", x, y)
        speed = np.sqrt((u[..., 0] ** 2 + u[..., 1] ** 2)) / math.sqrt(self.g * c.H0)
        T = fields.at("temperature", x, y) / (self.g * c.H0) if "temperature" in fields.arrays else np.zeros_like(rho)
        pyy = fields.at("pressure_tensor", x, y)[..., 4] / (self.rho0 * self.g * c.H0)  # the 3 x 3 tensor's yy, row by row
        return {"density": rho, "pressure": p, "speed": speed, "temperature": T, "pyy": pyy}


def rms(a, b, mask):
    return float(np.sqrt(np.mean((a[mask] - b[mask]) ** 2))) if mask.any() else 0.0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("md")
    ap.add_argument("spam")
    ap.add_argument("--md-release", type=float, default=190.0, help="end of the MD equilibration (column-md: 190)")
    ap.add_argument("--spam-release", type=float, default=100.0, help="end of the SPAM equilibration (column-spam-collapse: 100)")
    ap.add_argument("--md-gravity", type=float, default=0.5)
    ap.add_argument("--spam-gravity", type=float, default=0.02)
    ap.add_argument("--times", default="0.1,0.4,0.8", help="scaled times of the snapshots (column-md reaches 0.81)")
    ap.add_argument("--extent", default="2,1.2", help="X, Y: the scaled grid's half-width and height")
    ap.add_argument("--points", default="180,60", help="the scaled grid's points across and up")
    ap.add_argument("-o", "--output", default="collapse_fields.png")
    ap.add_argument("--table", help="the RMS table's CSV (default: beside the figure)")
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()

    md = Run(a.md, a.md_release, a.md_gravity, "MD")
    sp = Run(a.spam, a.spam_release, a.spam_gravity, "SPAM")
    Xe, Ye = map(float, a.extent.split(","))
    nx, ny = map(int, a.points.split(","))
    X, Y = np.meshgrid(np.linspace(-Xe, Xe, nx), np.linspace(-0.1, Ye, ny))  # below 0: the weights' reach under the floor
    dA = (2 * Xe / (nx - 1)) * ((Ye + 0.1) / (ny - 1))
    names = ["density", "pressure", "speed"]

    failures = []
    if a.check:
        # At the release both columns stand in hydrostatic balance: across the period (|x*| <
        # 1), the scaled P_yy is the weight above, P_yy*(y*) = int_y*^top rho* dy*, both sides
        # from the scaled grid (P_yy, not the mean pressure: a solid column's P_xx differs); and
        # the scaled density integrates to the column's scaled area 2.
        # The bound 0.08 is for the MD column's breathing: its height swings by about 0.3% with
        # a period near 20, accelerations of about 5% of g, which the frame's pressure carries
        # (measured 0.046 with samples averaged over the last 10 time units, 0.054 without;
        # the SPAM column, damped, 0.009). A pressure scale off by 10% fails it.
        for run in (md, sp):
            area = float(run.scaled(Fields(run.frames[0][1]), X, Y)["density"].sum() * dA)
            f = run.scaled(run.release_frame, X, Y)
            middle = np.abs(X[0]) < 1.0  # one lateral period: the shear stress of a solid averages out
            rho, p = f["density"][:, middle].mean(axis=1), f["pyy"][:, middle].mean(axis=1)
            dy = Y[1, 0] - Y[0, 0]
            above = np.concatenate([np.cumsum((0.5 * (rho[1:] + rho[:-1]) * dy)[::-1])[::-1], [0.0]])
            band = (Y[:, 0] > 0.2) & (Y[:, 0] < 0.8)
            worst = float(np.max(np.abs(p[band] - above[band])))
            print(f"{run.label}: scaled density integrates to {area:.4f} (2 expected) at t* = {run.frames[0][0]:.3f}; "
                  f"hydrostatic balance at the release within {worst:.4f} of rho0 g H0 for y* in 0.2-0.8")
            if abs(area - 2.0) > 0.04:
                failures.append(f"{run.label}'s scaled density integrates to {area:.4f}, not 2")
            if worst > 0.08:
                failures.append(f"{run.label}'s scaled P_yy misses the weight above by {worst:.4f}")

    # The RMS differences over the scaled times both runs reach, frame by frame of the MD run.
    rows = []
    for s, path in md.frames:
        if s < -1e-9 or s > sp.frames[-1][0] + 0.25:
            continue
        s2, path2 = sp.frame_near(s)
        if abs(s2 - s) > 0.25:
            continue
        f, g = md.scaled(Fields(path), X, Y), sp.scaled(Fields(path2), X, Y)
        mask = (f["density"] > 0.05) | (g["density"] > 0.05)
        rows.append([s, s2] + [rms(f[n], g[n], mask) for n in names])
    table = pathlib.Path(a.table) if a.table else pathlib.Path(a.output).with_suffix(".csv")
    table.parent.mkdir(parents=True, exist_ok=True)
    with open(table, "w", newline="") as out:
        w = csv.writer(out)
        w.writerow(["t_md", "t_spam"] + [f"rms_{n}" for n in names])
        w.writerows(rows)
    print("| t* (MD) | t* (SPAM) | RMS density | RMS pressure | RMS speed |")
    print("|---|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(f"{v:.3f}" for v in r) + " |")

    times = [float(t) for t in a.times.split(",")]
    cols = ["density", "pressure", "speed"]
    fig, axes = plt.subplots(len(times), 10, figsize=(26, 2.2 * len(times) + 1), squeeze=False)
    extent = (-Xe, Xe, -0.1, Ye)
    for row, s in enumerate(times):
        (sm, pm), (ss, ps) = md.frame_near(s), sp.frame_near(s)
        f, g = md.scaled(Fields(pm), X, Y), sp.scaled(Fields(ps), X, Y)
        k = 0
        for n in cols:
            vmax = max(float(np.max(f[n])), float(np.max(g[n])), 1e-12)
            for data, title, cmap, lim in ((f[n], f"MD {n}", "viridis", (0, vmax)), (g[n], f"SPAM {n}", "viridis", (0, vmax)),
                                           (g[n] - f[n], f"SPAM - MD {n}", "RdBu_r", (-vmax / 2, vmax / 2))):
                ax = axes[row][k]
                im = ax.imshow(data, origin="lower", extent=extent, cmap=cmap, vmin=lim[0], vmax=lim[1], aspect="auto")
                ax.set_title(f"{title}\nt* = {sm:.2f} / {ss:.2f}", fontsize=8)
                ax.tick_params(labelsize=6)
                fig.colorbar(im, ax=ax, fraction=0.046)
                k += 1
        ax = axes[row][9]
        im = ax.imshow(f["temperature"], origin="lower", extent=extent, cmap="inferno", aspect="auto")
        ax.set_title(f"MD kT / g H0\nt* = {sm:.2f}", fontsize=8)
        ax.tick_params(labelsize=6)
        fig.colorbar(im, ax=ax, fraction=0.046)
    fig.suptitle("Column collapse, MD against SPAM: scaled fields (x / W0, y / H0)")
    save(fig, a.output, dpi=80)
    print(f"wrote {a.output} and {table}")
    if failures:
        sys.exit("compare_fields: " + "; ".join(failures))


if __name__ == "__main__":
    main()
