#!/usr/bin/env bash
# Seeds for the checkpoint fuzzer: the payloads of checkpoints of short runs of several cases
# (RK4, Gear and Verlet histories, thermostat variables, diagnostics with running sums).
# Usage: scripts/checkpoint-seeds.sh SPAM_RUN SEED_DIR
set -euo pipefail
spam_run=$(realpath "$1") seeds=$(realpath -m "$2")
top=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$seeds"
seed() {  # name case overrides...
  local name=$1 case=$2
  shift 2
  (cd "$top" && "$spam_run" "cases/$case" -q -o "$work/$name" "$@")  # relative: no machine paths in the seeds
  # Strip the frame: 8-byte magic, 4-byte version, 8-byte length in front, 4-byte CRC behind.
  tail -c +21 "$work/$name/checkpoint.bin" | head -c -4 > "$seeds/$name.bin"
}
seed chain-rk4 harmonic-chain --set stages.0.duration=1.28
seed chain-gear harmonic-chain --set integrator.type=gear --set stages.0.duration=1.28
seed chain-verlet harmonic-chain --set integrator.type=verlet --set stages.0.duration=1.28
seed oscillator nose-hoover-oscillator --set stages.0.duration=20
seed phi4 phi4-heat-flow --set particles.count=20 --set stages.0.duration=20 --set diagnostics.0.start=1
seed column column-md --set particles.columns=10 --set particles.rows=10 --set 'box.hi=[20.0,120.0]' \
  --set stages.0.duration=0.5 --set stages.1.duration=0.5
ls -l "$seeds"
