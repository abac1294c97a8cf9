#!/usr/bin/env python3
"""Work-precision diagrams: the error of a run against its cost (wall time), log-log, for four
families of spam-run runs, each with a reference to measure the error against:

  chain        cases/harmonic-chain, rk4 / gear / verlet x dt: the phase-space error at the end,
               max_i |(x_i, v_i / omega) - exact| / A, against the exact normal mode
               x_i = i d + A sin(k (i - 1)) cos(omega t), omega = 2 sqrt(kappa / m) sin(k / 2)
               (Eq. 11), and the largest energy error |E(t) - E(0)| / E(0). The case's wave,
               amplitude and time on a chain of 7001 atoms (1000 of its wavelengths: the same exact
               solution at every atom), so that the integration, not the fixed ~0.05 s of start-up
               and output, is what is timed: the case's own 8 atoms take 0.05-0.2 s at every dt.
  column_md    cases/column-md at its test's reduced size (20 x 40 = 800 particles), made
               conservative: the rescaling to kT = 0.5 once, after the first step, then t = 40.96
               with no friction, both walls, x periodic; rk4 / gear / verlet x dt: the largest
               |E(t) - E(t_1)| per particle.
  spam_column  cases/column-spam-equilibrium (small.toml, scaled to 500, 1125, 2000 and 4500
               particles at the case's mean density 8/5 and aspect ratio 5, h = 3, RK4 dt = 0.05,
               t = 300 averaged from 240 as in tests/test_column_spam.cpp): the density profile
               against the exact hydrostatic one, rho(y) = [2 + sqrt(1 + 6 g (H - y))] / 3, in the
               interior h <= y <= H - 2h.
  dam_break    cases/dam-break (n^2 = 2) scaled to column widths a = 12, 25, 50 dp (288, 1250,
               5000 particles; g = 1 / a, the hydrostatic start and the gauge at a / 5 up the left
               wall scaled with it), to T = t sqrt(2 g / a) = 3; the leapfrog at the case's fixed
               dt = 0.0125 (Courant number c0 dt / h = 0.125), the leapfrog with an adaptive step
               (integrator.adaptive, courant 0.2), RK4 at dt = 0.02 (Courant 0.2), and the
               adaptive leapfrog with Lucy's kernel and the cubic spline at the same range: the RMS
               relative error of the surge front Z = x / a against Martin & Moyce (1952) for
               T <= 3 (the measure of tests/test_dam_break.cpp and postproc/dam_break.py), and
               the RMS differences of Z(T) and of the gauge pressure p / (rho0 g a) from the
               finest run (a = 50, fixed-step leapfrog) over 0.2 <= T <= 3.

Writes OUT/work_precision_<family>.png and .csv (the measured points, one row a run) and prints
per family, for a few target errors, the wall time each method needs (log-log interpolation on
its cost-error front). Runs one spam-run at a time, single-threaded (--threads 1), in a scratch
directory. Cost is run.json's `wall_seconds` (the run loop with its output, not the process
start), the fastest of --repeat runs of a point; the CSV adds that process's CPU seconds.
--from-csv redraws the figures and the tables from the CSVs in OUT without running anything.

    /usr/bin/python3 postproc/work_precision.py                 # into docs/: 5 min CPU, 8 min on a busy 2-core machine
    /usr/bin/python3 postproc/work_precision.py --quick --check # into out/work-precision-quick/: 5 s CPU
"""
import argparse
import csv
import json
import math
import pathlib
import resource
import shutil
import subprocess
import sys
import tempfile
import tomllib

import numpy as np

from fig4_energy_error import read_thermo, slope
from figures import plt, save

ROOT = pathlib.Path(__file__).resolve().parent.parent
INTEGRATORS = ["rk4", "gear", "verlet"]
STYLE = {"rk4": ("tab:blue", "o"), "gear": ("tab:green", "s"), "verlet": ("tab:red", "^")}
FAMILIES = ["chain", "column_md", "spam_column", "dam_break"]
WALL = "wall time (s), one thread, fastest of the repeats"


