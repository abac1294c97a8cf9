#!/usr/bin/env python3
"""MD against SPAM: the collapse of the gravitational column (Hoover & Hoover, Am. J. Phys. 76, 481
(2008), Secs. VI and X, Figs. 8 and 13), in the same scaled units.

Reads the outputs of cases/column-md and cases/column-spam-collapse (thermo.csv, particles.pvd and
its frames). Each column is scaled by its own state at the release: lengths by its half-width W0
(front_position at the release) and its height H0 (column_height), times by the free-fall time
sqrt(H0 / g) from the release. Draws the front position and the column height against scaled time
for both, the SPAM tensile fraction, and snapshots of both columns side by side at matching scaled
times (SPAM coloured by pressure: blue in tension).

    build/bin/spam-run cases/column-md -o out/column-md
    build/bin/spam-run cases/column-spam-collapse -o out/column-spam-collapse
    python3 postproc/compare_collapse.py out/column-md out/column-spam-collapse -o docs/collapse_md_spam.png
"""
import argparse
import csv
import math
import pathlib

from figures import plt, save
from vtk_frames import frames, read_frame


def thermo(run):
    with open(run / "thermo.csv") as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


class Column:
    def __init__(self, run, release, g, label):
        self.run, self.label = pathlib.Path(run), label
        self.t = thermo(self.run)
        k = min(range(len(self.t["time"])), key=lambda i: abs(self.t["time"][i] - release))
        self.release, self.W0, self.H0 = release, self.t["front_position"][k], self.t["column_height"][k]
        self.tau = math.sqrt(self.H0 / g)

    def scaled(self, key, scale):
        return [((t - self.release) / self.tau, v / scale) for t, v in zip(self.t["time"], self.t[key]) if t >= self.release]

    def frame_at(self, s):
        """The frame nearest the scaled time s."""
        return min(frames(self.run), key=lambda f: abs((f[0] - self.release) / self.tau - s))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("md", help="output directory of a cases/column-md run")
    p.add_argument("spam", help="output directory of a cases/column-spam-collapse run")
    p.add_argument("--md-release", type=float, default=190.0, help="time of the release in the MD run")
    p.add_argument("--md-g", type=float, default=0.5)
    p.add_argument("--spam-release", type=float, default=100.0, help="time of the release in the SPAM run")
    p.add_argument("--spam-g", type=float, default=0.02)
    p.add_argument("--snapshots", type=float, nargs="+", default=[0.0, 0.4, 0.8])
    p.add_argument("-o", "--output", default="out/collapse_md_spam.png")
    a = p.parse_args()

    md = Column(a.md, a.md_release, a.md_g, "MD (Eq. 27 atoms)")
    sp = Column(a.spam, a.spam_release, a.spam_g, "SPAM (rho^3 - rho^2)")
    n = len(a.snapshots)
    fig = plt.figure(figsize=(3.4 * n, 6.5))
    grid = fig.add_gridspec(3, n, height_ratios=[2.2, 1, 1])
    ax = fig.add_subplot(grid[0, :])
    for c, style in ((md, "-"), (sp, "--")):
        s, f = zip(*c.scaled("front_position", c.W0))
        ax.plot(s, f, "C0" + style, label=f"front / W0, {c.label}")
        s, h = zip(*c.scaled("column_height", c.H0))
        ax.plot(s, h, "C1" + style, label=f"height / H0, {c.label}")
    s, tens = zip(*sp.scaled("tensile_fraction", 1.0))
    ax.plot(s, tens, "C3--", label="SPAM fraction in tension")
    ax.set_xlabel("time since release / sqrt(H0 / g)")
    ax.legend(fontsize=7)
    for row, c in ((1, md), (2, sp)):
        x0, _ = read_frame(c.frame_at(0.0)[1])
        centre = 0.5 * (x0[:, 0].min() + x0[:, 0].max())
        for k, s in enumerate(a.snapshots):
            t, path = c.frame_at(s)
            x, pressure = read_frame(path, "pressure")
            axs = fig.add_subplot(grid[row, k])
            if pressure is None:
                axs.scatter((x[:, 0] - centre) / c.H0, x[:, 1] / c.H0, s=0.3, c="k")
            else:
                lim = max(abs(pressure.min()), abs(pressure.max()))
                axs.scatter((x[:, 0] - centre) / c.H0, x[:, 1] / c.H0, s=2, c=pressure, cmap="coolwarm", vmin=-lim, vmax=lim)
            axs.set_xlim(-2.2, 2.2)
            axs.set_ylim(0, 1.15)
            axs.set_aspect("equal")
            axs.set_title(f"{c.label.split(' ')[0]}, t* = {(t - c.release) / c.tau:.2f}", fontsize=8)
    save(fig, a.output)
    print(f"MD: W0 = {md.W0:.2f}, H0 = {md.H0:.2f}, tau = {md.tau:.2f}; SPAM: W0 = {sp.W0:.2f}, H0 = {sp.H0:.2f}, tau = {sp.tau:.2f}")


if __name__ == "__main__":
    main()
