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
timed "$exe" "${args[@]}" --out "$out/full" > /dev/null
fail=0
round_check() {
  if grep -q "error" "$out/err_$1.txt"; then echo "FAIL round $1: $(cat "$out/err_$1.txt")"; fail=1; fi
}
ERR_DIR=$out kill_rounds "$(kill_window 419)" round_check "$exe" "${args[@]}" --out "$out/killed" --resume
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
