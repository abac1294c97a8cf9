#!/usr/bin/env bash
# Side by side with LAMMPS: runs spam-run and LAMMPS (serial, one thread each) in alternation on
# the same machine and prints atom-steps/s per core for each and the ratio spam / LAMMPS.
#   1. hoover2d: 5000 particles of Hoover's Eq. 27, periodic triangular lattice, kT = 0.5,
#      velocity Verlet dt = 0.01, skin 0.3 (hoover2d.toml / in.hoover2d + a 10000-point table);
#      and the same at 10^6 particles (1000 x 1000 rows; once each, BIG_STEPS steps);
#   2. lj3d: the LAMMPS bench/in.lj melt (32000 atoms, fcc 0.8442, kT 1.44; lj3d.toml / in.lj),
#      LAMMPS with the benchmark's rebuild every 20 steps unchecked, and checked every step as
#      spam does.
# LAMMPS is a peer to measure against, never a dependency of spam.
#
# Usage: benchmarks/lammps/compare.sh [REPS (2)] [HOOVER_STEPS (2000)] [LJ_STEPS (200)] [BIG_STEPS (200; 0 skips)]
# Environment: SPAM_RUN (default build/bin/spam-run), LMP (default lmp), OUT (default a mktemp dir).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
reps=${1:-2}
hsteps=${2:-2000}
ljsteps=${3:-200}
bigsteps=${4:-200}
spam=${SPAM_RUN:-$root/build/bin/spam-run}
lmp=${LMP:-lmp}

if ! command -v "$lmp" > /dev/null 2>&1; then
  echo "compare.sh: LAMMPS ($lmp) not found. On Debian 12: sudo apt-get install -y lammps" >&2
  exit 2
fi
if [[ ! -x $spam ]]; then
  echo "compare.sh: $spam not found; build spam first (scripts/build.sh)" >&2
  exit 2
fi
out=${OUT:-$(mktemp -d /tmp/spam-lammps.XXXXXX)}
mkdir -p "$out"
"$here/make_table.sh" "$out/hoover.table" 10000
dt=0.01
duration=$(awk -v n="$hsteps" -v dt="$dt" 'BEGIN { printf "%.10g", n * dt }')

json() { # json FILE KEY: the first number after "KEY":
  grep -m1 "\"$2\"" "$1" | sed -E 's/.*: *([-0-9.eE+]+).*/\1/'
}
lmp_rate() { # atom-steps/s from "Loop time of T on P procs for S steps with N atoms"
  awk '/^Loop time of/ { t = $4; s = $9; n = $12 } END { printf "%.4g", n * s / t }' "$1"
}
lmp_energy() { # first and last TotEng of the thermo table (column 5 of in.hoover2d's style)
  awk '/^ *Step /{on=1; next} /^Loop time/{on=0} on && NF>=5 { if (!have) { e0=$5; have=1 } e1=$5 }
       END { printf "E0 %.10g E1 %.10g drift %.3g", e0, e1, (e1-e0)/(e0<0?-e0:e0) }' "$1"
}
lmp_field() { grep -m1 "$2" "$1" | sed -E 's/.*= *//'; }

