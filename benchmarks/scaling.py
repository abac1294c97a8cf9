#!/usr/bin/env python3
"""Time per particle-step and memory per particle from 10^3 to 10^6 particles, for MD and SPAM.

Runs spam-run on periodic 2D triangular lattices of n x n particles (spacing 1, density
sqrt(4/3)), one size at a time, each in its own process:
  md    the Hoover pair potential (Eq. 27), velocity Verlet, dt = 0.01, kT = 0.5 Maxwell start;
  spam  the SPAM fluid P = rho^2 / 2 with Lucy's kernel h = 3 (about 28 neighbours), RK4,
        dt = 0.05, a small random velocity;
each for s = max(--min-steps, --work / (N evaluations per step)) steps, so that every size
goes through at least the same first steps from the lattice (the neighbour list's rebuild rate
settles over them) and small sizes run long enough to time. Time per particle-step: the run's
stepping alone (run.json loop_seconds: no start-up, first and last frames or checkpoint) over
s N. Memory: the peak resident memory of the run's process (wait4's ru_maxrss), less that of a
64-particle run (the program and its libraries, about 57 MB), per particle; the peak includes
the output buffers of the frames and the checkpoint. Writes a CSV and a log-log PNG of time per
particle-step against N.

  /usr/bin/python3 benchmarks/scaling.py [--spam-run build/bin/spam-run] [--kinds md spam] [-o docs/scaling.png]
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "postproc"))
from figures import plt, save  # noqa: E402

ROW = math.sqrt(3.0) / 2.0

CASE = """[case]
name = "scaling-{kind}-{n}"
dimension = 2
[particles]
lattice = "triangular"
columns = {n}
rows = {rows}
spacing = 1.0
bottom = 0.0
[box]
periodic = [true, true]
lo = [0.0, {lo}]
hi = [{n}.0, {hi}]
{terms}
[[initial]]
type = "maxwell"
temperature = {kt}
seed = 7
[neighbour]
skin = {skin}
[integrator]
type = "{integrator}"
dt = {dt}
[[stages]]
name = "run"
duration = {duration}
thermo_interval = {duration}
"""

TERMS = {
    "md": '[[terms]]\ntype = "pair"\npotential = "hoover"',
    "spam": '[[terms]]\ntype = "spam"\nkernel = "lucy"\nh = 3.0\n[terms.eos]\ntype = "polytrope"',
}
SETTINGS = {  # integrator, dt, kT, skin
    "md": ("verlet", 0.01, 0.5, 0.3),
    "spam": ("rk4", 0.05, 1e-4, 0.3),
}


def run_once(spam_run, kind, n, steps, scratch):
    """run.json and the peak resident memory (kB) of one run of `steps` steps."""
    rows = n if n % 2 == 0 else n + 1  # an even row count keeps the periodic lattice whole
    integrator, dt, kt, skin = SETTINGS[kind]
    text = CASE.format(kind=kind, n=n, rows=rows, lo=-0.5 * ROW, hi=(rows - 0.5) * ROW, terms=TERMS[kind], kt=kt, skin=skin,
                       integrator=integrator, dt=dt, duration=steps * dt)
    case = scratch / f"{kind}-{n}.toml"
    case.write_text(text)
    out = scratch / f"{kind}-{n}"
    proc = subprocess.Popen([spam_run, str(case), "-o", str(out), "--force", "-q", "--threads", "1"])
    _, status, usage = os.wait4(proc.pid, 0)
    if status != 0:
        raise SystemExit(f"{case}: spam-run failed with status {status}")
    return json.loads((out / "run.json").read_text()), usage.ru_maxrss


def run(spam_run, kind, n, work, min_steps, scratch, baseline_kb):
    evaluations = 4 if SETTINGS[kind][0] == "rk4" else 1
    particles = n * (n if n % 2 == 0 else n + 1)
    steps = max(min_steps[kind], int(work / (particles * evaluations)))
    result, peak_kb = run_once(spam_run, kind, n, steps, scratch)
    return {
        "kind": kind,
        "particles": particles,
        "steps": steps,
        "neighbour_builds": result["neighbour_builds"],
        "us_per_particle_step": 1e6 * result["loop_seconds"] / (steps * particles),
        "bytes_per_particle": (peak_kb - baseline_kb) * 1024.0 / particles,
        "peak_rss_mb": peak_kb / 1024.0,
    }


def cpu():
    """The processor as /proc/cpuinfo names it (this kind of virtual machine has run 2-3x faster
    on some days than on others: figures compare only under the same line)."""
    fields = {}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            fields.setdefault(key.strip(), value.strip())
    except OSError:
        return "unknown"
    return f"{fields.get('model name', '?')}, family {fields.get('cpu family', '?')}, model {fields.get('model', '?')}"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--spam-run", default="build/bin/spam-run")
    p.add_argument("--sizes", type=int, nargs="+", default=[32, 100, 316, 1000], help="lattice columns n (N ~ n^2)")
    p.add_argument("--work", type=float, default=1e8, help="particle-evaluations of a run (sets its steps)")
    p.add_argument("--min-steps", type=int, nargs=2, default=[100, 20], metavar=("MD", "SPAM"), help="fewest steps of a run")
    p.add_argument("--kinds", nargs="+", choices=("md", "spam"), default=["md", "spam"], help="which scenes to run")
    p.add_argument("-o", "--output", default="docs/scaling.png")
    args = p.parse_args()

    print(f"# cpu: {cpu()}", flush=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for kind in args.kinds:
            baseline = run_once(args.spam_run, kind, 8, 10, Path(tmp))[1]
            for n in args.sizes:
                r = run(args.spam_run, kind, n, args.work, dict(zip(("md", "spam"), args.min_steps)), Path(tmp), baseline)
                print(f"{kind:4s} N = {r['particles']:8d}, {r['steps']} steps, {r['neighbour_builds']} builds: "
                      f"{r['us_per_particle_step']:.3f} us per particle-step, "
                      f"{r['bytes_per_particle']:.0f} bytes per particle (peak {r['peak_rss_mb']:.0f} MB)", flush=True)
                rows.append(r)
    output = Path(args.output)
    output.parent.mkdir(parents=True, exist_ok=True)
    with open(output.with_suffix(".csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(9, 3.6))
    for kind, marker in (("md", "o"), ("spam", "s")):
        sel = [r for r in rows if r["kind"] == kind]
        if not sel:
            continue
        n = [r["particles"] for r in sel]
        t = [r["us_per_particle_step"] for r in sel]
        ax.loglog(n, t, marker=marker, label=kind.upper())
        ax.fill_between(n, [min(t)] * len(n), [1.3 * min(t)] * len(n), alpha=0.1)
        bx.semilogx(n, [r["bytes_per_particle"] for r in sel], marker=marker, label=kind.upper())
    ax.set_xlabel("particles N")
    ax.set_ylabel("wall time per particle-step (us)")
    ax.set_title("one thread; band: fastest + 30%")
    ax.legend()
    bx.axhline(400, color="grey", ls=":", label="400 bytes")
    bx.set_xlabel("particles N")
    bx.set_ylabel("peak memory per particle (bytes)")
    bx.legend()
    save(fig, output)
    print(f"wrote {output} and {output.with_suffix('.csv')}")


if __name__ == "__main__":
    main()