# --- running spam-run ------------------------------------------------------------------------

def toml_value(v):
    """A Python value (as tomllib reads it) as an inline TOML value for --set."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ",".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ",".join(f"{k}={toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {v!r} as TOML")


def spam_run(a, case, out, sets, repeat=1):
    """Runs `case` with the --set overrides `repeat` times into the fresh directory `out`; returns
    the last run.json with `wall_seconds` the fastest run's, `wall_all` every run's and
    `cpu_seconds` the fastest process's user + system time. A run that stops (exit status 1) is
    returned with its `exit`; a refused case (2) or another error (3) raises."""
    args = [a.spam_run, str(case), "-q", "-o", str(out), "--threads", str(a.threads)]
    for s in sets:
        args += ["--set", s]
    walls, cpus = [], []
    for _ in range(repeat):
        shutil.rmtree(out, ignore_errors=True)
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        p = subprocess.run(args, capture_output=True, text=True)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if p.returncode not in (0, 1):
            raise RuntimeError(f"{' '.join(args)}\nexit {p.returncode}: {p.stderr.strip()}")
        info = json.loads((out / "run.json").read_text())
        walls.append(info["wall_seconds"])
        cpus.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
        if info["exit"] != "completed":
            break  # a stop is deterministic: no need to time it again
    info["wall_all"] = walls
    info["wall_seconds"] = min(walls)
    info["cpu_seconds"] = cpus[walls.index(min(walls))]
    return info


def status_of(info):
    return "ok" if info["exit"] == "completed" else info["exit"]


def read_case(path):
    with open(path, "rb") as f:
        return tomllib.load(f)


def write_csv(path, rows):
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    print(path)


def read_csv(path):
    """The rows of a CSV written by write_csv, numbers as numbers."""
    def value(s):
        for kind in (int, float):
            try:
                return kind(s)
            except ValueError:
                pass
        return s
    with open(path, newline="") as f:
        return [{k: value(v) for k, v in r.items()} for r in csv.DictReader(f)]


# --- the cost-error front and the cost of a target error --------------------------------------

def front(points):
    """The (cost, error) pairs on the lower-left front: by cost, each more accurate than every
    cheaper one."""
    out = []
    for c, e in sorted(points):
        if e > 0 and math.isfinite(e) and (not out or e < out[-1][1]):
            out.append((c, e))
    return out


def cost_for(points, target):
    """The cost at which the front of `points` reaches `target`, interpolated log-log between the
    runs either side; None if no run is that accurate, the cheapest run's cost if all are."""
    f = front(points)
    if not f or f[-1][1] > target:
        return None
    if f[0][1] <= target:
        return f[0][0]
    for (c0, e0), (c1, e1) in zip(f, f[1:]):
        if e1 <= target < e0:
            s = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(c0) + s * (math.log(c1) - math.log(c0)))
    return None


def summary(title, rows, error, targets):
    """Prints, for each target error, the wall time each integrator needs, and the cheapest."""
    print(f"\n{title}: wall seconds to reach {error} <= target (interpolated on each front)")
    print("  target  " + "".join(f"{g:>10}" for g in INTEGRATORS) + "   cheapest")
    for t in targets:
        costs = {g: cost_for([(r["wall_seconds"], r[error]) for r in rows if r["integrator"] == g and r["status"] == "ok"], t)
                 for g in INTEGRATORS}
        cells = "".join(f"{c:10.3g}" if c is not None else f"{'-':>10}" for c in costs.values())
        known = {g: c for g, c in costs.items() if c is not None}
        best = min(known, key=known.get) if known else "-"
        print(f"  {t:6.0e}  {cells}   {best}")