spam_run() { # spam_run TAG STEPS [CASE DT THERMO [--set KEY=VALUE...]]
  local tag=$1 steps=$2 case=${3:-$here/hoover2d.toml} step=${4:-$dt} thermo=${5:-2.0}  # rows as LAMMPS's: every 200 steps
  shift $(($# < 5 ? $# : 5))
  "$spam" "$case" -o "$out/$tag" --force -q --threads 1 \
      --set "stages.0.duration=$(awk -v n="$steps" -v dt="$step" 'BEGIN { printf "%.10g", n * dt }')" \
      --set "stages.0.thermo_interval=$thermo" "$@" > "$out/$tag.out" 2>&1
}

echo "# spam vs LAMMPS, one thread each, $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores, load: $(cut -d' ' -f1-3 /proc/loadavg)"
# The processor as the system reports it: this kind of virtual machine has run 2-3x faster on
# some days than on others, so a figure compares only with figures under the same line.
echo "# cpu: $(awk -F': ' '/^model name/ { m = $2 } /^cpu family/ { f = $2 } /^model\t/ { n = $2 } END { printf "%s, family %s, model %s", m, f, n }' /proc/cpuinfo)"
echo "# output in $out"

# spam's fixed cost (set-up, first neighbour build, first and last frame, checkpoint) in its
# wall_seconds: a 10-step run, subtracted nowhere, printed for judging the start-up share.
OMP_NUM_THREADS=1 spam_run spam-startup 10
echo "spam start-up (10-step run): wall_seconds $(json "$out/spam-startup/run.json" wall_seconds), loop_seconds $(json "$out/spam-startup/run.json" loop_seconds)"
echo "# atom-steps/s: spam's stepping (loop_seconds: no start-up, frames or checkpoint), LAMMPS's Loop time"

echo
echo "## hoover2d: 5000 particles, Eq. 27, $hsteps steps of dt = $dt"
printf '%-6s %-4s %12s %10s %s\n' code run atom-steps/s wall_s "energy / neighbours"
s_sum=0; l_sum=0
for ((k = 1; k <= reps; ++k)); do
  OMP_NUM_THREADS=1 spam_run "spam-hoover-$k" "$hsteps"
  j=$out/spam-hoover-$k/run.json
  r=$(json "$j" loop_particle_steps_per_second)
  e0=$(json "$j" initial_total); e1=$(json "$j" final_total)
  printf '%-6s %-4s %12.4g %10.3f E0 %.10g E1 %.10g drift %.3g (max %.3g); neighbour builds %s; whole run %.4g\n' spam "$k" "$r" \
    "$(json "$j" loop_seconds)" "$e0" "$e1" "$(awk -v a="$e0" -v b="$e1" 'BEGIN { print (b-a)/(a<0?-a:a) }')" \
    "$(json "$j" max_relative_drift)" "$(json "$j" neighbour_builds)" "$(json "$j" particle_steps_per_second)"
  s_sum=$(awk -v a="$s_sum" -v b="$r" 'BEGIN { print a + b }')

  log=$out/lmp-hoover-$k.log
  (cd "$out" && OMP_NUM_THREADS=1 "$lmp" -in "$here/in.hoover2d" -var steps "$hsteps" -var thermo 200 \
      -var table "$out/hoover.table" -log "$log" -screen none)
  r=$(lmp_rate "$log")
  printf '%-6s %-4s %12.4g %10.3f %s; neighbour builds %s, pairs in the list %s\n' lammps "$k" "$r" \
    "$(awk '/^Loop time of/ { print $4 }' "$log")" "$(lmp_energy "$log")" \
    "$(lmp_field "$log" 'Neighbor list builds')" "$(lmp_field "$log" 'Total # of neighbors')"
  l_sum=$(awk -v a="$l_sum" -v b="$r" 'BEGIN { print a + b }')
done
echo "LAMMPS version: $(head -1 "$out/lmp-hoover-1.log")"
awk -v s="$s_sum" -v l="$l_sum" -v n="$reps" 'BEGIN {
  printf "hoover2d mean: spam %.4g, LAMMPS %.4g atom-steps/s per core; spam / LAMMPS = %.3f (target >= 2)\n", s/n, l/n, s/l }'

if ((bigsteps > 0)); then
  echo
  echo "## hoover2d at 10^6 particles (1000 columns x 1000 rows), $bigsteps steps of dt = $dt, once each"
  OMP_NUM_THREADS=1 spam_run spam-hoover-big "$bigsteps" "$here/hoover2d.toml" "$dt" "$(awk -v n="$bigsteps" -v dt="$dt" 'BEGIN { printf "%.10g", n * dt }')" \
      --set particles.columns=1000 --set particles.rows=1000 --set "box.hi=[1000.0, 866.0254037844386]"
  j=$out/spam-hoover-big/run.json
  s_big=$(json "$j" loop_particle_steps_per_second)
  printf '%-6s %12.4g atom-steps/s, loop %.3f s, neighbour builds %s, %s particles\n' spam "$s_big" "$(json "$j" loop_seconds)" \
    "$(json "$j" neighbour_builds)" "$(json "$j" particles)"
  log=$out/lmp-hoover-big.log
  (cd "$out" && OMP_NUM_THREADS=1 "$lmp" -in "$here/in.hoover2d" -var steps "$bigsteps" -var thermo "$bigsteps" -var nx 1000 -var ny 500 \
      -var table "$out/hoover.table" -log "$log" -screen none)
  l_big=$(lmp_rate "$log")
  printf '%-6s %12.4g atom-steps/s, loop %.3f s, neighbour builds %s\n' lammps "$l_big" "$(awk '/^Loop time of/ { print $4 }' "$log")" \
    "$(lmp_field "$log" 'Neighbor list builds')"
  awk -v s="$s_big" -v l="$l_big" 'BEGIN { printf "hoover2d 10^6: spam / LAMMPS = %.3f\n", s/l }'
fi

echo
echo "## lj3d: LAMMPS bench/in.lj, 32000 atoms, $ljsteps steps of dt = 0.005 (spam: lj3d.toml)"
s_sum=0; l_sum=0; c_sum=0
for ((k = 1; k <= reps; ++k)); do
  # in.lj has no thermo command: LAMMPS computes the energy at the first and last step only.
  OMP_NUM_THREADS=1 spam_run "spam-lj-$k" "$ljsteps" "$here/lj3d.toml" 0.005 "$(awk -v n="$ljsteps" 'BEGIN { printf "%.10g", n * 0.005 }')"
  j=$out/spam-lj-$k/run.json
  r=$(json "$j" loop_particle_steps_per_second)
  printf '%-6s %-4s %12.4g %10.3f neighbour builds %s (rebuilt when an atom has moved half the skin); whole run %.4g\n' spam "$k" "$r" \
    "$(json "$j" loop_seconds)" "$(json "$j" neighbour_builds)" "$(json "$j" particle_steps_per_second)"
  s_sum=$(awk -v a="$s_sum" -v b="$r" 'BEGIN { print a + b }')
  for check in no yes; do
    log=$out/lmp-lj-$k-$check.log
    every=20; [[ $check == yes ]] && every=1
    (cd "$out" && OMP_NUM_THREADS=1 "$lmp" -sf opt -in "$here/in.lj" -var steps "$ljsteps" -var every $every -var check $check \
        -log "$log" -screen none)
    r=$(lmp_rate "$log")
    printf '%-6s %-4s %12.4g %10.3f (lj/cut/opt, every %s check %s); neighbour builds %s, pairs in the list %s\n' lammps "$k" "$r" \
      "$(awk '/^Loop time of/ { print $4 }' "$log")" $every $check \
      "$(lmp_field "$log" 'Neighbor list builds')" "$(lmp_field "$log" 'Total # of neighbors')"
    if [[ $check == no ]]; then l_sum=$(awk -v a="$l_sum" -v b="$r" 'BEGIN { print a + b }'); else c_sum=$(awk -v a="$c_sum" -v b="$r" 'BEGIN { print a + b }'); fi
  done
done
awk -v s="$s_sum" -v l="$l_sum" -v c="$c_sum" -v n="$reps" 'BEGIN {
  printf "lj3d mean: spam %.4g, LAMMPS %.4g (bench rule), %.4g (checked every step) atom-steps/s per core; spam / LAMMPS = %.3f, %.3f (target > 1)\n", s/n, l/n, c/n, s/l, s/c }'
