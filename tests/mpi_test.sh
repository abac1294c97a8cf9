#!/usr/bin/env bash
# The domain decomposition (core/domain.hpp) against one process: spam-run under mpirun with 1, 2,
# 3 and 4 ranks (oversubscribed where they outnumber the cores), in slabs and on grids of bricks
# (--grid: 2 x 2, 3 x 2, 2 x 2 x 2), must give the trajectory and the
# thermo columns of a run without mpirun to round-off, on a periodic 2D scene, a periodic 3D
# Lennard-Jones fluid (with rebalancing), the same with rescaling, pressure and temperatures,
# each particle's share of its pressure tensor, under a Nose-Hoover and a Langevin thermostat, tethered to its sites, and with its g(r) and
# diffusion tables, an open 2D box under gravity whose particles cross the slabs, integrated by
# verlet, leapfrog, rk4 and gear, an fcc crystal's FIRE minimisation, a walled box with friction, bodies moved by a law with their loads, a reflecting wall and its shape's
# quantiles, the MD free expansion's entropies; the SPAM term on fourteen scenes (a gas with and without XSPH, the Taylor-Green
# vortices, the dam break with its gauge and level probes, Sod's tube in 1D, Rayleigh-Benard, a
# yielding and failing solid, a tank of wall particles, the lid-driven cavity with its sliding
# lid and gauges, a fluid in tension, a column under gravity, the free expansion's mixing, the
# plate struck by the ball and rezoned); both columns' collapse, whose stage releases a periodic axis, with
# their grid fields; checkpoints restarted on the same number of ranks (byte for byte), on fewer
# and in one process (to round-off); and a case that a decomposed run cannot do yet is refused,
# naming what.
# Usage: mpi_test.sh SPAM_RUN MPIEXEC SOURCE_DIR WORK_DIR
set -euo pipefail
spam=$1 mpiexec=$2 src=$3 work=$4
python=/usr/bin/python3
rm -rf "$work"
mkdir -p "$work"
# Open MPI refuses to start as root unless told; CI machines run as root.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
# A single-host run needs no network transport; this keeps Open MPI from probing for one.
export OMPI_MCA_btl=self,vader
mpi() { local n=$1; shift; "$mpiexec" -np "$n" "$spam" "$@"; }
# The rank counts each check runs on (SPAM_MPI_RANKS, "1 2 3 4" by default; the rebalancing check
# below needs 4). The sanitized build takes "4": four slabs have distinct neighbours and
# rebalance, and the 2 x 2 grids of the brick checks below have the same rank above and below on
# both axes, and the fixed two-rank restarts too, so every exchange path runs, in about 40% of
# the time.
ranks=${SPAM_MPI_RANKS:-1 2 3 4}
several=$(for n in $ranks; do [ "$n" -gt 1 ] && echo "$n"; done)