def plot_integrators(ax, rows, key, label_every=False):
    """One line per integrator of `key` against wall time; dt labels at the ends (or everywhere)."""
    for integrator in INTEGRATORS:
        pts = [r for r in rows if r["integrator"] == integrator and r["status"] == "ok"]
        if not pts:
            continue
        colour, marker = STYLE[integrator]
        ax.loglog([r["wall_seconds"] for r in pts], [r[key] for r in pts], marker=marker, color=colour, label=integrator)
        for r in pts if label_every else (pts[0], pts[-1]):
            ax.annotate(f"{r['dt']:g}", (r["wall_seconds"], r[key]), fontsize=7, color=colour,
                        textcoords="offset points", xytext=(4, 3))
    left_out = [f"{r['integrator']} dt = {r['dt']:g}" for r in rows if r["status"] != "ok"]
    if left_out:
        ax.text(0.02, 0.02, "not drawn (status in the CSV): " + ", ".join(left_out), transform=ax.transAxes,
                fontsize=7, va="bottom")
    ax.set_xlabel(WALL)
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize="small")


# --- the harmonic chain ----------------------------------------------------------------------

CHAIN_CASE = ROOT / "cases/harmonic-chain/case.toml"


def chain_mode():
    """The case's standing wave: amplitude, wavenumber (per atom), omega, spacing, wavelength."""
    c = read_case(CHAIN_CASE)
    (wave,) = [i for i in c["initial"] if i["type"] == "sine_wave" and i["field"] == "displacement"]
    (bonds,) = [t for t in c["terms"] if t["type"] == "harmonic_bonds"]
    k = 2.0 * math.pi / wave["wavelength"]
    omega = 2.0 * math.sqrt(bonds["stiffness"] / c["particles"].get("mass", 1.0)) * math.sin(k / 2.0)  # Eq. 11
    return wave["amplitude"], k, omega, c["particles"]["spacing"], wave["wavelength"], c["stages"][0]["duration"]


def run_chain(a, scratch):
    from vtk_frames import frames, read_frame  # VTK only where runs are read

    amplitude, k, omega, d, wavelength, duration = chain_mode()
    atoms = a.chain_atoms or (701 if a.quick else 7001)
    if wavelength != round(wavelength) or (atoms - 1) % round(wavelength):
        sys.exit(f"--chain-atoms {atoms}: rigid ends need N - 1 a multiple of the wavelength {wavelength:g}")
    steps = [0.02, 0.04, 0.08, 0.16] if a.quick else [0.005, 0.01, 0.02, 0.04, 0.08, 0.16, 0.32, 0.64]
    rows = []
    for integrator in INTEGRATORS:
        for dt in steps:
            out = scratch / f"chain_{integrator}_{dt}"
            info = spam_run(a, CHAIN_CASE, out, [f"integrator.type={integrator}", f"integrator.dt={dt}",
                                                 f"particles.count={atoms}", f"stages.0.frame_interval={duration}"], a.repeat)
            phase = energy = float("nan")
            status = status_of(info)
            if status == "ok":
                t_end, path = frames(out)[-1]
                x, ids = read_frame(path, "id")
                _, v = read_frame(path, "velocity")
                i = ids.astype(float)  # id 0 is atom 1, at x = d
                shape = amplitude * np.sin(k * i)
                dx = x[:, 0] - ((i + 1.0) * d + shape * math.cos(omega * t_end))
                dv = v[:, 0] + omega * shape * math.sin(omega * t_end)
                phase = float(np.max(np.hypot(dx, dv / omega)) / amplitude)
                _, e = read_thermo(out / "thermo.csv")
                energy = max(abs(ei - e[0]) for ei in e) / e[0]
                # No energy limit is set in the case: a run that blew up completes (Gear at
                # dt = 0.64). It stays in the CSV, out of the fronts.
                if not phase <= 2.0:
                    status = "unstable (completed)"
            rows.append({"integrator": integrator, "dt": dt, "atoms": atoms, "time": info["time"], "steps": info["steps"],
                         "rate_evaluations": info["rate_evaluations"], "wall_seconds": info["wall_seconds"],
                         "wall_max_seconds": max(info["wall_all"]), "cpu_seconds": info["cpu_seconds"],
                         "phase_error": phase, "energy_error": energy, "status": status})
            print(f"chain {integrator:6} dt {dt:<6} wall {info['wall_seconds']:.3f} s  phase error {phase:.3g}  "
                  f"energy error {energy:.3g}  {status}", flush=True)
    return rows


