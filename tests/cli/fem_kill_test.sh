#!/usr/bin/env bash
# Crash test of the FE run's persistence (as dem_kill_test.sh for the DEM): an FE case with
# frequent checkpoints is SIGKILLed at random moments, resumed each time, and must end with every
# file bit for bit equal to an uninterrupted run's, with no torn CSV row after any kill.
set -euo pipefail
source "$(dirname "$0")/torn_rows.sh"
exe=$1; out=$2
rm -rf "$out"; mkdir -p "$out"; cd "$out"
cat > case.toml <<'TOML'
[mesh]
width = 0.5
height = 1.0
nx = 8
ny = 40
[material]
model = "mohr_coulomb"
[boundary]
left = "roller"
right = "roller"
bottom = "viscous"
[[load]]
type = "pressure"
x0 = 0.0
x1 = 0.5
value = 100e3
time_function = "haversine"
frequency_hz = 15.0
[solver]
time = 4.0
gravity = [0.0, -9.81]
output_every = 200
TOML
timed "$exe" fem --case case.toml --out full --quiet --no-vtk --checkpoint-every 500 > /dev/null
fail=0
round_check() {
  local torn; torn=$(torn_rows killed)
  if [ -n "$torn" ]; then echo "FAIL round $1: torn rows in $torn"; fail=1; fi
}
kill_rounds "$(kill_window 419)" round_check "$exe" fem --case case.toml --out killed --quiet --no-vtk --resume --checkpoint-every 500
"$exe" fem --case case.toml --out killed --quiet --no-vtk --resume --checkpoint-every 500 > /dev/null
for f in nodes.csv elements.csv load_displacement.csv; do
  cmp -s "full/$f" "killed/$f" || { echo "FAIL $f differs after $kills kills and resumes (seed $seed)"; fail=1; }
done
[ "$kills" -ge 3 ] || { echo "FAIL only $kills of 8 runs were still alive to be killed: the test did not test"; fail=1; }
[ $fail -eq 0 ] && echo "PASS $kills SIGKILLs at random points of an FE run, resumed: every file equals the uninterrupted run's"
exit $fail
