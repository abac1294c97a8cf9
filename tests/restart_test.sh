#!/usr/bin/env bash
# Checkpoints and exact restarts. For each scene a run is stopped mid-way (SIGKILL after a
# checkpoint has been written, or SIGINT, which writes one), then `spam-run --restart OUT` goes
# on; its final checkpoint (the whole state, integrator history and diagnostics' sums), thermo.csv,
# particles.pvd and every frame must be byte-identical to those of an uninterrupted run. Then a
# corrupted and a truncated checkpoint must be refused (exit 2, a clear message) without touching
# the outputs. Usage: restart_test.sh SPAM_RUN SOURCE OUT
set -euo pipefail
spam_run=$1 source=$2 out=$3
rm -rf "$out"
mkdir -p "$out"

fail() { echo "FAIL: $*"; exit 1; }

source "$(dirname "${BASH_SOURCE[0]}")/same_outputs.sh"
restarted_outputs() {  # a b: b was restarted and ends with a's outputs
  same_outputs "$1" "$2"
  grep -q '"restarted_at_step"' "$2/run.json" || fail "$2/run.json does not say it was restarted"
}

# name signal case overrides...: run uninterrupted, then stopped by the signal and restarted.
check_scene() {
  local name=$1 sig=$2 case=$3
  shift 3
  local a="$out/$name-whole" b="$out/$name-$sig"
  "$spam_run" "$case" -q -o "$a" "$@" || fail "$name: the uninterrupted run failed"
  "$spam_run" "$case" -q -o "$b" "$@" &
  local pid=$!
  # SIGKILL once a checkpoint exists; SIGINT a little after the run has started.
  local wait_for=$b/checkpoint.bin
  [ "$sig" = INT ] && wait_for=$b/run.json
  for _ in $(seq 600); do [ -f "$wait_for" ] && break; sleep 0.02; done
  [ "$sig" = INT ] && sleep 0.3
  kill -s "$sig" "$pid"
  wait "$pid" && fail "$name: the run finished before SIG$sig reached it; lengthen it"
  grep -q '"exit": "running"\|"exit": "interrupted' "$b/run.json" || fail "$name: SIG$sig did not land mid-run"
  "$spam_run" --restart "$b" -q || fail "$name: the restart failed"
  restarted_outputs "$a" "$b"
  echo "$name: SIG$sig at step $(grep -o '"restarted_at_step": [0-9]*' "$b/run.json" | grep -o '[0-9]*$'), restart bitwise identical"
}

# RK4, two stages (x periodic, then released), neighbour list with re-sorting, rescaling.
check_scene column-md KILL "$source/cases/column-md" --set particles.columns=30 --set particles.rows=30 \
  --set 'box.hi=[30.0,120.0]' --set stages.0.duration=60 --set stages.1.duration=20 --set checkpoint.interval_steps=1000
# Gear (Nordsieck history), Nose-Hoover reservoirs, the chain profile's running sums.
check_scene phi4-gear KILL "$source/cases/phi4-heat-flow" --set particles.count=100 --set integrator.type=gear \
  --set stages.0.duration=8000 --set stages.0.frame_interval=1000 --set diagnostics.0.start=100 \
  --set checkpoint.interval_steps=40000
# The Langevin stage, then the free one: the heat current's ring of samples and lag sums.
check_scene phi4-green-kubo KILL "$source/cases/phi4-heat-flow/green-kubo.toml" --set stages.0.duration=200 \
  --set diagnostics.0.start=200 --set diagnostics.0.window=100 --set stages.1.duration=6000 --set checkpoint.interval_steps=40000
# Poincare section and Lyapunov exponent (a companion trajectory with its own integrator).
check_scene nose-hoover INT "$source/cases/nose-hoover-oscillator" --set integrator.type=gear --set stages.0.duration=8000
# A case with no [checkpoint] table: the wall-clock interval (here 30 ms) writes the checkpoint
# that a SIGKILL then leaves to --restart.
check_scene column-wall-clock KILL "$source/cases/column-md" --set particles.columns=30 --set particles.rows=30 \
  --set 'box.hi=[30.0,120.0]' --set stages.0.duration=60 --set stages.1.duration=20 --checkpoint-minutes 0.0005