def plot_chain(rows, out):
    amplitude, _, _, _, wavelength, _ = chain_mode()
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.4))
    plot_integrators(axes[0], rows, "phase_error")
    axes[0].set_ylabel(f"max_i |(x_i, v_i / omega) - exact| / A at t = {rows[0]['time']:g}", fontsize="small")
    plot_integrators(axes[1], rows, "energy_error")
    axes[1].set_ylabel("max_t |E(t) - E(0)| / E(0)", fontsize="small")
    fig.suptitle(f"Harmonic chain, rigid ends, {rows[0]['atoms']} atoms, wavelength {wavelength:g}, A = {amplitude:g}: "
                 "error against cost (labels: dt)", fontsize="medium")
    save(fig, out / "work_precision_chain.png")
    summary("chain", rows, "phase_error", [1e-1, 1e-2, 1e-3, 1e-4, 1e-6, 1e-8])
    summary("chain", rows, "energy_error", [1e-2, 1e-4, 1e-6, 1e-8, 1e-10])


def check_chain(rows):
    """Global orders: the phase error at fixed t goes as dt^4 (RK4), dt^2 (Verlet) and, as measured,
    dt^5 for Gear's five-value predictor-corrector on this linear chain. Fitted where it lies
    between the round-off floor (positions up to N d = 7001 carry ~1e-12 absolute round-off a
    step: 1e-9 ... 1e-8 of A after 1e4 steps) and 0.1 (it saturates at 2)."""
    failed = []
    for integrator, order, tol in (("rk4", 4.0, 0.3), ("gear", 5.0, 0.4), ("verlet", 2.0, 0.2)):
        pts = [(r["dt"], r["phase_error"]) for r in rows
               if r["integrator"] == integrator and r["status"] == "ok" and 1e-7 < r["phase_error"] < 0.1]
        s = slope(*zip(*pts)) if len(pts) >= 2 else float("nan")
        print(f"check: {integrator} phase error against dt over {len(pts)} steps, fitted slope {s:.3f} "
              f"(expected {order:g} +- {tol:g})")
        if not abs(s - order) <= tol:
            failed.append(integrator)
    if failed:
        print(f"check failed for {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


# --- the MD column -----------------------------------------------------------------------------

def run_column_md(a, scratch):
    case = ROOT / "cases/column-md/case.toml"
    c = read_case(case)
    columns, nrows, top = 20, 40, 36.0  # the reduced column of tests/test_column_md.cpp
    particles = columns * nrows
    terms = []
    for t in c["terms"]:
        if t["type"] == "friction":
            continue  # dissipative, and refused by Verlet
        t = {key: v for key, v in t.items() if key != "stages"}  # both walls throughout
        if t["type"] == "wall" and t.get("side") == "upper":
            t["position"] = top
        terms.append(t)
    first = c["stages"][0]["name"]  # the case's rescaling belongs to this stage
    duration = 2.56 if a.quick else 40.96
    steps = [0.005, 0.01] if a.quick else [0.00125, 0.0025, 0.005, 0.01, 0.02, 0.04]
    rows = []
    for integrator in INTEGRATORS:
        for dt in steps:
            out = scratch / f"column_md_{integrator}_{dt}"
            # One step of the first stage (its operation rescales to kT = 0.5), then the conservative one.
            stages = [{"name": first, "duration": dt, "thermo_interval": dt},
                      {"name": "conservative", "duration": duration, "thermo_interval": 0.16, "frame_interval": duration}]
            info = spam_run(a, case, out, [f"particles.columns={columns}", f"particles.rows={nrows}",
                                           f"box.hi=[{float(columns)},60.0]", f"terms={toml_value(terms)}",
                                           f"stages={toml_value(stages)}", f"integrator.type={integrator}",
                                           f"integrator.dt={dt}"], a.repeat)
            error = float("nan")
            if info["exit"] == "completed":
                t, e = read_thermo(out / "thermo.csv")
                e = [ei for ti, ei in zip(t, e) if ti >= dt - 1e-12]  # from the end of the first step
                error = max(abs(ei - e[0]) for ei in e) / particles
            rows.append({"integrator": integrator, "dt": dt, "particles": particles, "time": duration, "steps": info["steps"],
                         "rate_evaluations": info["rate_evaluations"], "neighbour_builds": info["neighbour_builds"],
                         "wall_seconds": info["wall_seconds"], "wall_max_seconds": max(info["wall_all"]),
                         "cpu_seconds": info["cpu_seconds"], "energy_error_per_particle": error, "status": status_of(info)})
            print(f"column_md {integrator:6} dt {dt:<7} wall {info['wall_seconds']:.3f} s  |dE|/N {error:.3g}  "
                  f"neighbour builds {info['neighbour_builds']}  {rows[-1]['status']}", flush=True)
    return rows


def plot_column_md(rows, out):
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    plot_integrators(ax, rows, "energy_error_per_particle", label_every=True)
    ax.set_ylabel("max_t |E(t) - E(t_1)| / N   (kT = 0.5)")
    ax.set_title(f"MD column, {rows[0]['particles']} particles, conservative, t = {rows[0]['time']:g} (labels: dt)",
                 fontsize="medium")
    save(fig, out / "work_precision_column_md.png")
    summary("column_md", rows, "energy_error_per_particle", [1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6])


# --- the SPAM column -------------------------------------------------------------------------

def hydrostatic_height(mass_per_width, g):
    """H with int_0^H rho dy = mass_per_width for rho = [2 + sqrt(1 + 6 g (H - y))] / 3 (bisection)."""
    def mass(H):
        return 2.0 * H / 3.0 + ((1.0 + 6.0 * g * H) ** 1.5 - 1.0) / (27.0 * g)
    lo, hi = 0.0, mass_per_width  # rho >= 1
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if mass(mid) < mass_per_width else (lo, mid)
    return 0.5 * (lo + hi)


def run_spam_column(a, scratch):
    case = ROOT / "cases/column-spam-equilibrium/small.toml"
    c = read_case(case)
    spacing, columns0, rows0 = c["particles"]["spacing"], c["particles"]["columns"], c["particles"]["rows"]
    width0 = c["box"]["hi"][0]
    (fluid,) = [t for t in c["terms"] if t["type"] == "spam"]
    gravity = next(i for i, t in enumerate(c["terms"]) if t["type"] == "gravity")
    profile = next(i for i, d in enumerate(c["diagnostics"]) if d["type"] == "profile")
    h, dt = fluid["h"], c["integrator"]["dt"]
    g0 = -c["terms"][gravity]["acceleration"][1]
    # g H fixes the mean density (8/5 in the case): keep it, and the aspect ratio, at every size.
    gH = g0 * hydrostatic_height(columns0 * rows0 / width0, g0)
    mean_density = columns0 * rows0 / width0 / hydrostatic_height(columns0 * rows0 / width0, g0)
    duration, start = (20.0, 10.0) if a.quick else (300.0, 240.0)
    scales = [1.0] if a.quick else [1.0, 1.5, 2.0, 3.0]
    rows = []
    for s in scales:
        columns, nrows = round(columns0 * s), round(rows0 * s)
        width, n = columns * spacing, columns * nrows
        g = gH / (n / width / mean_density)
        H = hydrostatic_height(n / width, g)
        top = 10.0 * math.ceil(H / 10.0) + 20.0  # the box and the profile's range
        out = scratch / f"spam_column_{n}"
        info = spam_run(a, case, out, [f"particles.columns={columns}", f"particles.rows={nrows}", f"box.hi=[{width!r},{top!r}]",
                                       f"terms.{gravity}.acceleration=[0.0,{-g!r}]", f"diagnostics.{profile}.to={top!r}",
                                       f"diagnostics.{profile}.start={start!r}", f"stages.0.duration={duration!r}",
                                       f"stages.0.frame_interval={duration!r}"], 1)
        e = np.array([np.nan])
        if info["exit"] == "completed":
            errors = []
            with open(out / "profile.csv", newline="") as f:
                for r in csv.DictReader(f):
                    y, rho = float(r["y"]), float(r["density"])
                    if h <= y <= H - 2.0 * h and int(r["samples"]) > 0:
                        errors.append(rho / ((2.0 + math.sqrt(1.0 + 6.0 * g * (H - y))) / 3.0) - 1.0)
            e = np.array(errors)
        rows.append({"particles": n, "width": width, "g": g, "height": H, "h_over_H": h / H, "dt": dt, "time": duration,
                     "average_from": start, "steps": info["steps"], "neighbour_builds": info["neighbour_builds"],
                     "wall_seconds": info["wall_seconds"], "cpu_seconds": info["cpu_seconds"], "bins": len(e),
                     "largest_error": float(np.max(np.abs(e))), "rms_error": float(np.sqrt(np.mean(e ** 2))),
                     "mean_error": float(np.mean(e)), "status": status_of(info)})
        r = rows[-1]
        print(f"spam_column N {n:5}  W {width:g}  g {g:.5g}  H {H:.4g}  wall {r['wall_seconds']:.2f} s  "
              f"cpu {r['cpu_seconds']:.2f} s  largest {r['largest_error']:.3g}  rms {r['rms_error']:.3g}  "
              f"mean {r['mean_error']:.3g}  {r['status']}", flush=True)
    return rows


def plot_spam_column(rows, out):
    rows = [r for r in rows if r["status"] == "ok"]
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    wall = [r["wall_seconds"] for r in rows]
    ax.loglog(wall, [r["largest_error"] for r in rows], "o-", color="tab:purple", label="largest |rho / rho_exact - 1|")
    ax.loglog(wall, [r["rms_error"] for r in rows], "s--", color="tab:orange", label="rms over the interior bins")
    for r in rows:
        ax.annotate(f"N = {r['particles']}", (r["wall_seconds"], r["largest_error"]), fontsize=7,
                    textcoords="offset points", xytext=(4, 4))
    if len(rows) >= 2:
        ax.text(0.02, 0.02, f"fitted: rms error ~ (wall time)^{slope(wall, [r['rms_error'] for r in rows]):.2f}, "
                f"~ N^{slope([r['particles'] for r in rows], [r['rms_error'] for r in rows]):.2f}",
                transform=ax.transAxes, fontsize=8)
    ax.set_xlabel(WALL.replace(", fastest of the repeats", ""))
    ax.set_ylabel("relative density error, h <= y <= H - 2h")
    ax.set_title(f"SPAM column (Lucy h = 3, RK4 dt = {rows[0]['dt']:g}, t = {rows[0]['time']:g}) "
                 "against the exact hydrostatic profile", fontsize="small")
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize="small")
    save(fig, out / "work_precision_spam_column.png")