compare() { # compare SERIAL RANKS N PERIODS [GRID]: the run in RANKS (N ranks, on GRID if given) against SERIAL's
    "$python" - "$@" <<'PY'
import json, os, re, sys
import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader, vtkXMLPPolyDataReader

def frame(out, ranks):
    # One process writes a .vtp a frame; n ranks a piece each and a .pvtp that lists them. The
    # last frame of the collection.
    path = os.path.join(out, re.findall(r'file="([^"]+)"', open(out + "/particles.pvd").read())[-1])
    assert path.endswith(".pvtp" if ranks > 1 else ".vtp") and os.path.exists(path), f"no {path}"
    if ranks > 1:
        pieces = open(path).read().count("<Piece ")
        assert pieces == ranks, f"{path} lists {pieces} pieces, not {ranks}"
        assert os.path.basename(path) in open(out + "/particles.pvd").read(), f"{out}/particles.pvd does not list {path}"
    r = vtkXMLPPolyDataReader() if ranks > 1 else vtkXMLPolyDataReader()
    r.SetFileName(path)
    r.Update()
    p = r.GetOutput()
    ids = vtk_to_numpy(p.GetPointData().GetArray("id"))
    order = np.argsort(ids)
    return ids[order], vtk_to_numpy(p.GetPoints().GetData())[order], vtk_to_numpy(p.GetPointData().GetArray("velocity"))[order]

def thermo(out):
    return np.loadtxt(out + "/thermo.csv", delimiter=",", skiprows=1)

serial, ranks, n, grid = sys.argv[1], sys.argv[2], int(sys.argv[3]), (sys.argv[5:] or [None])[0]
periods = np.array([eval(p) for p in sys.argv[4].split(",")] + [0.0] * 2)[:3]  # the box's periods, 0 on open axes
# Round-off only: the ranks sum each particle's forces in another order, and a chaotic
# trajectory grows that difference (about 1e-12 in positions after 500 steps here, 1e-14 of the
# box). A pair missed for one step, a ghost force lost or counted twice changes forces by 1e-3 or
# more, and positions by more than 1e-6 within a few steps; 1e-8 separates the two.
a, b = thermo(serial), thermo(ranks)
assert a.shape == b.shape, f"{ranks}: {b.shape[0]} thermo rows, the serial run {a.shape[0]}"
# Every column (energies, and where the case has them pressures and temperatures), each against
# its own scale; a column that is zero to round-off in the serial run (a conserved momentum)
# against the largest column's, so that it must stay as near zero.
column = np.abs(a[:, 2:]).max(axis=0)
scale = np.where(column < 1e-9 * column.max(), column.max(), column)
energy = (np.abs(a[:, 2:] - b[:, 2:]).max(axis=0) / scale).max()
ia, xa, va = frame(serial, 1)
ib, xb, vb = frame(ranks, n)
assert len(ia) == len(ib) and (ia == ib).all(), f"{ranks}: the final frame holds other particles than the serial run's"
d = xa - xb  # a particle wrapped into the box in one run may not yet be in the other
d -= np.where(periods > 0, periods * np.round(d / np.where(periods > 0, periods, 1.0)), 0.0)
dx, dv = np.abs(d).max(), np.abs(va - vb).max()
run = json.load(open(ranks + "/run.json"))
want = n if n > 1 else None
got = run.get("decomposition", {}).get("ranks")
assert got == want, f"{ranks}: run.json's decomposition says {got} ranks, not {want}"
if grid:
    got = run["decomposition"]["grid"]
    assert got == grid, f"{ranks}: run.json's decomposition says grid {got}, not {grid}"
print(f"{ranks}: {len(ia)} particles, thermo columns {energy:.2e} of their scale, positions {dx:.2e}, velocities {dv:.2e} off the serial run")
assert energy < 1e-10 and dx < 1e-8 and dv < 1e-8, f"{ranks}: not the serial trajectory"
PY
}
check() { # check TAG PERIODS CASE [--set ...]: one process, then 1-4 ranks, compared
  local tag=$1 periods=$2 case=$3
  shift 3
  "$spam" "$case" -o "$work/$tag-serial" -q --threads 1 "$@"
  for n in $ranks; do
    mpi "$n" "$case" -o "$work/$tag-$n" -q --threads 1 "$@"
    compare "$work/$tag-serial" "$work/$tag-$n" "$n" "$periods"
  done
}
# bricks TAG PERIODS GRID CASE [--set ...]: as check, on the ranks of GRID (--grid: several axes
# cut, ghosts from edge and corner neighbours through the stages of the exchange), against the
# serial run check TAG made with the same arguments (or a new one).
bricks() {
  local tag=$1 periods=$2 grid=$3 case=$4
  shift 4
  [[ -d "$work/$tag-serial" ]] || "$spam" "$case" -o "$work/$tag-serial" -q --threads 1 "$@"
  local n=$(( ${grid//x/*} ))
  mpi "$n" "$case" -o "$work/$tag-$grid" -q --threads 1 --grid "$grid" "$@"
  compare "$work/$tag-serial" "$work/$tag-$grid" "$n" "$periods" "$grid"
}

check periodic-2d 50,86.60254037844386 "$src/benchmarks/lammps/hoover2d.toml" --set stages.0.duration=5 --set stages.0.thermo_interval=0.5
check lj-3d "10*(4/0.8442)**(1/3),10*(4/0.8442)**(1/3),10*(4/0.8442)**(1/3)" "$src/benchmarks/lammps/lj3d.toml" --set particles.cells=[10,10,10] --set stages.0.duration=1
# Rebalancing: 10 fcc cells cut into 4 slabs of 2.5 cells give one rank 6 of the 20 atom planes
# (imbalance 1.2), above the threshold; the cuts then move to the quantiles, and the trajectory
# above stayed the serial one through it.
"$python" - "$work/lj-3d-4/run.json" <<'PY'
import json, sys
b = json.load(open(sys.argv[1]))["balance"]
assert b["largest_imbalance"] > b["threshold"] and b["rebalances"] >= 1, f"no rebalance: {b}"
assert b["imbalance"] < b["threshold"], f"still unbalanced after rebalancing: {b}"
print(f"lj-3d-4: imbalance {b['largest_imbalance']:.3f} -> {b['imbalance']:.3f} after {b['rebalances']} rebalances")
PY
lj=$(awk 'BEGIN { printf "%.17g", 8 * (4 / 0.8) ^ (1 / 3) }')
check lj-thermo "$lj,$lj,$lj" "$src/tests/mpi/lj-thermo.toml"
# Each particle's share of the pressure tensor in the frames (`per_particle`): a pair across a
# face, listed by the rank below, gives its half to a ghost, which goes back to the owner.
check lj-stress-atom "$lj,$lj,$lj" "$src/tests/mpi/lj-thermo.toml" --set diagnostics.0.per_particle=true
for n in $several; do
  "$python" - "$work/lj-stress-atom-serial" "$work/lj-stress-atom-$n" "$n" <<'PY'
import os, re, sys
import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader, vtkXMLPPolyDataReader
def shares(out, ranks):
    path = os.path.join(out, re.findall(r'file="([^"]+)"', open(out + "/particles.pvd").read())[-1])
    r = vtkXMLPPolyDataReader() if ranks > 1 else vtkXMLPolyDataReader()
    r.SetFileName(path)
    r.Update()
    d = r.GetOutput().GetPointData()
    ids = vtk_to_numpy(d.GetArray("id"))
    return vtk_to_numpy(d.GetArray("pressure_volume"))[np.argsort(ids)]
a, b = shares(sys.argv[1], 1), shares(sys.argv[2], int(sys.argv[3]))
# Round-off, as the trajectory's (check above); a half share lost at a face is of the order of a share.
off = np.abs(a - b).max() / np.abs(a).max()
print(f"{sys.argv[2]}: {len(a)} particles' pressure_volume {off:.1e} of the largest off the serial run's")
assert a.shape == b.shape and off < 1e-8
PY
done
# A Nose-Hoover thermostat: its zeta, integrated alike on every rank, from sum m v^2 over all;
# its reservoir energy (a thermo column) counted once, not once a rank.
check lj-nose-hoover "$lj,$lj,$lj" "$src/tests/mpi/lj-nose-hoover.toml"
# Tethers (a tethered Lennard-Jones crystal): each atom's site travels with it, and an atom that
# crossed the box's periodic face on a cut axis is measured against its site through the whole
# box's images (not the rank's list box, open along that axis: before, such an atom was pulled
# across the box, and the energy went from -12852 to +20578 within ten steps).
check lj-tether "$lj,$lj,$lj" "$src/tests/mpi/lj-tether.toml"
# A Langevin thermostat while melting: each particle's kicks are a hash of its id and the step,
# whichever rank holds it.
check lj-langevin "$lj,$lj,$lj" "$src/tests/mpi/lj-thermo.toml" --set operations.0.type=langevin --set operations.0.damping=0.5 \
    --set operations.0.seed=3
# A minimize stage (FIRE, core/fire.hpp): its power F . v, the norms |F| and |v| and the largest
# step are sums and maxima over every rank's particles, and its forces travel with them. The
# shaken crystal returns to its perfect fcc lattice, whose energy is a lattice sum (below).
lj_crystal=$(awk 'BEGIN { printf "%.17g", 8 * 4 ^ (1 / 3) }')
check lj-minimize "$lj_crystal,$lj_crystal,$lj_crystal" "$src/tests/mpi/lj-minimize.toml"
for n in serial $ranks; do
  "$python" - "$work/lj-minimize-serial" "$work/lj-minimize-$n" <<'PY'
import itertools, json, sys
import numpy as np
serial, run = (json.load(open(d + "/run.json"))["minimize"]["quench"] for d in sys.argv[1:])
assert run["converged"] == 1 and run["iterations"] == serial["iterations"], (run, serial)
with open(sys.argv[2] + "/thermo.csv") as f:
    energy = float(f.readlines()[-1].split(",")[3])
# The cut and shifted Lennard-Jones energy of the perfect lattice: 2048 atoms, each with half its
# pair energies to the 54 neighbours within 2.5 sigma (fcc at number density 1).
a, rc = 4 ** (1 / 3), 2.5
basis = a * np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
cells = a * np.array(list(itertools.product(range(-3, 4), repeat=3)), dtype=float)
r = np.linalg.norm((cells[:, None, :] + basis[None, :, :]).reshape(-1, 3), axis=1)
r = r[(r > 0) & (r < rc)]
u = lambda r: 4 * (r ** -12 - r ** -6)
lattice = 2048 * 0.5 * (u(r) - u(rc)).sum()
# At |F| < 1e-6 the energy is within about |F|^2 / k of the minimum (measured 3e-9, 2e-13 of
# it); one atom left a hundredth of sigma off its site costs k 1e-4 / 2, about 3e-3.
print(f"{sys.argv[2]}: {run['iterations']} FIRE iterations, energy {energy:.12f} against the lattice's {lattice:.12f}")
assert abs(energy - lattice) < 1e-10 * abs(lattice), (energy, lattice)
PY
done
check open-2d 0,0 "$src/tests/mpi/open-box.toml"
# One-body terms (a wall, friction), a reflecting wall and quantile diagnostics, on leapfrog: its
# rates of the last step's end (at the predicted velocity, with friction) migrate with the
# particles; evaluated anew at the velocity itself, they had departed from the one-process run by
# the method's own error (3e-4 in positions), not by round-off.
check walled-2d 40,0 "$src/tests/mpi/walled-box.toml"
# Bodies moved by a law (an oscillating paddle, a turning stirrer: `moving`; a block at constant
# velocity: `driven`) through a SPAM liquid, each with its load: a ghost of a body keeps no
# acceleration of its own, so that its owner's is the law's (before, the ghost's law came back
# on top of it, twice the law's acceleration, and the trajectory left the serial one at once),
# and the loads are the own particles' shares summed over the ranks.
check moving-bodies 0,0 "$src/tests/mpi/moving-bodies.toml"
# A tall block, cut along y (the list's highest axis: split builds, outer slabs open to
# infinity): a particle that enters a face's band within a step counts in the look-ahead
# (Domain::face_displacement). Before it did, four ranks stopped within 50 steps ("moved further
# within one step than the ghosts cover").
check open-2d-tall 0,0 "$src/tests/mpi/open-box.toml" --set particles.columns=30 --set particles.rows=120 --set 'box.hi=[30.0, 104.0]' \
    --set stages.0.duration=2
# Methods that may rebuild the list within a step (on each rank alone, with a skin more of ghosts).
check open-2d-leapfrog 0,0 "$src/tests/mpi/open-box.toml" --set integrator.type=leapfrog
check open-2d-rk4 0,0 "$src/tests/mpi/open-box.toml" --set integrator.type=rk4 --set stages.0.duration=2
# Gear's predictor-corrector: its five Nordsieck vectors travel with the particles (as states of
# the particles' shape, core/gear.hpp), the fields' among them on Rayleigh-Benard below.
check open-2d-gear 0,0 "$src/tests/mpi/open-box.toml" --set integrator.type=gear --set stages.0.duration=2

# The SPAM term (spam/sph/fluid.hpp), whose later passes read what its first summed over pairs:
# the summation density, the velocity gradient, a wall particle's extrapolation, the surface
# energy's density gradient are completed on their owners and copied to the ghosts between the
# passes (complete_pair_sums). A sum left incomplete at a face misses the shares of the partners
# across it (a density near the face short by a few percent a partner), far beyond round-off.
# The pressure-only loop (Lucy's kernel, summation density), the tension and momentum diagnostics.
check spam-gas 64,64 "$src/tests/mpi/spam-gas.toml"
# XSPH (Eq. 34): a ghost's drift beyond its velocity goes to its owner.
check spam-gas-xsph 64,64 "$src/tests/mpi/spam-gas.toml" --set terms.0.xsph.epsilon=0.5
# Continuity density, the pair viscosity, delta-SPH's diffusion and shifting at the fastest speed
# (a maximum over the ranks), on leapfrog.
check spam-taylor-green 100,100 "$src/cases/taylor-green" --set stages.0.duration=1.0 --set stages.0.thermo_interval=0.2
# Mirror walls with their corner images and gravity's hydrostatic images, the artificial
# viscosity, reflecting walls and the front; an adaptive step (the least over the ranks).
dam_break=(--set stages.0.duration=4.0 --set stages.0.thermo_interval=0.5 --set stages.0.frame_interval=4.0
           --set integrator.adaptive.courant=0.2 --set integrator.dt=0.05)
check spam-dam-break 0,0 "$src/cases/dam-break" "${dam_break[@]}"
# One dimension, particles of two masses (which migrate with them), the ideal gas's energy
# equation, artificial viscosity and conductivity.
check spam-sod 0 "$src/cases/shock-tube" --set stages.0.duration=0.02 --set stages.0.thermo_interval=0.005 --set stages.0.frame_interval=0.02
# Heated mirrors, the tensor viscosity (the velocity-gradient pass), conduction, the walls' heat
# flows and the Nusselt number (sums over the ranks).
check spam-rayleigh-benard 40,0 "$src/cases/rayleigh-benard/small.toml" --set stages.0.duration=10 --set stages.0.thermo_interval=2 --set stages.0.frame_interval=10
check spam-rayleigh-benard-gear 40,0 "$src/cases/rayleigh-benard/small.toml" --set stages.0.duration=10 --set stages.0.thermo_interval=2 \
    --set stages.0.frame_interval=10 --set integrator.type=gear
# The elastic-plastic solid (the velocity gradient, the deviator's Jaumann rate on the own
# particles, the radial return and failure after each step; its energies and damaged fraction
# summed over the ranks), struck hard enough to yield and fail: 7.5% of the mass has failed at
# the end.
check spam-solid 40,10 "$src/cases/elastic-wave" --set 'initial.0.value=[0.05, 0.0]' --set terms.0.solid.yield_stress=0.01 \
    --set 'terms.0.solid.failure={criterion = "strain", threshold = 0.02}' --set stages.0.duration=10 --set stages.0.thermo_interval=2 \
    --set stages.0.frame_interval=10
# Wall particles (Adami et al.'s extrapolation), held by `fixed`, and friction.
check spam-tank 0,0 "$src/cases/hydrostatic-tank/wall-particles.toml" --set stages.0.duration=4 --set stages.0.frame_interval=4 \
    --set stages.0.thermo_interval=1 --set stages.1.duration=1 --set stages.1.thermo_interval=1 --set stages.1.frame_interval=1
# The lid-driven cavity at 25 x 25: wall particles with a lid sliding in place, shifting, and
# velocity gauges (sums over the ranks) on the two centre lines.
check spam-cavity 0,0 "$src/cases/lid-driven-cavity" --set 'particles.0.region.regions.0.hi=[29.0, 25.0]' \
    --set 'particles.0.region.regions.1.hi=[25.0, 25.0]' --set 'particles.1.region.lo=[-4.0, 25.0]' \
    --set 'particles.1.region.hi=[29.0, 29.0]' --set 'particles.2.region.hi=[25.0, 25.0]' --set 'box.hi=[29.0, 29.0]' \
    --set terms.0.viscosity.shear=0.25 --set 'diagnostics.0.points=[[12.5, 11.3], [20.1, 12.5]]' --set 'diagnostics.0.names=["u", "v"]' \
    --set stages.0.duration=20 --set stages.0.thermo_interval=2 --set stages.0.frame_interval=20
# The surface energy (Eq. 44) and the core pair force beside the SPAM term, the close pairs.
check spam-tension 21.081851067789195,18.257418583505538 "$src/cases/column-spam-collapse/tension.toml" --set stages.0.duration=5 --set stages.0.thermo_interval=1 --set stages.0.frame_interval=5
# Gravity, friction, the reflecting floor and the density profile summed over the ranks: the
# profile table too is the serial run's.
# (Twice as wide, 1000 particles, so that four slabs are each wider than the halo.)
check spam-column 16,0 "$src/cases/column-spam-equilibrium/small.toml" --set particles.columns=20 --set 'box.hi=[16.0, 60.0]' \
    --set stages.0.duration=10 --set stages.0.thermo_interval=2 --set stages.0.frame_interval=10 --set diagnostics.0.start=0.0
for n in $several; do
  "$python" - "$work/spam-column-serial/profile.csv" "$work/spam-column-$n/profile.csv" <<'PY'
import sys
import numpy as np
a, b = (np.loadtxt(f, delimiter=",", skiprows=1) for f in sys.argv[1:])
# The same bins, counts and averages to round-off (the sums go over the ranks in another order).
assert a.shape == b.shape and (a[:, 2] == b[:, 2]).all(), f"{sys.argv[2]}: other bins or counts than the serial run's"
d = np.abs(a[:, 1] - b[:, 1]).max() / np.abs(a[:, 1]).max()
print(f"{sys.argv[2]}: profile {d:.2e} off the serial run")
assert d < 1e-10
PY
done

same_fields() { # same_fields TAG FRAMES: the grid fields of the runs check TAG made, against the serial run's
  local tag=$1 frames=$2 n
  for n in $several; do
    "$python" - "$work/$tag-serial" "$work/$tag-$n" "$frames" <<'PY'
import re, sys
import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLImageDataReader

def fields(out):
    files = re.findall(r'file="([^"]+)"', open(out + "/fields.pvd").read())
    arrays = []
    for f in files:
        r = vtkXMLImageDataReader()
        r.SetFileName(out + "/" + f)
        r.Update()
        d = r.GetOutput().GetPointData()
        arrays.append({d.GetArrayName(k): vtk_to_numpy(d.GetArray(k)) for k in range(d.GetNumberOfArrays())})
    return arrays

a, b = fields(sys.argv[1]), fields(sys.argv[2])
assert len(a) == len(b) == int(sys.argv[3]), f"{sys.argv[2]}: {len(b)} field frames, the serial run {len(a)}"
# Each field against its own largest value. The trajectory's round-off (1e-10 in positions,
# 1e-9 in velocities by the end, grown by the chaos) reaches the fields linearly, and the
# temperature, a difference of the kinetic sums and the flow's, most (1.5e-9 on 2 ranks). A
# particle or pair left out of a sample, or counted twice, moves a grid point by about one
# particle's share of the kernel's (a few percent); 1e-7 separates the two.
worst = max(np.abs(fa[k] - fb[k]).max() / max(np.abs(fa[k]).max(), 1e-300) for fa, fb in zip(a, b) for k in fa)
assert all(fa.keys() == fb.keys() for fa, fb in zip(a, b)), f"{sys.argv[2]}: other field arrays than the serial run's"
print(f"{sys.argv[2]}: fields {sorted(a[0])} {worst:.2e} off the serial run")
assert worst < 1e-7
PY
  done
}

# A stage that changes the box's periodicity, where the run is gathered and cut anew: the MD
# column of Eq. 27 equilibrated in a periodic width, then released to collapse (its front and
# height quantiles in the thermo columns), and Hardy's fields on the grid (density, momentum,
# temperature, the pressure tensor with each pair's virial along its bond) summed over the ranks.
# (40 wide and 40 rows high, 1600 particles: four slabs are each wider than the halo.)
check column-md 40,0 "$src/cases/column-md" --set particles.columns=40 --set particles.rows=40 --set 'box.hi=[40.0, 120.0]' \
    --set stages.0.duration=2 --set stages.0.frame_interval=2 --set stages.1.duration=3 --set stages.1.thermo_interval=0.5 \
    --set stages.1.frame_interval=3 --set 'output.formats=["vtk", "xyz"]'
same_fields column-md 3
# Its extended XYZ frames: one file a frame, every rank's particles gathered at rank 0 (in id
# order), the serial run's rows (in its own order) to round-off.
for n in $several; do
  "$python" - "$work/column-md-serial" "$work/column-md-$n" <<'PY'
import glob, os, sys
import numpy as np
def load(path):
    lines = open(path).read().split("\n")
    rows = [l.split() for l in lines[2:2 + int(lines[0])]]
    values = np.array([[float(x) for x in r[1:]] for r in rows])
    order = np.argsort(values[:, 3])  # by id
    return lines[1], [rows[k][0] for k in order], values[order]
a, b = sys.argv[1], sys.argv[2]
files = sorted(glob.glob(a + "/frames/particles_*.xyz"))
assert files and len(files) == len(glob.glob(b + "/frames/particles_*.xyz")), f"{b}: other .xyz frames than the serial run's"
(ha, sa, va), (hb, sb, vb) = load(files[-1]), load(b + "/frames/" + os.path.basename(files[-1]))
assert ha == hb and sa == sb, f"{b}: the last .xyz frame's header or species differ from the serial run's"
worst = (np.abs(va - vb).max(axis=0) / np.maximum(np.abs(va).max(axis=0), 1e-300)).max()
print(f"{b}: {len(va)} rows of the last .xyz frame, {worst:.2e} off the serial run")
assert worst < 1e-8  # round-off, as the frames' (check above)
PY
done
# The same for the SPAM column of the rho^3 - rho^2 fluid, with the surface and core terms, its
# fields' pressure tensor from each particle's stress.
check spam-collapse 40,0 "$src/cases/column-spam-collapse" --set particles.columns=40 --set 'box.hi=[40.0, 80.0]' \
    --set stages.0.duration=5 --set stages.0.frame_interval=5 --set stages.1.duration=5 --set stages.1.frame_interval=5
same_fields spam-collapse 3

same_tables() { # same_tables TAG FILES RESULTS: check TAG's tables (OUT/FILE) and run.json results (comma-separated) against the serial run's
  local tag=$1 files=$2 results=$3 n
  for n in $several; do
    "$python" - "$work/$tag-serial" "$work/$tag-$n" "$files" "$results" <<'PY'
import json, sys
import numpy as np
a, b = sys.argv[1], sys.argv[2]
files, keys = ([k for k in arg.split(",") if k] for arg in sys.argv[3:5])
# Round-off, as the trajectory's: the ranks' sums go in another order. (A histogram's counts are
# whole numbers; a pair that round-off moved across a bin edge would change one count, which
# the same build does alike on every run.)
worst = 0.0
for f in files:
    ta, tb = (np.loadtxt(d + "/" + f, delimiter=",", skiprows=1, ndmin=2) for d in (a, b))
    assert ta.shape == tb.shape, f"{b}/{f}: {tb.shape} against the serial run's {ta.shape}"
    worst = max(worst, (np.abs(ta - tb).max(axis=0) / np.maximum(np.abs(ta).max(axis=0), 1e-300)).max())
ra, rb = (json.load(open(d + "/run.json")) for d in (a, b))
for k in keys:
    assert k in ra and k in rb, f"{b}: run.json has no {k}"
    worst = max(worst, abs(ra[k] - rb[k]) / max(abs(ra[k]), 1e-300))
print(f"{b}: {', '.join(files + keys)} {worst:.2e} off the serial run")
assert worst < 1e-10
PY
  done
}

# The Lennard-Jones fluid's measurements: the radial distribution function (each pair counted on
# one rank, the histogram summed over them) and self-diffusion (each particle's unwrapped
# displacement, and its velocity at every time origin, travel with it between the ranks:
# Diagnostic::companions), beside the pressure and temperatures; a checkpoint every 60 steps,
# at which the ranks' particles and those data are gathered and cut anew. (8 x 8 x 8 fcc cells,
# 2048 atoms, so that four slabs are each wider than the halo.)
lj_fluid="(2048/0.8)**(1/3)"
check lj-fluid "$lj_fluid,$lj_fluid,$lj_fluid" "$src/cases/lj-fluid" --set 'particles.cells=[8, 8, 8]' --set stages.0.duration=0.5 \
    --set stages.1.duration=1.0 --set stages.1.frame_interval=1.0 --set diagnostics.2.start=0.5 --set diagnostics.3.start=0.5 \
    --set diagnostics.3.window=0.4 --set checkpoint.interval_steps=60 --set output.lammps_data=true
same_tables lj-fluid rdf.csv,diffusion.csv rdf_samples,diffusion_einstein_all,diffusion_gk_all
# Its final.data: every rank's particles gathered at rank 0, in id order, as the serial run's.
for n in $several; do
  "$python" - "$work/lj-fluid-serial/final.data" "$work/lj-fluid-$n/final.data" <<'PY'
import sys
import numpy as np
def load(path):
    lines = open(path).read().split("\n")
    atoms, velocities = lines.index("Atoms # atomic"), lines.index("Velocities")
    rows = lambda a, b: np.array([[float(x) for x in l.split()] for l in lines[a:b] if l.strip()])
    return lines[2:atoms], rows(atoms + 1, velocities), rows(velocities + 1, len(lines))
(ha, xa, va), (hb, xb, vb) = load(sys.argv[1]), load(sys.argv[2])
assert ha == hb, f"{sys.argv[2]}: its counts, box or masses differ from the serial run's"
assert xa.shape == xb.shape and (xa[:, :2] == xb[:, :2]).all(), f"{sys.argv[2]}: other atoms or types than the serial run's"
dx, dv = np.abs(xa[:, 2:] - xb[:, 2:]).max(), np.abs(va[:, 1:] - vb[:, 1:]).max()
print(f"{sys.argv[2]}: {len(xa)} atoms, positions {dx:.2e}, velocities {dv:.2e} off the serial run")
assert dx < 1e-8 and dv < 1e-8  # round-off, as the frames' (check above)
PY
done
# The shipped case as it is (6 x 6 x 6 cells, 864 atoms: two slabs, each 1.6 halos wide) through
# t = 4 of its rescaling stage, 1000 steps. Verlet's ghosts hold no skin to spare, so its rebuild
# must come before the step whose drift would pass half the skin; each rescaling changes the
# velocities after the second kick measured that drift, and Verlet measures it again before the
# step (VelocityVerlet::look_ahead). A look-ahead guessed from the last step's growth let a particle near a face
# pass the ghosts' cover near step 850 here. The trajectory is chaotic over 1000 steps, so this
# checks that it runs to the end with the rescaling's temperature (to round-off).
mpi 2 "$src/cases/lj-fluid" -o "$work/lj-fluid-shipped" -q --threads 1 --set stages.0.duration=4.0 --set stages.1.duration=0.004
"$python" - "$work/lj-fluid-shipped" <<'PY'
import json, sys
import numpy as np
out = sys.argv[1]
run = json.load(open(out + "/run.json"))
assert run["exit"] == "completed", run["exit"]
with open(out + "/thermo.csv") as f:
    names = f.readline().strip().split(",")
rows = np.loadtxt(out + "/thermo.csv", delimiter=",", skiprows=1)
t, temperature = rows[:, names.index("time")], rows[:, names.index("T_kinetic_all")]
assert abs(t[-1] - 4.004) < 1e-12, t[-1]
assert np.abs(temperature[t <= 4.0] - 2.0).max() < 1e-12, temperature
print(f"lj-fluid as shipped on 2 ranks: to t = {t[-1]}, kT = 2 to {np.abs(temperature[t <= 4.0] - 2.0).max():.1e}")
PY
# The free expansions at a quarter of the side (1024 particles): the MD one's entropy estimates
# (the particles' smooth averages completed on their owners, the grid's sums over the ranks) and
# its grid fields, averaged over a sample every 10 steps between frames; the SPAM one's mixing of the streams (each particle's unwrapped position travels
# with it).
quarter=(--set particles.columns=32 --set particles.rows=32 --set 'box.hi=[32.0, 32.0]' --set stages.0.thermo_interval=1)
check free-expansion-md 32,32 "$src/cases/free-expansion-md" "${quarter[@]}" --set 'diagnostics.0.cells=[8, 8]' --set 'fields.cells=[32, 32]' \
    --set fields.every=10 --set stages.0.duration=10 --set stages.0.frame_interval=10
same_fields free-expansion-md 2
check free-expansion-spam 32,32 "$src/cases/free-expansion-spam" "${quarter[@]}" --set 'diagnostics.0.centre=[8.0, 8.0]' \
    --set stages.0.duration=20 --set stages.0.frame_interval=20
same_tables free-expansion-spam "" mixing_fraction
# The rigid ball into the elastic-plastic plate, rezoned (case.toml with the operation): the ball
# takes the sum of every rank's particles' forces; each rezoning (every time unit) is applied to
# the whole plate, gathered on every rank, and cut anew. With split particles merged from 14
# (not 20) from the ball, by t = 9 nine hundred particles have been split and the first behind
# the ball merged again (new ids, masses 1/4, 1/2 and 3/4 of the rest): the final frames must
# hold the same particles by id.
check plate-penetration-rezone 0,0 "$src/cases/plate-penetration/rezone.toml" --set operations.0.merge_radius=14 \
    --set stages.0.duration=9 --set stages.0.frame_interval=9

# Bricks: several axes cut (--grid), against the serial runs above. On 2 x 2 each axis has the
# same rank on both sides; on 3 x 2 and 2 x 2 x 2 the edge and corner neighbours are distinct,
# and their particles arrive through two and three stages (the half shells of 4 and 13
# neighbours). The periodic 2D scene and the LJ liquid with its pressure tensor and
# temperatures; the open box by leapfrog (domains open at both ends of both axes, migration
# across both, rebuilds within a step, rebalancing); the SPAM gas with XSPH (its density
# completed between the passes, the drift sent back through the stages; imbalance 4 at the
# start, rebalanced) and the dam break (mirrors, the probes). A 5-cell fcc box on 4 ranks is
# too thin for slabs (2.1 < 3.1) and gets the 2 x 2 x 1 grid by itself.
bricks periodic-2d 50,86.60254037844386 3x2 "$src/benchmarks/lammps/hoover2d.toml" --set stages.0.duration=5 --set stages.0.thermo_interval=0.5
bricks lj-thermo "$lj,$lj,$lj" 2x2x2 "$src/tests/mpi/lj-thermo.toml"
bricks open-2d-leapfrog 0,0 3x2 "$src/tests/mpi/open-box.toml" --set integrator.type=leapfrog
bricks spam-gas-xsph 64,64 2x2 "$src/tests/mpi/spam-gas.toml" --set terms.0.xsph.epsilon=0.5
bricks spam-dam-break 0,0 2x2 "$src/cases/dam-break" "${dam_break[@]}"
small=(--set "particles.cells=[5,5,5]" --set stages.0.duration=0.5)
"$spam" "$src/benchmarks/lammps/lj3d.toml" -o "$work/lj-small-serial" -q --threads 1 "${small[@]}"
mpi 4 "$src/benchmarks/lammps/lj3d.toml" -o "$work/lj-small-4" -q --threads 1 "${small[@]}"
lj_small=$(awk 'BEGIN { printf "%.17g", 5 * (4 / 0.8442) ^ (1 / 3) }')
compare "$work/lj-small-serial" "$work/lj-small-4" 4 "$lj_small,$lj_small,$lj_small" 2x2x1

# Checkpoints under mpirun hold the whole simulation in the one-process format (the ranks'
# particles gathered in the order of their ids, with the method's history); after each, the run
# is cut into its ranks anew, as a restart from the checkpoint is, so that a restart on the same
# number of ranks gives the same outputs byte for byte, and one on another number (or in one
# process) the same trajectory to round-off.
# The open box four times as long, 4000 steps with a checkpoint every 200, so that the run is
# caught at an early one.
ckpt=(--set particles.columns=240 --set 'box.hi=[240.0, 20.0]' --set stages.0.duration=20
      --set stages.0.thermo_interval=0.25 --set stages.0.frame_interval=0.5 --set checkpoint.interval_steps=200)
copy_at_checkpoint() { # copy_at_checkpoint RANKS RUN COPY [CASE ARGS...]: runs CASE (the open box), copies RUN at its first checkpoint
  local n=$1 run=$2 copy=$3
  shift 3
  (($#)) || set -- "$src/tests/mpi/open-box.toml" "${ckpt[@]}"
  "$mpiexec" -np "$n" "$spam" "$@" -o "$run" -q --threads 1 &
  local launcher=$!
  for _ in $(seq 400); do [[ -e "$run/checkpoint.bin" ]] && break; sleep 0.02; done
  # Frozen while copied (its writes are atomic; a temporary file copied half-written is removed
  # by the restart), then let finish.
  pkill -STOP -f -- "-o $run" || true
  cp -r "$run" "$copy"
  pkill -CONT -f -- "-o $run" || true
  wait "$launcher"
  grep -q '"completed"' "$copy/run.json" && { echo "$copy: copied after the run completed, not at a checkpoint"; exit 1; }
  return 0
}
identical() { # identical WHOLE RESTARTED: the restarted run's outputs byte for byte the uninterrupted run's
  "$python" - "$@" <<'PY'
import filecmp, glob, json, os, sys
a, b = sys.argv[1:]
restarted = json.load(open(b + "/run.json"))["restarted_at_step"]
names = ["thermo.csv", "particles.pvd"] + [os.path.relpath(f, a) for f in sorted(glob.glob(a + "/frames/*"))]
for f in names:
    assert filecmp.cmp(os.path.join(a, f), os.path.join(b, f), shallow=False), f"{b}/{f} differs from the uninterrupted run's"
print(f"{b}: restarted at step {restarted}: {len(names)} files byte for byte the uninterrupted run's")
PY
}
copy_at_checkpoint 2 "$work/ckpt-2" "$work/ckpt-2-copy"
cp -r "$work/ckpt-2-copy" "$work/ckpt-2-serial"
mpi 2 --restart "$work/ckpt-2-copy" -q --threads 1
identical "$work/ckpt-2" "$work/ckpt-2-copy"
# A 2 x 2 grid's checkpoint on the same grid (byte for byte), and on 3 slabs (round-off, below).
copy_at_checkpoint 4 "$work/ckpt-bricks" "$work/ckpt-bricks-copy" "$src/tests/mpi/open-box.toml" "${ckpt[@]}" --grid 2x2
cp -r "$work/ckpt-bricks-copy" "$work/ckpt-bricks-other"
mpi 4 --restart "$work/ckpt-bricks-copy" -q --threads 1 --grid 2x2
identical "$work/ckpt-bricks" "$work/ckpt-bricks-copy"
mpi 3 --restart "$work/ckpt-bricks-other" -q --threads 1
# The same checkpoint in one process, and a 4-rank run's on 2 ranks: the trajectory to round-off.
"$spam" --restart "$work/ckpt-2-serial" -q --threads 1
copy_at_checkpoint 4 "$work/ckpt-4" "$work/ckpt-4-copy"
mpi 2 --restart "$work/ckpt-4-copy" -q --threads 1
for pair in "ckpt-2 ckpt-2-serial 2 1" "ckpt-4 ckpt-4-copy 4 2" "ckpt-bricks ckpt-bricks-other 4 3"; do
  set -- $pair
  "$python" - "$work/$1" "$work/$2" "$3" "$4" <<'PY'
import json, re, sys
import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader, vtkXMLPPolyDataReader
a, b, na, nb = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
restarted = json.load(open(b + "/run.json"))["restarted_at_step"]
t0 = restarted * 0.005  # the case's dt
# The hot gas is chaotic: round-off grows in it by orders of magnitude a time unit. The
# comparison is of the two time units after the restart, thermo rows and the first frame.
def frame_after(out, ranks):
    entries = re.findall(r'timestep="([^"]+)" part="0" file="([^"]+)"', open(out + "/particles.pvd").read())
    name = next(f for t, f in entries if float(t) > t0 + 1e-9)
    r = vtkXMLPPolyDataReader() if name.endswith(".pvtp") else vtkXMLPolyDataReader()
    r.SetFileName(out + "/" + name)
    r.Update()
    p = r.GetOutput()
    ids = vtk_to_numpy(p.GetPointData().GetArray("id"))
    o = np.argsort(ids)
    return ids[o], vtk_to_numpy(p.GetPoints().GetData())[o], vtk_to_numpy(p.GetPointData().GetArray("velocity"))[o]
ta, tb = (np.loadtxt(f + "/thermo.csv", delimiter=",", skiprows=1) for f in (a, b))
assert ta.shape == tb.shape, f"{b}: {tb.shape[0]} thermo rows, the uninterrupted run {ta.shape[0]}"
window = (ta[:, 1] > t0 - 1e-9) & (ta[:, 1] <= t0 + 2.0 + 1e-9)
# Round-off, as in check() above: another cut sums the forces in another order.
energy = (np.abs(ta[window, 2:] - tb[window, 2:]).max(axis=0) / np.abs(ta[:, 2:]).max(axis=0)).max()
ia, xa, va = frame_after(a, na)
ib, xb, vb = frame_after(b, nb)
assert (ia == ib).all()
dx, dv = np.abs(xa - xb).max(), np.abs(va - vb).max()
print(f"{b}: {na}-rank checkpoint at step {restarted} restarted on {nb}: thermo {energy:.2e}, positions {dx:.2e}, velocities {dv:.2e} off")
assert energy < 1e-10 and dx < 1e-8 and dv < 1e-8
PY
done

# A checkpoint within a minimize stage (tests/mpi/lj-minimize.toml, FIRE's 2500 iterations to an
# unreachable ftol, a checkpoint at its hundredth): FIRE's forces are gathered with the particles,
# and the resting Verlet's accelerations with them, so that the checkpoint is the one-process
# file. Restarted on 2 ranks, the outputs are the uninterrupted 2-rank run's byte for byte; on
# the last rank count, its minimum to round-off.
fire=("$src/tests/mpi/lj-minimize.toml" --set stages.1.duration=10 --set stages.1.minimize.ftol=1e-14 --set checkpoint.interval_steps=200)
copy_at_checkpoint 2 "$work/fire-2" "$work/fire-2-copy" "${fire[@]}"
cp -r "$work/fire-2-copy" "$work/fire-2-other"
mpi 2 --restart "$work/fire-2-copy" -q --threads 1
mpi "${ranks##* }" --restart "$work/fire-2-other" -q --threads 1
"$python" - "$work/fire-2" "$work/fire-2-copy" "$work/fire-2-other" <<'PY'
import json, sys
import numpy as np
whole, same, other = sys.argv[1:]
restarted = json.load(open(same + "/run.json"))["restarted_at_step"]
assert 100 < restarted < 2600, f"{same}: restarted at step {restarted}, not within its quench"
for f in ("thermo.csv", "particles.pvd"):
    assert open(f"{whole}/{f}", "rb").read() == open(f"{same}/{f}", "rb").read(), f"{same}/{f} differs from {whole}'s"
a, b = (np.loadtxt(d + "/thermo.csv", delimiter=",", skiprows=1) for d in (whole, other))
# At the minimum (|F| ~ 1e-12 after 2500 iterations) another cut's round-off: 1e-13 of the energy.
off = np.abs(a[-1, 2:] - b[-1, 2:]).max() / np.abs(a[-1, 2:]).max()
print(f"{same}: restarted at step {restarted} on 2 ranks, byte for byte; {other}: its last row {off:.1e} off")
assert a.shape == b.shape and off < 1e-10
PY

# Refusals: every rank stops with the same message (no rank hangs), exit status 2 as for any
# bad case (mpirun passes on the status the ranks ended with).
refused() { # refused RANKS EXPECTED CASE [ARGS...]
  local n=$1 expected=$2 case=$3 msg status
  shift 3
  set +e
  msg=$(mpi "$n" "$case" -o "$work/refused" -q "$@" 2>&1)
  status=$?
  set -e
  echo "$msg" | grep -qF -- "$expected" || { echo "not refused with \"$expected\": $msg"; exit 1; }
  [[ $status -eq 2 ]] || { echo "a refused case exited $status, not 2"; exit 1; }
}
refused 2 "term harmonic_bonds is not distributed over ranks yet" "$src/cases/phi4-heat-flow"
# 5 ranks can only cut slabs, and 5 slabs of a 5-cell fcc box are narrower than the halo; a grid
# asked for is held to the same; and a grid must have one domain a rank.
refused 5 "narrower than cutoff + skin" "$src/benchmarks/lammps/lj3d.toml" --set "particles.cells=[5,5,5]"
refused 4 "narrower than cutoff + skin" "$src/benchmarks/lammps/lj3d.toml" --set "particles.cells=[5,5,5]" --grid 4x1x1
refused 4 "--grid 3x2 makes 6 domains, not one for each of the 4 ranks" "$src/benchmarks/lammps/lj3d.toml" --grid 3x2
refused 4 "--grid 2x2 names 2 axes; the case is 3D" "$src/benchmarks/lammps/lj3d.toml" --grid 2x2
# SIGINT to mpirun reaches every rank; all stop at the same step, with complete outputs: the
# last frame's pieces, its .pvtp in the collection, run.json saying so.
# (mpirun itself in the background, not a function's subshell, so that the signal goes to it.)
"$mpiexec" -np 2 "$spam" "$src/benchmarks/lammps/hoover2d.toml" -o "$work/interrupted" -q --threads 1 \
    --set stages.0.duration=100000 --set stages.0.frame_interval=20 &
launcher=$!
trap 'kill -KILL "$launcher" 2> /dev/null || true' EXIT  # never left running, whatever fails
for _ in $(seq 100); do [[ -e "$work/interrupted/frames/particles_000001.pvtp" ]] && break; sleep 0.1; done
kill -INT "$launcher"
set +e
wait "$launcher"
status=$?
set -e
[[ $status -eq 1 ]] || { echo "an interrupted run exited $status, not 1"; exit 1; }
"$python" - "$work/interrupted" <<'PY'
import json, os, re, sys
out = sys.argv[1]
run = json.load(open(out + "/run.json"))
assert run["exit"].startswith("interrupted at step"), run["exit"]
assert "--restart" in run["stop"]["hint"], run["stop"]["hint"]
assert os.path.exists(out + "/checkpoint.bin"), "no checkpoint written at the interrupt"
last = re.findall(r'file="([^"]+)"', open(out + "/particles.pvd").read())[-1]
pieces = re.findall(r'Source="([^"]+)"', open(os.path.join(out, last)).read())
assert len(pieces) == 2 and all(os.path.exists(os.path.join(out, "frames", p)) for p in pieces), (last, pieces)
print(f"interrupted: {run['exit']}, last frame {last} with its {len(pieces)} pieces")
PY
echo "mpi_test: all passed"
