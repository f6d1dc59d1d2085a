#!/usr/bin/env bash
# Crash test of the sample preparation's persistence: a preparation with frequent checkpoints is
# SIGKILLed at random moments (in a checkpoint, in a lift's set-up, while writing the sample),
# resumed each time, and must end with every file bit for bit equal to an uninterrupted run's;
# after each kill the checkpoint must be readable (the resume succeeds), and at the end no CSV
# may hold a torn row.
set -euo pipefail
source "$(dirname "$0")/torn_rows.sh"
exe=$1; dir=$2; out=$3
rm -rf "$out"; mkdir -p "$out"
cfg="$dir/sample_small.toml"
export OMP_NUM_THREADS=1
args=(sample --config "$cfg" --quiet --no-vtk --keep --checkpoint-every 1500)
"$exe" "${args[@]}" --out "$out/full" > /dev/null
seed=${KILL_SEED:-$RANDOM}
echo "kill seed $seed"
RANDOM=$seed
kills=0
fail=0
for round in $(seq 1 8); do
  "$exe" "${args[@]}" --out "$out/killed" --resume > /dev/null 2> "$out/err_$round.txt" &
  pid=$!  # the program itself (not a subshell), so the kill reaches it
  sleep "0.$(printf '%03d' $((RANDOM % 400 + 20)))"
  if kill -9 "$pid" 2> /dev/null; then kills=$((kills + 1)); fi
  set +e; wait "$pid" 2> /dev/null; set -e
  if grep -q "error" "$out/err_$round.txt"; then echo "FAIL round $round: $(cat "$out/err_$round.txt")"; fail=1; fi
done
# The sample's files are written once, at the end (a kill while writing them is repaired by the
# next resume, which rewrites them from the finished checkpoint): checked after the last run.
"$exe" "${args[@]}" --out "$out/killed" --resume > /dev/null
torn=$(torn_rows "$out"/killed)
[ -z "$torn" ] || { echo "FAIL torn rows in $torn after the last resume"; fail=1; }
for f in sample.toml layers.csv grains.csv psd.csv discs.csv contacts.csv bonds.csv sample.svg; do
  cmp -s "$out/full/$f" "$out/killed/$f" || { echo "FAIL $f differs after $kills kills and resumes (seed $seed)"; fail=1; }
done
grep -v wall_seconds "$out/full/sample.json" > "$out/a.json"; grep -v wall_seconds "$out/killed/sample.json" > "$out/b.json"
cmp -s "$out/a.json" "$out/b.json" || { echo "FAIL sample.json differs (seed $seed)"; fail=1; }
[ "$kills" -ge 3 ] || { echo "FAIL only $kills of 8 runs were still alive to be killed: the test did not test"; fail=1; }
[ $fail -eq 0 ] && echo "PASS $kills SIGKILLs at random points, resumed: every file equals the uninterrupted run's"
exit $fail