# --- the dam break ----------------------------------------------------------------------------

DAM_BREAK_METHODS = {  # name: (colour, marker, --set overrides)
    "leapfrog": ("tab:red", "^", ["integrator.type=leapfrog", "integrator.dt=0.0125"]),
    "leapfrog adaptive": ("tab:purple", "D", ["integrator.type=leapfrog", "integrator.dt=0.1", "integrator.adaptive.courant=0.2"]),
    "rk4": ("tab:blue", "o", ["integrator.type=rk4", "integrator.dt=0.02"]),
    # The other kernels at the same range h = 3 dp (and the probes with them), the adaptive step.
    "adaptive, Lucy": ("tab:olive", "v", ["integrator.type=leapfrog", "integrator.dt=0.1", "integrator.adaptive.courant=0.2",
                                          "terms.0.kernel=lucy", "diagnostics.1.kernel=lucy"]),
    "adaptive, cubic spline": ("tab:cyan", "s", ["integrator.type=leapfrog", "integrator.dt=0.1", "integrator.adaptive.courant=0.2",
                                                 "terms.0.kernel=cubic_spline", "diagnostics.1.kernel=cubic_spline"]),
}


def dam_break_sets(width):
    """The --set overrides that scale cases/dam-break to a column of `width` dp, g = 1 / width,
    run to T = 3 (whole thermo intervals of 0.5), as tests/test_dam_break.cpp scales it."""
    g, c0 = 1.0 / width, 30.0
    duration = math.ceil(3.0 / math.sqrt(2.0 * g / width) / 0.5 + 1.0) * 0.5
    return [f"particles.columns={width}", f"particles.rows={2 * width}", f"box.hi=[{6.0 * width!r},{3.0 * width!r}]",
            f"terms.0.mirrors.2.offset={-6.0 * width!r}", f"operations.2.position={6.0 * width!r}",
            f"terms.0.gravity.acceleration=[0.0,{-g!r}]", f"initial.0.value={1.0 + g * 2.0 * width / c0 ** 2!r}",
            f"initial.0.gradient=[0.0,{-g / c0 ** 2!r}]", f"diagnostics.1.points=[[0.0,{width / 5.0!r}]]",
            f"stages.0.duration={duration!r}", f"stages.0.frame_interval={duration!r}"]


