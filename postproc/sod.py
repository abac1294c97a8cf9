#!/usr/bin/env python3
"""Sod's shock tube: a 1D run's density, velocity, pressure and energy against the exact solution
of the Riemann problem (Toro, "Riemann Solvers and Numerical Methods for Fluid Dynamics", ch. 4:
the star-region pressure from Newton's iteration on f_L(p) + f_R(p) + u_R - u_L = 0, then the
self-similar solution sampled at x / t).

    postproc/sod.py RUN [-o sod.png] [--window -0.5 0.5] [--max-l1 0.01]

RUN is a spam-run output directory of a 1D ideal-gas case (cases/shock-tube). The left and
right states are read from the first frame (the particles at the window's ends), so the script
serves any Riemann problem so set up. For each frame it prints the L1 errors of the
four fields over the window (default: the region of interest [-0.5, 0.5]), per unit length; with
--max-l1 it exits with status 1 if the last frame's density error passes the bound.
"""
import argparse
import math
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from vtk_frames import frames, read_frame  # noqa: E402


def star_state(left, right, gamma):
    """(p*, u*) of the Riemann problem with states (rho, u, p) left and right."""
    (rl, ul, pl), (rr, ur, pr) = left, right
    cl, cr = math.sqrt(gamma * pl / rl), math.sqrt(gamma * pr / rr)

    def f(p, r, pk, ck):
        if p > pk:  # shock
            a, b = 2.0 / ((gamma + 1.0) * r), (gamma - 1.0) / (gamma + 1.0) * pk
            return (p - pk) * math.sqrt(a / (p + b)), math.sqrt(a / (p + b)) * (1.0 - 0.5 * (p - pk) / (b + p))
        g = (gamma - 1.0) / (2.0 * gamma)  # rarefaction
        return 2.0 * ck / (gamma - 1.0) * ((p / pk) ** g - 1.0), (p / pk) ** (-(gamma + 1.0) / (2.0 * gamma)) / (r * ck)

    p = max(1e-12, 0.5 * (pl + pr))
    for _ in range(100):
        fl, dl = f(p, rl, pl, cl)
        fr, dr = f(p, rr, pr, cr)
        step = (fl + fr + ur - ul) / (dl + dr)
        p = max(1e-12, p - step)
        if abs(step) < 1e-14 * p:
            break
    fl, _ = f(p, rl, pl, cl)
    fr, _ = f(p, rr, pr, cr)
    return p, 0.5 * (ul + ur) + 0.5 * (fr - fl)


def exact(x, t, left, right, gamma, x0=0.0):
    """rho, u, p at the points x at time t > 0."""
    (rl, ul, pl), (rr, ur, pr) = left, right
    ps, us = star_state(left, right, gamma)
    g1, g2 = (gamma - 1.0) / (gamma + 1.0), (gamma - 1.0) / (2.0 * gamma)
    out = np.empty((3, len(x)))
    for k, xi in enumerate((np.asarray(x) - x0) / t):
        if xi < us:  # left of the contact
            r, u, p, c = rl, ul, pl, math.sqrt(gamma * pl / rl)
            if ps > p:  # left shock
                s = u - c * math.sqrt((gamma + 1.0) / (2.0 * gamma) * ps / p + g2)
                out[:, k] = (r * (ps / p + g1) / (g1 * ps / p + 1.0), us, ps) if xi > s else (r, u, p)
            else:  # left rarefaction
                cs = c * (ps / p) ** g2
                if xi < u - c:
                    out[:, k] = (r, u, p)
                elif xi > us - cs:
                    out[:, k] = (r * (ps / p) ** (1.0 / gamma), us, ps)
                else:
                    uf = 2.0 / (gamma + 1.0) * (c + (gamma - 1.0) / 2.0 * u + xi)
                    cf = 2.0 / (gamma + 1.0) * (c + (gamma - 1.0) / 2.0 * (u - xi))
                    out[:, k] = (r * (cf / c) ** (2.0 / (gamma - 1.0)), uf, p * (cf / c) ** (1.0 / g2))
        else:  # right of the contact
            r, u, p, c = rr, ur, pr, math.sqrt(gamma * pr / rr)
            if ps > p:  # right shock
                s = u + c * math.sqrt((gamma + 1.0) / (2.0 * gamma) * ps / p + g2)
                out[:, k] = (r * (ps / p + g1) / (g1 * ps / p + 1.0), us, ps) if xi < s else (r, u, p)
            else:  # right rarefaction
                cs = c * (ps / p) ** g2
                if xi > u + c:
                    out[:, k] = (r, u, p)
                elif xi < us + cs:
                    out[:, k] = (r * (ps / p) ** (1.0 / gamma), us, ps)
                else:
                    uf = 2.0 / (gamma + 1.0) * (-c + (gamma - 1.0) / 2.0 * u + xi)
                    cf = 2.0 / (gamma + 1.0) * (c - (gamma - 1.0) / 2.0 * (u - xi))
                    out[:, k] = (r * (cf / c) ** (2.0 / (gamma - 1.0)), uf, p * (cf / c) ** (1.0 / g2))
    return out


