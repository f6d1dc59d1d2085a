#!/usr/bin/env bash
# Crash test of the DEM run's persistence: a run with frequent checkpoints is SIGKILLed at random
# moments (in a checkpoint, a CSV flush or a ParaView frame, wherever it is), resumed each time,
# and must end with every file bit for bit equal to an uninterrupted run's; after each kill the
# checkpoint must be readable (the resume succeeds) and no CSV may hold a torn row.
set -euo pipefail
source "$(dirname "$0")/torn_rows.sh"
exe=$1; scenes=$2; out=$3
rm -rf "$out"; mkdir -p "$out"
# The resume scene, long enough to be killed many times (about 2 s of work).
sed -e 's/^steps = 6000$/steps = 400000/' -e 's/^output_every = 500$/output_every = 400/' \
    -e 's/^vtk_every = 1500$/vtk_every = 6000/' "$scenes/resume.toml" > "$out/long.toml"
grep -q '^steps = 400000$' "$out/long.toml" || { echo "FAIL the scene template changed"; exit 1; }
timed env OMP_NUM_THREADS=1 "$exe" dem --scene "$out/long.toml" --out "$out/full" --quiet --checkpoint-every 1500 > /dev/null
fail=0
# Disc 12 leaves the domain about half way (step ~203,000): the kills and resumes cross its retirement.
grep -q '"lost_discs": \[{"id": 12, "step": 2' "$out/full/run.json" || { echo "FAIL disc 12 was not retired mid-run (run.json lost_discs)"; fail=1; }
round_check() {  # no torn rows: every CSV line has the header's number of fields
  local torn; torn=$(torn_rows "$out"/killed)
  if [ -n "$torn" ]; then echo "FAIL round $1: torn rows in $torn"; fail=1; fi
}
ERR_DIR=$out kill_rounds "$(kill_window 319)" round_check env OMP_NUM_THREADS=1 "$exe" dem --scene "$out/long.toml" --out "$out/killed" --quiet \
  --resume --checkpoint-every 1500
OMP_NUM_THREADS=1 "$exe" dem --scene "$out/long.toml" --out "$out/killed" --quiet --resume --checkpoint-every 1500 > /dev/null
for f in discs.csv walls.csv energy.csv bonds.csv bond_breaks.csv servo.csv clumps.csv monitor.csv contacts.csv vtk/discs.pvd; do
  cmp -s "$out/full/$f" "$out/killed/$f" || { echo "FAIL $f differs after $kills kills and resumes (seed $seed)"; fail=1; }
done
ls "$out"/killed/*.tmp > /dev/null 2>&1 && echo "note: a temporary file was left by a kill (harmless: rewritten next time)"
[ "$kills" -ge 3 ] || { echo "FAIL only $kills of 8 runs were still alive to be killed: the test did not test"; fail=1; }
[ $fail -eq 0 ] && echo "PASS $kills SIGKILLs at random points, resumed: every file equals the uninterrupted run's"
exit $fail
