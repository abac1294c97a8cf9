#!/usr/bin/env bash
# Failing writes, by fault injection (SPAM_FAULT_WRITE=NAME@K: the K-th write of a file whose
# name holds NAME fails as a full disk would). For a frame, the frame collection, thermo.csv and
# a checkpoint: spam-run stops with exit status 3 and a message naming the file and the reason;
# run.json says "write failed"; every file already written is whole (the frames the collection
# lists, byte for byte those of an uninterrupted run; thermo.csv a prefix of its rows); and
# spam-run --restart goes on from the last checkpoint to outputs byte-identical to the
# uninterrupted run's. Usage: fault_test.sh SPAM_RUN SOURCE OUT
set -euo pipefail
spam_run=$1 source=$2 out=$3
rm -rf "$out"
mkdir -p "$out"

fail() { echo "FAIL: $*"; exit 1; }

# The harmonic chain: 10240 RK4 steps, a frame every 1280, a checkpoint every 2000.
case_dir=$source/cases/harmonic-chain
args=(--set checkpoint.interval_steps=2000)
"$spam_run" "$case_dir" -q -o "$out/whole" "${args[@]}" || fail "the uninterrupted run failed"

# name fault: each fault lands after the first checkpoint (step 2000).
for spec in "frame particles_000003.vtp" "collection particles.pvd@3" "thermo thermo.csv@4" "checkpoint checkpoint.bin@2"; do
  name=${spec%% *} fault=${spec#* }
  dir=$out/$name
  set +e
  SPAM_FAULT_WRITE=$fault "$spam_run" "$case_dir" -q -o "$dir" "${args[@]}" 2> "$out/$name.err"
  rc=$?
  set -e
  [ $rc -eq 3 ] || fail "$name: exit status $rc, expected 3 (stderr: $(cat "$out/$name.err"))"
  file=${fault%@*}
  grep -q "$file" "$out/$name.err" || fail "$name: the message does not name $file: $(cat "$out/$name.err")"
  grep -q "No space left on device" "$out/$name.err" || fail "$name: the message does not say why: $(cat "$out/$name.err")"
  grep -q '"exit": "write failed"' "$dir/run.json" || fail "$name: run.json does not say the write failed"
  ls "$dir" | grep -q '\.tmp' && fail "$name: a temporary file was left behind"
  # What is there is whole: every frame the collection lists, as the uninterrupted run wrote it.
  for f in $(grep -o 'frames/[a-z_0-9]*\.vtp' "$dir/particles.pvd"); do
    cmp -s "$dir/$f" "$out/whole/$f" || fail "$name: $f differs from the uninterrupted run's"
  done
  head -c "$(stat -c %s "$dir/thermo.csv")" "$out/whole/thermo.csv" | cmp -s - "$dir/thermo.csv" || fail "$name: thermo.csv is not a prefix of the whole run's"
  [ -f "$dir/checkpoint.bin" ] || fail "$name: no checkpoint left to restart from"
  "$spam_run" --restart "$dir" -q || fail "$name: the restart failed"
  for f in thermo.csv particles.pvd checkpoint.bin; do cmp -s "$out/whole/$f" "$dir/$f" || fail "$name: $f differs after the restart"; done
  [ "$(ls "$out/whole/frames")" = "$(ls "$dir/frames")" ] || fail "$name: other frames than the uninterrupted run's"
  for f in "$out/whole"/frames/*; do cmp -s "$f" "$dir/frames/$(basename "$f")" || fail "$name: $(basename "$f") differs after the restart"; done
  echo "$name: $(head -1 "$out/$name.err" | cut -c1-120); restart byte-identical"
done
echo "fault_test: all passed"