def gamma_of(run):
    """gamma from the case file named in RUN/run.json (1.4 if it cannot be read)."""
    import json
    import tomllib

    try:
        case = json.loads((run / "run.json").read_text())["case_file"]
        doc = tomllib.loads(pathlib.Path(case).read_text())
        for t in doc.get("terms", []):
            if t.get("type") == "spam":
                return float(t["eos"].get("gamma", 2.0))
    except (OSError, KeyError, ValueError):
        pass
    return 1.4


def fields(path):
    points, rho = read_frame(path, "density")
    _, v = read_frame(path, "velocity")
    _, p = read_frame(path, "pressure")
    order = np.argsort(points[:, 0])
    return points[order, 0], rho[order], v[order, 0], p[order]


def main():
    a = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    a.add_argument("run", type=pathlib.Path)
    a.add_argument("--gamma", type=float, help="default: the case's eos.gamma")
    a.add_argument("--window", type=float, nargs=2, default=(-0.5, 0.5), help="the region of interest (default -0.5 0.5)")
    a.add_argument("-o", "--output", type=pathlib.Path, help="a PNG of the last frame against the exact solution")
    a.add_argument("--max-l1", type=float, help="exit with status 1 if the last frame's density L1 error passes this")
    args = a.parse_args()
    gamma = args.gamma or gamma_of(args.run)
    listed = frames(args.run)
    lo, hi = args.window
    # The states at the window's ends at t = 0 (the tube's open ends lie beyond them).
    x, rho, v, p = fields(listed[0][1])
    i, j = np.argmin(np.abs(x - lo)), np.argmin(np.abs(x - hi))
    left, right = (rho[i], v[i], p[i]), (rho[j], v[j], p[j])
    ps, us = star_state(left, right, gamma)
    print(f"left (rho, u, p) = {left}, right {right}, gamma {gamma}: p* = {ps:.6f}, u* = {us:.6f}")
    print("time,l1_density,l1_velocity,l1_pressure")
    last = None
    for t, path in listed[1:]:
        x, rho, v, p = fields(path)
        inside = (x >= lo) & (x <= hi)
        ref = exact(x[inside], t, left, right, gamma)
        # L1 per unit length: the mean absolute error over the particles (evenly spaced before
        # the flow moved them; the rule is the particles' own, as in the SPH literature).
        l1 = [np.mean(np.abs(f[inside] - r)) * (hi - lo) for f, r in zip((rho, v, p), ref)]
        print(f"{t:g},{l1[0]:.5f},{l1[1]:.5f},{l1[2]:.5f}")
        last = (t, x, rho, v, p, l1)
    if args.output and last:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        t, x, rho, v, p, _ = last
        xx = np.linspace(lo, hi, 1000)
        ref = exact(xx, t, left, right, gamma)
        fig, axes = plt.subplots(1, 3, figsize=(11, 3.5))
        for ax, f, r, name in zip(axes, (rho, v, p), ref, ("density", "velocity", "pressure")):
            ax.plot(x, f, ".", ms=2, label="SPAM")
            ax.plot(xx, r, "-", lw=1, color="k", label="exact")
            ax.set_xlim(lo, hi)
            span = r.max() - r.min()
            ax.set_ylim(r.min() - 0.1 * span, r.max() + 0.1 * span)
            ax.set_xlabel("x")
            ax.set_title(name)
        axes[0].legend(fontsize=8)
        fig.suptitle(f"Sod's shock tube at t = {t:g}")
        fig.tight_layout()
        fig.savefig(args.output, dpi=120)
        print(f"wrote {args.output}")
    if args.max_l1 is not None and last and last[5][0] > args.max_l1:
        sys.exit(f"sod.py: the density L1 error {last[5][0]:.5f} passes --max-l1 {args.max_l1}")


if __name__ == "__main__":
    main()