def run_dam_break(a, scratch):
    from dam_break import MARTIN_MOYCE

    widths = [12] if a.quick else [12, 25, 50]
    series, rows = {}, []
    for width in widths:
        g = 1.0 / width
        for method, (_, _, sets) in DAM_BREAK_METHODS.items():
            out = scratch / f"dam_break_{width}_{method.replace(' ', '_')}"
            info = spam_run(a, ROOT / "cases/dam-break/case.toml", out, dam_break_sets(width) + sets, 1)
            error = float("nan")
            if info["exit"] == "completed":
                with open(out / "thermo.csv", newline="") as f:
                    r = list(csv.DictReader(f))
                T = np.array([float(x["time"]) for x in r]) * math.sqrt(2.0 * g / width)
                Z = np.array([float(x["front_position"]) for x in r]) / width
                P = np.array([float(x["wall_low_pressure"]) for x in r]) / (g * width)
                series[(width, method)] = (T, Z, P)
                error = math.sqrt(np.mean([(np.interp(Tm, T, Z) / Zm - 1.0) ** 2 for Tm, Zm in MARTIN_MOYCE if Tm <= 3.0]))
            rows.append({"method": method, "width": width, "particles": 2 * width * width, "time": info["time"],
                         "steps": info["steps"], "rate_evaluations": info["rate_evaluations"],
                         "wall_seconds": info["wall_seconds"], "cpu_seconds": info["cpu_seconds"],
                         "front_error_experiment": error, "status": status_of(info)})
            print(f"dam_break a {width:3}  {method:22} steps {info['steps']:6}  wall {info['wall_seconds']:7.2f} s  "
                  f"front vs Martin & Moyce {error:.4f}  {rows[-1]['status']}", flush=True)
    finest = series.get((widths[-1], "leapfrog"))
    grid = np.linspace(0.2, 3.0, 57)
    for r in rows:
        own = series.get((r["width"], r["method"]))
        front = pressure = float("nan")
        if own is not None and finest is not None:
            T, Z, P = own
            front = float(np.sqrt(np.mean((np.interp(grid, T, Z) - np.interp(grid, finest[0], finest[1])) ** 2)))
            pressure = float(np.sqrt(np.mean((np.interp(grid, T, P) - np.interp(grid, finest[0], finest[2])) ** 2)))
        r["front_difference_finest"], r["pressure_difference_finest"] = front, pressure
    return rows


