#!/usr/bin/env python3
"""Fig. 8 of Hoover & Hoover, Am. J. Phys. 76, 481 (2008): snapshots of the collapsing MD column.

Reads the particle frames of a cases/column-md run (particles.pvd and its .vtp files, with VTK's
Python module) and draws the frames nearest the requested times side by side:

    build/bin/spam-run cases/column-md -o out/column-md
    python3 postproc/fig8_column.py out/column-md --times 190 194 197 200 -o out/fig8_column.png
"""
import argparse
import pathlib
import sys

from figures import plt, save
from vtk_frames import frames, read_frame


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("run", help="output directory of a column-md run")
    p.add_argument("--times", type=float, nargs="+", default=[190.0, 194.0, 197.0, 200.0])
    p.add_argument("-o", "--output", default="out/fig8_column.png")
    a = p.parse_args()

    run = pathlib.Path(a.run)
    available = frames(run)
    fig, axes = plt.subplots(1, len(a.times), figsize=(3.2 * len(a.times), 3.4), sharey=True, squeeze=False)
    for ax, t in zip(axes[0], a.times):
        time, path = min(available, key=lambda f: abs(f[0] - t))
        xyz, _ = read_frame(path)
        ax.scatter(xyz[:, 0], xyz[:, 1], s=0.3, c="k", linewidths=0)
        ax.set_title(f"t = {time:g}", fontsize="small")
        ax.set_aspect("equal")
        ax.set_xlabel("x")
    axes[0][0].set_ylabel("y")
    save(fig, a.output, dpi=130)
    return 0


if __name__ == "__main__":
    sys.exit(main())
