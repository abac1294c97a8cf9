#!/usr/bin/env bash
# spam's domain decomposition against one process and against LAMMPS with MPI, on the 2D scene of
# benchmarks/lammps/hoover2d.toml at 10^6 particles (1000 columns x 1000 rows of Eq. 27
# particles, kT = 0.5, velocity Verlet dt = 0.01, skin 0.3): one rank, two ranks of one thread,
# one process of two threads; LAMMPS with one and two ranks (in.hoover2d, the same scene). Then
# SPAM: cases/taylor-green at 10^6 particles (1000 x 1000, the same 10 x 10 vortices of
# wavelength 100; continuity density, pair viscosity, density diffusion, shifting, leapfrog) on
# one rank, two ranks and two threads. Each line gives particle-steps/s of the stepping (spam's
# loop_seconds, LAMMPS's Loop time) and of the whole run, and the speed-up over one rank of the
# same code.
# With LOAD=2, two busy processes share the machine while it measures (a loaded machine).
#
# Usage: benchmarks/mpi/compare.sh [STEPS (200)] [SPAM_STEPS (20)]
# Environment: SPAM_RUN (default build/bin/spam-run), MPIRUN (default mpirun), LMP (default lmp;
# skipped where absent), OUT (default a mktemp dir), LOAD (default 0).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
steps=${1:-200}
spam_steps=${2:-20}
spam=${SPAM_RUN:-$root/build/bin/spam-run}
mpirun=${MPIRUN:-mpirun}
lmp=${LMP:-lmp}
out=${OUT:-$(mktemp -d /tmp/spam-mpi.XXXXXX)}
load=${LOAD:-0}
mkdir -p "$out"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
dt=0.01
duration=$(awk -v n="$steps" -v dt="$dt" 'BEGIN { printf "%.10g", n * dt }')
size=(--set particles.columns=1000 --set particles.rows=1000 --set "box.hi=[1000.0, 866.0254037844386]")

json() { grep -m1 "\"$2\"" "$1" | sed -E 's/.*: *([-0-9.eE+]+).*/\1/'; }
busy=()
if ((load > 0)); then
  for ((k = 0; k < load; ++k)); do (while :; do :; done) & busy+=($!); done
  trap 'kill "${busy[@]}" 2> /dev/null' EXIT
fi

echo "# spam MPI, $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores, $load busy processes beside, load: $(cut -d' ' -f1-3 /proc/loadavg)"
grep -m1 'model name' /proc/cpuinfo | sed 's/.*: /# /'
echo "## hoover2d, 10^6 particles, $steps steps"
scene=("$here/../lammps/hoover2d.toml" "${size[@]}" --set "stages.0.duration=$duration" --set "stages.0.thermo_interval=$duration")
spam_line() { # spam_line TAG LAUNCH... : runs spam-run on "${scene[@]}" as LAUNCH says, prints its rates
  local tag=$1
  shift
  "$@" "$spam" "${scene[@]}" -o "$out/$tag" --force -q > "$out/$tag.out" 2>&1
  local j=$out/$tag/run.json
  local loop whole
  loop=$(json "$j" loop_particle_steps_per_second)
  whole=$(json "$j" particle_steps_per_second)
  printf '%-22s loop %10.4g atom-steps/s  whole run %10.4g  (builds %s)\n' "$tag" "$loop" "$whole" "$(json "$j" neighbour_builds)"
  echo "$loop" > "$out/$tag.rate"
}
spam_line "spam 1 rank"  env OMP_NUM_THREADS=1
spam_line "spam 2 ranks" "$mpirun" -np 2 -x OMP_NUM_THREADS=1
spam_line "spam 2 threads" env OMP_NUM_THREADS=2
awk -v a="$(cat "$out/spam 1 rank.rate")" -v b="$(cat "$out/spam 2 ranks.rate")" -v c="$(cat "$out/spam 2 threads.rate")" \
  'BEGIN { printf "spam: 2 ranks / 1 rank = %.3f (target >= 1.85), 2 threads / 1 = %.3f\n", b / a, c / a }'
# The halo against its model: each rank's ghosts are the particles of the rank above within
# cutoff + skin of the face between them, density (2/sqrt 3 on the triangular lattice of spacing
# 1) times the face's length (1000: the cut is along y) times sqrt 2 + 0.3; each step sends a
# ghost's x and v (4 doubles) down and its force (2) back up.
awk -v g="$(json "$out/spam 2 ranks/run.json" ghosts)" 'BEGIN { m = 2 * (2 / sqrt(3)) * 1000 * (sqrt(2) + 0.3);
  printf "halo: %d ghosts on the 2 ranks, model %.0f (%+.1f%%); %.0f kB a step for each rank, out and back\n", g, m, 100 * (g - m) / m, g / 2 * 6 * 8 / 1000 }'

if command -v "$lmp" > /dev/null 2>&1; then
  "$here/../lammps/make_table.sh" "$out/hoover.table" 10000
  lmp_line() { # lmp_line TAG LAUNCH...
    local tag=$1
    shift
    local log="$out/$tag.log"
    (cd "$out" && "$@" "$lmp" -in "$here/../lammps/in.hoover2d" -var steps "$steps" -var thermo "$steps" -var nx 1000 -var ny 500 \
        -var table "$out/hoover.table" -log "$log" -screen none)
    awk '/^Loop time of/ { t = $4; s = $9; n = $12 } END { printf "%.6g\n", n * s / t }' "$log" > "$out/$tag.rate"
    printf '%-22s loop %10.4g atom-steps/s\n' "$tag" "$(cat "$out/$tag.rate")"
  }
  lmp_line "lammps 1 rank" env OMP_NUM_THREADS=1
  lmp_line "lammps 2 ranks" "$mpirun" -np 2 --mca mpi_yield_when_idle 1 -x OMP_NUM_THREADS=1
  awk -v a="$(cat "$out/lammps 1 rank.rate")" -v b="$(cat "$out/lammps 2 ranks.rate")" -v s="$(cat "$out/spam 2 ranks.rate")" \
    'BEGIN { printf "lammps: 2 ranks / 1 rank = %.3f; spam 2 ranks / lammps 2 ranks = %.3f (target >= 2)\n", b / a, s / b }'
else
  echo "(no $lmp: the LAMMPS lines are left out; on Debian 12: apt-get install lammps)"
fi

# SPAM: the Taylor-Green vortices, dt = 0.04.
tg=$(awk -v n="$spam_steps" 'BEGIN { printf "%.10g", n * 0.04 }')
echo "## taylor-green (SPAM), 10^6 particles, $spam_steps steps"
scene=("$root/cases/taylor-green" --set particles.columns=1000 --set particles.rows=1000 --set "box.hi=[1000.0, 1000.0]"
       --set "stages.0.duration=$tg" --set "stages.0.thermo_interval=$tg")
spam_line "spam-sph 1 rank" env OMP_NUM_THREADS=1
spam_line "spam-sph 2 ranks" "$mpirun" -np 2 -x OMP_NUM_THREADS=1
spam_line "spam-sph 2 threads" env OMP_NUM_THREADS=2
awk -v a="$(cat "$out/spam-sph 1 rank.rate")" -v b="$(cat "$out/spam-sph 2 ranks.rate")" -v c="$(cat "$out/spam-sph 2 threads.rate")" \
  'BEGIN { printf "spam SPAM: 2 ranks / 1 rank = %.3f (target >= 1.85), 2 threads / 1 = %.3f\n", b / a, c / a }'
echo "outputs in $out"