# Velocity Verlet (accelerations kept between steps).
check_scene chain-verlet INT "$source/cases/harmonic-chain" --set integrator.type=verlet --set stages.0.duration=32000 \
  --set stages.0.frame_interval=3200

# A minimize stage after the dynamics: the checkpoint of a stage before it holds FIRE not yet
# begun (no forces), and the restart takes it so (before, it stopped: "fire forces: expected
# 12288 values, found 0").
check_scene verlet-then-fire KILL "$source/tests/mpi/lj-minimize.toml" --set stages.0.duration=4 --set checkpoint.interval_steps=200

# The leapfrog (the rates of the last step kept), dissipative SPAM with the energy equation,
# mirror walls and reflecting operations (each a sync that evaluates anew).
check_scene rb-leapfrog KILL "$source/cases/rayleigh-benard/small.toml" --set integrator.type=leapfrog \
  --set stages.0.duration=600 --set stages.0.frame_interval=100 --set checkpoint.interval_steps=200

# An adaptive step (the next step kept in the checkpoint; steps cut to land on the rows).
check_scene dam-break-adaptive KILL "$source/cases/dam-break" --set integrator.adaptive.courant=0.2 --set integrator.dt=0.05 \
  --set stages.0.duration=20 --set stages.0.frame_interval=5 --set checkpoint.interval_steps=300

# Grid fields averaged between frames (their sums in the checkpoint), with the pressure tensor.
check_scene fields-average KILL "$source/cases/column-md" --set particles.columns=30 --set particles.rows=30 \
  --set 'box.hi=[30.0,120.0]' --set 'fields.lo=[-15.0,-5.0]' --set 'fields.hi=[45.0,35.0]' --set 'fields.cells=[30,20]' \
  --set fields.every=25 --set stages.0.duration=60 --set stages.1.duration=20 --set checkpoint.interval_steps=1050

# The MD measurements' running sums: the rdf histogram, the diffusion origins and correlations.
check_scene lj-fluid KILL "$source/cases/lj-fluid" --set stages.0.duration=2 --set stages.1.duration=30 \
  --set diagnostics.2.start=2 --set diagnostics.3.start=2 --set checkpoint.interval_steps=1500

# A FIRE minimisation (its step, mixing and counters kept in the checkpoint), killed within it;
# frames as VTK and extended XYZ, and the LAMMPS data file at the end.
check_scene lj-minimize KILL "$source/cases/lj-fluid" --set stages.0.duration=2 --set 'stages.1.minimize={ftol=1e-6}' \
  --set stages.1.duration=20 --set diagnostics.2.start=2 --set diagnostics.3.start=2 --set checkpoint.interval_steps=800 \
  --set 'output={formats=["vtk","xyz"],lammps_data=true}'

# The Langevin thermostat's random stream (kept in the checkpoint), killed within its stage.
check_scene lj-langevin KILL "$source/cases/lj-fluid" --set operations.0.type=langevin --set operations.0.damping=0.5 \
  --set stages.0.duration=20 --set stages.1.duration=4 --set diagnostics.2.start=20 --set diagnostics.3.start=20 \
  --set checkpoint.interval_steps=1000

