#!/usr/bin/env bash
# Crash test of the sim run's persistence (checkpoint, CSVs, results database): a reduced run with
# a checkpoint every cycle is SIGKILLed at random moments, resumed each time, and must end with
# cycles.csv, hysteresis.csv and the database's cycles equal to an uninterrupted run's; after
# each kill no CSV holds a torn row and the database opens.
set -euo pipefail
source "$(dirname "$0")/../cli/torn_rows.sh"
source "$(dirname "$0")/reduced_sample.sh"
exe=$1; out=$2
reduced_sample "$exe" "$out"
# The reduced model, run long enough (60 cycles, a few seconds) to be killed many times.
sed -e 's/^cycles = 8$/cycles = 60/' -e 's/^snapshots = .*/snapshots = [30, 60]/' -e 's/^hysteresis = .*/hysteresis = [1, 30, 60]/' \
  "$examples/reduced_track.toml" > track.toml
grep -q '^cycles = 60$' track.toml || { echo "FAIL the reduced model's template changed"; exit 1; }
timed "$exe" sim --config track.toml --out full --quiet --checkpoint-every 1 > /dev/null
fail=0
round_check() {
  local torn; torn=$(torn_rows killed)
  if [ -n "$torn" ]; then echo "FAIL round $1: torn rows in $torn"; fail=1; fi
  if [ -f killed/results.sqlite ] && ! sqlite3 killed/results.sqlite "SELECT count(*) FROM cycles" > /dev/null; then
    echo "FAIL round $1: the database does not open"; fail=1
  fi
}
# Each kill within an eighth of the uninterrupted run's time (at most 1 s; the 60-cycle run took
# ~4 s alone), so it is still alive to be killed in at least three rounds (with up to 2 s it often
# finished by the fourth, and a seed could leave fewer than 3 kills).
kill_rounds "$(kill_window 1000)" round_check "$exe" sim --config track.toml --out killed --quiet --resume --checkpoint-every 1
"$exe" sim --config track.toml --out killed --quiet --resume --checkpoint-every 1 > /dev/null
for f in cycles.csv hysteresis.csv; do
  cmp -s "full/$f" "killed/$f" || { echo "FAIL $f differs after $kills kills and resumes (seed $seed)"; fail=1; }
done
q="SELECT cycle, settlement_mm, broken_bonds, axial_strain_pct, peak_contact_force_n FROM cycles ORDER BY cycle"
[ "$(sqlite3 full/results.sqlite "$q")" = "$(sqlite3 killed/results.sqlite "$q")" ] \
  || { echo "FAIL the database's cycles differ after $kills kills (seed $seed)"; fail=1; }
q="SELECT cycle, sample, time_s, plate_stress_kpa FROM hysteresis ORDER BY cycle, sample"
[ "$(sqlite3 full/results.sqlite "$q")" = "$(sqlite3 killed/results.sqlite "$q")" ] \
  || { echo "FAIL the database's hysteresis differs after $kills kills (seed $seed)"; fail=1; }
[ "$(sqlite3 killed/results.sqlite "SELECT status FROM runs")" = finished ] || { echo "FAIL run not finished"; fail=1; }
[ "$kills" -ge 3 ] || { echo "FAIL only $kills of 8 runs were still alive to be killed: the test did not test"; fail=1; }
[ $fail -eq 0 ] && echo "PASS $kills SIGKILLs at random points, resumed: CSVs and database equal the uninterrupted run's"
exit $fail