def plot_dam_break(rows, out):
    finest = max(r["width"] for r in rows)
    fig, axes = plt.subplots(1, 3, figsize=(14.0, 4.4))
    keys = [("front_error_experiment", "RMS relative front error against Martin & Moyce, T <= 3"),
            ("front_difference_finest", f"RMS |Z - Z_finest|, 0.2 <= T <= 3 (finest: a = {finest}, leapfrog)"),
            ("pressure_difference_finest", "RMS |p - p_finest| / (rho0 g a) at the gauge a / 5 up the wall")]
    for ax, (key, label) in zip(axes, keys):
        for method, (colour, marker, _) in DAM_BREAK_METHODS.items():
            pts = [r for r in rows if r["method"] == method and r["status"] == "ok" and r[key] > 0 and math.isfinite(r[key])]
            if not pts:
                continue
            ax.loglog([r["wall_seconds"] for r in pts], [r[key] for r in pts], marker=marker, color=colour, label=method)
            for r in pts:
                ax.annotate(f"a = {r['width']}", (r["wall_seconds"], r[key]), fontsize=7, color=colour,
                            textcoords="offset points", xytext=(4, 3))
        ax.set_xlabel(WALL.replace(", fastest of the repeats", ""))
        ax.set_ylabel(label, fontsize="small")
        ax.grid(True, which="major", alpha=0.3)
        ax.legend(fontsize="small")
    fig.suptitle("Dam break, n^2 = 2 (Tait c0 = 30, Wendland C2 unless named, h = 3 dp, delta-SPH 0.1, alpha = 0.1): "
                 "error against cost (labels: column width a in dp)", fontsize="medium")
    save(fig, out / "work_precision_dam_break.png")
    print("\ndam_break: steps and wall seconds by method and width")
    for r in rows:
        print(f"  a {r['width']:3}  {r['method']:22} steps {r['steps']:6}  wall {r['wall_seconds']:7.2f} s  "
              f"vs experiment {r['front_error_experiment']:.4f}  front vs finest {r['front_difference_finest']:.3g}  "
              f"pressure vs finest {r['pressure_difference_finest']:.3g}")