# A restart on another thread count (5000 particles: two threads take a part each) goes on: the
# rows up to the checkpoint are the same bytes, the later ones agree to round-off (the sums split
# differently): within 1e-9 of the total energy over the 400 steps after it (measured 1e-16 to
# 4e-12). Later they drift apart, as any two chaotic trajectories do (2e-4 at step 3200).
a=$out/threads-whole b=$out/threads-two
threads_args=(--set stages.0.duration=30 --set stages.1.duration=2 --set checkpoint.interval_steps=1600)
"$spam_run" "$source/cases/column-md" -q -o "$a" --threads 1 "${threads_args[@]}" || fail "threads: the uninterrupted run failed"
"$spam_run" "$source/cases/column-md" -q -o "$b" --threads 1 "${threads_args[@]}" &
pid=$!
for _ in $(seq 600); do [ -f "$b/checkpoint.bin" ] && break; sleep 0.02; done
kill -s KILL "$pid"
wait "$pid" && fail "threads: the run finished before SIGKILL reached it; lengthen it"
"$spam_run" --restart "$b" -q --threads 2 || fail "threads: the restart on two threads failed"
at=$(grep -o '"restarted_at_step": [0-9]*' "$b/run.json" | grep -o '[0-9]*$')
[ "$(wc -l < "$a/thermo.csv")" = "$(wc -l < "$b/thermo.csv")" ] || fail "threads: thermo.csv has other rows"
paste -d, "$a/thermo.csv" "$b/thermo.csv" | awk -F, -v at="$at" -v n="$(head -1 "$a/thermo.csv" | awk -F, '{print NF}')" '
  NR == 1 { next }
  { e1 = $5; e2 = $(n + 5); d = e1 - e2; if (d < 0) d = -d; s = e1 < 0 ? -e1 : e1
    if ($1 <= at) { for (k = 1; k <= n; ++k) if ($k != $(n + k)) { print "row of step " $1 " differs before the checkpoint"; exit 1 } }
    else if ($1 <= at + 400 && d > 1e-9 * s) { print "step " $1 ": total energy " e1 " against " e2; exit 1 } }' || fail "threads: the restart on two threads strayed"
echo "threads: restarted at step $at on two threads; rows before it identical, the next 400 steps within 1e-9"

# A kill after the final checkpoint but before the diagnostics' tables and run.json: --restart
# writes them (the same tables), and a completed run's outputs are left as they are.
d="$out/after-final-checkpoint"
cp -r "$out/lj-fluid-whole" "$d"
"$spam_run" --restart "$d" -q || fail "restart of a completed run failed"
cmp -s "$d/run.json" "$out/lj-fluid-whole/run.json" || fail "restart of a completed run rewrote its run.json"
rm "$d/rdf.csv" "$d/diffusion.csv"
echo '{"exit": "running"}' > "$d/run.json"
"$spam_run" --restart "$d" -q || fail "restart after the final checkpoint failed"
for f in rdf.csv diffusion.csv thermo.csv checkpoint.bin particles.pvd; do
  cmp -s "$d/$f" "$out/lj-fluid-whole/$f" || fail "restart after the final checkpoint: $f differs"
done
grep -q '"exit": "completed"' "$d/run.json" || fail "restart after the final checkpoint: run.json does not say completed"
echo "after the final checkpoint: the tables and run.json written, the same tables"

# Corrupted and truncated checkpoints are refused, and the outputs are left as they were.
for damage in corrupt truncate; do
  d="$out/$damage"
  cp -r "$out/column-md-KILL" "$d"
  size=$(stat -c %s "$d/checkpoint.bin")
  if [ $damage = corrupt ]; then
    printf '\x5a' | dd of="$d/checkpoint.bin" bs=1 seek=$((size / 2)) conv=notrunc status=none
    expect="checksum mismatch"
  else
    truncate -s $((size - 100)) "$d/checkpoint.bin"
    expect="truncated"
  fi
  rc=0
  msg=$("$spam_run" --restart "$d" -q 2>&1) || rc=$?
  [ "$rc" -eq 2 ] || fail "$damage checkpoint: exit status $rc, expected 2 ($msg)"
  echo "$msg" | grep -q "$expect" || fail "$damage checkpoint: the message does not say \"$expect\": $msg"
  cmp -s "$d/thermo.csv" "$out/column-md-KILL/thermo.csv" || fail "$damage checkpoint: thermo.csv was touched"
  echo "$damage checkpoint refused: $msg"
done

# A completed run has nothing to restart; a directory without a checkpoint is refused.
"$spam_run" --restart "$out/column-md-whole" -q || fail "restarting a completed run should succeed and do nothing"
mkdir -p "$out/empty"
rc=0
"$spam_run" --restart "$out/empty" -q 2>/dev/null || rc=$?
[ "$rc" -eq 2 ] || fail "restart without a checkpoint: exit status $rc, expected 2"
echo "restart test passed"
