#!/usr/bin/env bash
# tracksettle-offline fit on the command line: a fit of the Sun et al. (2016) curves writes its
# outputs and a calibration the runtime reads; bad data and bad options exit 2 with a message
# naming the input, and nothing already stored is lost.
set -uo pipefail
exe=$1; data=$2; dir=$3
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir"
fail() { echo "FAIL: $*"; exit 1; }
# The default reference (q = 420 kPa at s3' = 10 kPa, q/s3' = 42) lies outside the data (q/s3'
# up to 23): the store is refused with the data's range named, exit 2, and no database made.
"$exe" fit --data "$data" --out out0 --store rt.sqlite --bootstrap 0 --no-jackknife --quiet > out.txt 2> err.txt; rc=$?
[ $rc -eq 2 ] || fail "extrapolated store: exit $rc (expected 2)"
grep -q "230-370 kPa" err.txt && grep -q "3.833-23" err.txt && grep -q -- "--allow-extrapolation" err.txt \
  || { cat err.txt; fail "refusal does not name the data's range"; }
[ ! -e rt.sqlite ] || fail "a refused store created the database"
grep -q "WARNING: the reference extrapolates" out0/summary.txt || fail "summary does not warn of the extrapolation"
grep -q '"reference_inside_data": false' out0/record.json || fail "record does not say the reference is outside"
echo "extrapolated reference: store refused, range named"
# Inside the data (a tested corner, 230 kPa at 10 kPa, 15 Hz) it is stored.
"$exe" fit --data "$data" --out out --store rt.sqlite --bootstrap 40 --ref-deviator-kpa 230 --quiet > fit.txt || fail "fit exit code $?"
for f in record.json summary.txt report.html fits.csv per_condition.csv bands.csv data.csv fit.svg conditions.svg regimes.csv; do
  [ -s "out/$f" ] || fail "out/$f missing"
done
grep -q "<- chosen" fit.txt || fail "no chosen law in the summary"
grep -q 'class="chosen"' out/report.html && grep -q 'src="fit.svg"' out/report.html || fail "report.html lacks the ranking or the plot"
[ "$(sqlite3 rt.sqlite 'SELECT COUNT(*) FROM calibration')" = 1 ] || fail "calibration not stored"
law=$(sqlite3 rt.sqlite 'SELECT law FROM calibration')
grep -q "\"law\": \"$law\"" out/record.json || fail "stored law $law is not the record's"
echo "fit: stored $law"
grep -q "collapse boundary: s3' = 10 kPa, q = 230 kPa (q/s3' = 23): critical frequency between 20 and 40 Hz" fit.txt \
  || fail "collapse boundary not reported"
[ "$(grep -c ',collapse,' out/regimes.csv)" = 3 ] || fail "expected 3 collapsed tests in regimes.csv"
# The extrapolated reference stored on purpose: recorded in the row.
"$exe" fit --data "$data" --out out1 --store rt.sqlite --bootstrap 0 --no-jackknife --allow-extrapolation --quiet > /dev/null \
  || fail "--allow-extrapolation exit $?"
sqlite3 rt.sqlite "SELECT record_json FROM calibration ORDER BY calibration_id DESC LIMIT 1" > row.json  # no pipe: grep -q and pipefail
grep -q '"stored_despite_extrapolation": true' row.json || fail "the extrapolated row does not record it"
sqlite3 rt.sqlite "DELETE FROM calibration WHERE calibration_id > 1"

expect2() {  # message-fragment, then the command
  local want=$1; shift
  "$@" > out.txt 2> err.txt; local rc=$?
  [ $rc -eq 2 ] || fail "exit $rc (expected 2) for: $*"
  grep -q -- "$want" err.txt || { cat err.txt; fail "message lacks \"$want\" for: $*"; }
}
hdr=source,confining_kPa,cyclic_deviator_max_kPa,frequency_Hz,vci_pct,quantity,cycles,value_fraction
row() { echo "x,10,230,10,,axial_strain,$1,$2"; }
{ echo $hdr; row 1 0.01; row 10 nan; row 100 0.03; row 1000 0.04; row 10000 0.05; } > nan.csv
{ echo $hdr; row 0 0.01; row 10 0.02; row 100 0.03; row 1000 0.04; row 10000 0.05; } > zero.csv
{ echo $hdr; row 1 0.01; row 10 0.02; row 100 0.03; } > few.csv
{ echo $hdr; row 1 0.01; row 10 0.04; row 100 0.02; row 1000 0.045; row 10000 0.05; } > bump.csv
{ echo $hdr; row 1 0.01; echo "x,10,230"; } > short.csv
expect2 "nan.csv:3" "$exe" fit --data nan.csv --out o2 --store rt.sqlite
expect2 "must be > 0" "$exe" fit --data zero.csv --out o2 --store rt.sqlite
expect2 "fewer than parameters" "$exe" fit --data few.csv --out o2 --store rt.sqlite
expect2 "not monotone" "$exe" fit --data bump.csv --out o2 --store rt.sqlite
expect2 "short.csv:3" "$exe" fit --data short.csv --out o2 --store rt.sqlite
expect2 "--law" "$exe" fit --data "$data" --law cubic --out o2 --store rt.sqlite
expect2 "--global" "$exe" fit --data "$data" --global simplex --out o2
expect2 "no input" "$exe" fit --out o2
expect2 "--thickness-mm: must be > 0" "$exe" fit --data "$data" --thickness-mm -3 --out o2
expect2 "--load-exponent" "$exe" fit --data "$data" --load-exponent 9 --out o2
expect2 "missing.csv" "$exe" fit --data missing.csv --out o2
{ echo $hdr; for f in 5 20; do for n in 1 10 100 1000 10000; do echo "x,10,230,$f,30,axial_strain,$n,0.0$((${#n}+1))"; done; done; } > fouled.csv
expect2 "no VCI factor" "$exe" fit --data fouled.csv --out o2 --store rt.sqlite
expect2 "--factors" "$exe" fit --data "$data" --factors cubic --out o2
[ "$(sqlite3 rt.sqlite 'SELECT COUNT(*) FROM calibration')" = 1 ] || fail "a failed fit changed the stored calibrations"
echo "bad input: exit 2 with the input named, stored calibration kept"
