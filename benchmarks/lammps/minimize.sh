#!/usr/bin/env bash
# FIRE against LAMMPS's `min_style fire` on one configuration: a Lennard-Jones fcc crystal (256
# atoms, rho = 1, cutoff 2.5 with the energy shifted, as spam's lennard_jones) shaken by 2 time
# units of motion at kT = 0.2. spam writes the shaken state as a LAMMPS data file
# ([output] lammps_data); both codes then minimise it from rest to a force two-norm of 1e-10
# with dt = 0.005 and print the iterations and the energy per atom. LAMMPS also reads spam's data
# file and evaluates its energy, a check of the file and of the force field.
# LAMMPS is a peer to measure against, never a dependency of spam.
#
# Usage: benchmarks/lammps/minimize.sh
# Environment: SPAM_RUN (default build/bin/spam-run), LMP (default lmp), OUT (default a mktemp dir).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
spam=${SPAM_RUN:-$root/build/bin/spam-run}
lmp=${LMP:-lmp}
if ! command -v "$lmp" > /dev/null 2>&1; then
  echo "minimize.sh: LAMMPS ($lmp) not found. On Debian 12: sudo apt-get install -y lammps" >&2
  exit 2
fi
out=${OUT:-$(mktemp -d /tmp/spam-lammps-min.XXXXXX)}
mkdir -p "$out"
cd "$out"

common='[[terms]]
type = "pair"
potential = "lennard_jones"
epsilon = 1.0
sigma = 1.0
cutoff = 2.5
[integrator]
type = "verlet"
dt = 0.005'
cat > shake.toml <<TOML
[case]
name = "shake"
dimension = 3
[particles]
lattice = "fcc"
cells = [4, 4, 4]
density = 1.0
[box]
periodic = [true, true, true]
$common
[[initial]]
type = "maxwell"
temperature = 0.2
seed = 1
zero_momentum = true
[[stages]]
name = "shake"
duration = 2.0
thermo_interval = 2.0
[output]
lammps_data = true
TOML
"$spam" shake.toml -q --force -o shaken
side=$(awk '$3 == "xlo" { print $2 }' shaken/final.data)
cat > relax.toml <<TOML
[case]
name = "relax"
dimension = 3
[[particles]]
file = "shaken/final.data"
types = ["bulk"]
[box]
periodic = [true, true, true]
lo = [0.0, 0.0, 0.0]
hi = [$side, $side, $side]
$common
[[stages]]
name = "relax"
duration = 100.0
thermo_interval = 100.0
minimize = { ftol = 1e-10 }
TOML
"$spam" relax.toml -q --force -o relaxed
cat > in.fire <<IN
units lj
atom_style atomic
boundary p p p
read_data shaken/final.data
pair_style lj/cut 2.5
pair_coeff 1 1 1.0 1.0 2.5
pair_modify shift yes
timestep 0.005
thermo_style custom step pe fnorm
run 0
min_style fire
minimize 0.0 1e-10 100000 100000
IN
"$lmp" -in in.fire -log lammps.log > /dev/null
atoms=$(awk '$2 == "atoms" { print $1; exit }' shaken/final.data)
spam_iter=$(grep -m1 '"iterations"' relaxed/run.json | grep -o '[0-9]*')
spam_e=$(tail -1 relaxed/thermo.csv | awk -F, -v n="$atoms" '{ printf "%.12f", $4 / n }')
shaken_e=$(tail -1 shaken/thermo.csv | awk -F, -v n="$atoms" '{ printf "%.12f", $4 / n }')
lmp_start=$(awk '/Step/ { getline; print $2; exit }' lammps.log)
lmp_iter=$(awk '/Iterations, force evaluations/ { print $5 }' lammps.log)
lmp_e=$(awk '/Energy initial, next-to-last, final/ { getline; print $3 }' lammps.log)
echo "shaken state, energy per atom: spam $shaken_e, LAMMPS reading spam's data file $lmp_start"
echo "FIRE to |F| < 1e-10: spam $spam_iter iterations, energy per atom $spam_e; LAMMPS $lmp_iter iterations, $lmp_e"
