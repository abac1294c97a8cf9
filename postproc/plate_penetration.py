#!/usr/bin/env python3
"""Fig. 14 of Hoover & Hoover (2008): the ball through the plate at t = 4, 12, 20, one row of
panels per run (particles coloured by plastic strain, failed particles grey, the ball drawn
from thermo's ball_x, ball_y), and the ball's velocity against time for every run.

    postproc/plate_penetration.py RUN [RUN ...] --out docs/plate_penetration.png

Each RUN is a spam-run output directory of cases/plate-penetration (case.toml, remedy.toml).
"""
import argparse
import csv
import pathlib

from figures import plt, save
from vtk_frames import frames, read_frame


def thermo(run):
    with open(run / "thermo.csv") as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+", type=pathlib.Path)
    p.add_argument("--times", type=float, nargs="+", default=[4.0, 12.0, 20.0])
    p.add_argument("--radius", type=float, default=5.0, help="the ball's radius")
    p.add_argument("--out", default="plate_penetration.png")
    a = p.parse_args()

    fig, axes = plt.subplots(len(a.runs) + 1, len(a.times), figsize=(4.2 * len(a.times), 2.6 * (len(a.runs) + 1)), squeeze=False)
    for row, run in enumerate(a.runs):
        th = thermo(run)
        listed = frames(run)
        for col, t in enumerate(a.times):
            ax = axes[row][col]
            time, path = min(listed, key=lambda f: abs(f[0] - t))
            x, eps = read_frame(path, "plastic_strain")
            _, damage = read_frame(path, "damage")
            intact = damage <= 0
            ax.scatter(x[~intact, 0], x[~intact, 1], s=1, c="0.6", lw=0)
            sc = ax.scatter(x[intact, 0], x[intact, 1], s=1, c=eps[intact], cmap="viridis", vmin=0, vmax=0.5, lw=0)
            k = min(range(len(th["time"])), key=lambda i: abs(th["time"][i] - time))
            ax.add_patch(plt.Circle((th["ball_x"][k], th["ball_y"][k]), a.radius, color="tab:red", alpha=0.6))
            ax.set_xlim(-60, 60)
            ax.set_ylim(-30, 15)
            ax.set_aspect("equal")
            ax.set_title(f"{run.name}: t = {time:g}", fontsize=9)
        fig.colorbar(sc, ax=axes[row][-1], label="plastic strain")
    ax = axes[-1][0]
    for run in a.runs:
        th = thermo(run)
        ax.plot(th["time"], [-v for v in th["ball_vy"]], label=run.name)
    ax.set_xlabel("t")
    ax.set_ylabel("ball speed")
    ax.legend(fontsize=8)
    ax = axes[-1][1] if len(a.times) > 1 else None
    if ax is not None:
        for run in a.runs:
            th = thermo(run)
            for key, style in (("plastic_work", "-"), ("failure_energy", "--"), ("heat", ":")):
                if key in th:
                    ax.plot(th["time"], th[key], style, label=f"{run.name} {key}")
        ax.set_xlabel("t")
        ax.set_ylabel("energy")
        ax.legend(fontsize=6)
    for ax in axes[-1][2:]:
        ax.axis("off")
    save(fig, a.out)


if __name__ == "__main__":
    main()