RUN = {"chain": run_chain, "column_md": run_column_md, "spam_column": run_spam_column, "dam_break": run_dam_break}
PLOT = {"chain": plot_chain, "column_md": plot_column_md, "spam_column": plot_spam_column, "dam_break": plot_dam_break}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--spam-run", default=str(ROOT / "build/bin/spam-run"), help="the spam-run executable")
    p.add_argument("--out", type=pathlib.Path, default=None,
                   help="directory for the PNGs and CSVs (default docs/; with --quick out/work-precision-quick/)")
    p.add_argument("--quick", action="store_true", help="a reduced sweep (seconds per family), for the tests")
    p.add_argument("--families", default=",".join(FAMILIES), help=f"comma-separated, of {', '.join(FAMILIES)}")
    p.add_argument("--repeat", type=int, default=None,
                   help="runs per chain and MD point, the fastest timed (default 3, quick 1); SPAM points run once")
    p.add_argument("--threads", type=int, default=1, help="spam-run --threads (default 1)")
    p.add_argument("--chain-atoms", type=int, default=None, help="atoms in the chain (default 7001, quick 701)")
    p.add_argument("--scratch", type=pathlib.Path, default=None, help="keep the runs here (default: a temporary directory)")
    p.add_argument("--from-csv", action="store_true", help="redraw from OUT/work_precision_*.csv, running nothing")
    p.add_argument("--check", action="store_true", help="chain: fail unless the errors converge at the methods' orders")
    a = p.parse_args()
    a.repeat = a.repeat or (1 if a.quick else 3)
    a.out = a.out or ROOT / ("out/work-precision-quick" if a.quick else "docs")  # a quick sweep never replaces docs/
    families = [f.strip() for f in a.families.split(",") if f.strip()]
    if unknown := set(families) - set(FAMILIES):
        p.error(f"unknown families {', '.join(sorted(unknown))}")

    status = 0
    with tempfile.TemporaryDirectory(prefix="work-precision-") as tmp:
        scratch = a.scratch or pathlib.Path(tmp)
        scratch.mkdir(parents=True, exist_ok=True)
        for family in families:
            table = a.out / f"work_precision_{family}.csv"
            if a.from_csv:
                rows = read_csv(table)
            else:
                rows = RUN[family](a, scratch)
                write_csv(table, rows)
            PLOT[family](rows, a.out)
            if a.check and family == "chain":
                status |= check_chain(rows)
    return status


if __name__ == "__main__":
    sys.exit(main())
