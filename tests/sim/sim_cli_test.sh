#!/usr/bin/env bash
# tracksettle-offline sim, reduced: a 400 mm box of 29 bonded grains (small_sample.toml) on a 50 mm Mohr-Coulomb
# subgrade, a few 15 Hz cycles. Checks: outputs present and consistent (CSV = database), the plate
# settles, bonds only ever break, a run stopped twice and resumed equals the uninterrupted one, a
# 30 kPa confinement settles less than 10 kPa in the first cycle (the trend of Sun et al. 2016 in
# calibration_data/),
# bad configs exit 2 naming the key, and the chain sim -> fit --db -> tracksettle-runtime works
# with no lab data.
set -uo pipefail
source "$(dirname "$0")/reduced_sample.sh"
exe=$1; runtime=$2; traffic=$3; dir=$4
reduced_sample "$exe" "$dir"
cp "$examples/reduced_track.toml" track.toml
"$exe" sim --config track.toml --out a --quiet > a.txt || fail "sim exit $?"
for f in cycles.csv hysteresis.csv energy.csv run.json results.sqlite settlement.svg settlement_log.svg breakage.svg hysteresis.svg \
    fem/fem.pvd dem/vtk/discs.pvd snapshots/forces_0000002.svg snapshots/fe_syy_0000008.svg snapshots/bonds_0000008.svg; do
  [ -s "a/$f" ] || fail "a/$f missing"
done
# The Fig. 4 picture is drawn at the peak load, over the FE zone's sigma_yy; the Fig. 5 map marks
# one point per bond broken since cycling began (run.json counts them).
# The stress it names is the plate's at that instant: near the 420 kPa peak (the servo lags the
# haversine by a few per cent), far above the 10 kPa trough a cycle's end would show.
ps=$(sed -n 's/.*plate stress \([0-9.]*\) kPa.*/\1/p' a/snapshots/forces_0000002.svg)
awk -v p="$ps" 'BEGIN { exit !(p > 0.85 * 420 && p < 1.1 * 420) }' || fail "forces picture at $ps kPa, not at the peak load"
grep -q "<polygon" a/snapshots/forces_0000002.svg || fail "forces picture without the FE zone"
[ -s a/snapshots/fe_syy_profile_0000002.csv ] && [ "$(sqlite3 a/results.sqlite "SELECT count(*) FROM snapshots WHERE cycle = 2 AND kind IN ('forces_svg', 'fe_syy_svg', 'fe_syy_profile_csv')")" = 3 ] \
  || fail "snapshot rows of cycle 2 (forces, FE map, FE profile)"
nb=$(sed -n 's/.*"bond_breaks": {"total": \([0-9]*\).*/\1/p' a/run.json)
[ -n "$nb" ] && [ "$(grep -c '<circle cx=[^>]*r="3.5"' a/snapshots/bonds_0000008.svg)" = "$nb" ] || fail "bonds map: not one mark per break ($nb)"
[ "$nb" = "$(tail -1 a/cycles.csv | cut -d, -f7)" ] || fail "run.json breaks $nb != cycles.csv's broken_bonds"
[ "$(wc -l < a/cycles.csv)" = 10 ] || fail "cycles.csv: expected a header and cycles 0..8"
# --dedicated changes how threads wait, never the results.
"$exe" sim --config track.toml --out dedicated --quiet --dedicated > /dev/null || fail "sim --dedicated exit $?"
cmp -s a/cycles.csv dedicated/cycles.csv || fail "sim --dedicated gives other cycles"
[ "$(grep -c '^1,' a/hysteresis.csv)" = 16 ] || fail "hysteresis.csv: expected 16 samples of cycle 1"
# The plate settles (cycle 8 below cycle 1), broken bonds never decrease, stress peaks reach 420 kPa
# within 5 % after the first cycle (the servo follows the haversine).
awk -F, 'NR > 2 { if ($7 < prev) bad = "broken bonds fell at cycle " $1; prev = $7 }
  NR == 3 { s1 = $3 } NR > 3 && ($11 < 399 || $11 > 441) { bad = "peak plate stress " $11 " kPa at cycle " $1 }
  END { if (!($3 > s1 && s1 > 0)) bad = bad " settlement " s1 " -> " $3; if (bad != "") { print bad; exit 1 } }' a/cycles.csv \
  || fail "cycles.csv trends"
# The coupled energy ledger (DEM + FE with the interface internal) closes to 1e-3 of the work put
# in since cycling began: with DEM mass scaling (x4.8 here; measured 5.6e-4, at cycle 1) once the
# kinetic energy that re-derived inertial masses add is booked (energy.csv dem_mass_change, 8.6e-4
# of the input by cycle 8); without mass scaling to 5e-4 (measured 2.5e-4). Before walls' work was
# booked by the trapezoidal rule these were 3.1-5.0e-3 and 4.5e-4.
awk -F, 'NR > 2 { r = $15; if (r < 0) r = -r; if (r > 1e-3 || $13 <= 0) { print "cycle " $1 ": residual " $15 ", input " $13; exit 1 } }' a/cycles.csv \
  || fail "the coupled energy ledger does not close to 1e-3 (mass-scaled)"
awk -F, 'NR == 1 { for (k = 1; k <= NF; ++k) if ($k == "dem_mass_change") c = k }
  NR > 2 && c && $c != 0 { seen = 1 } END { exit seen ? 0 : 1 }' a/energy.csv || fail "energy.csv: no mass-scaling term (dem_mass_change)"
# Nothing leaves the box in the reduced model: no disc lost, no energy booked as lost.
awk -F, 'NR == 1 { for (k = 1; k <= NF; ++k) if ($k == "dem_lost") c = k }
  NR > 1 && (!c || $c != 0) { bad = 1 } END { exit bad ? 1 : 0 }' a/energy.csv || fail "energy.csv: dem_lost missing or not 0"
grep -q '"lost_discs": \[\]' a/run.json || fail "run.json: lost_discs should be empty"
sed 's/^steps_per_cycle = 3000/steps_per_cycle = 20000\nmass_scaling = false/; s/^cycles = 8/cycles = 3/' track.toml > unscaled.toml
"$exe" sim --config unscaled.toml --out u --quiet > /dev/null || fail "unscaled sim exit $?"
awk -F, 'NR > 2 { r = $15; if (r < 0) r = -r; if (r > 5e-4 || $13 <= 0) { print "cycle " $1 ": residual " $15 ", input " $13; exit 1 } }' u/cycles.csv \
  || fail "the coupled energy ledger does not close to 5e-4 without mass scaling"
# The database holds the same cycles as the CSV, and the run row is finished with its config.
[ "$(sqlite3 a/results.sqlite "SELECT count(*) FROM cycles WHERE run_id = 'a'")" = 9 ] || fail "results.sqlite: 9 cycle rows"
[ "$(sqlite3 a/results.sqlite "SELECT status || ',' || cycles_done FROM runs WHERE run_id = 'a'")" = "finished,8" ] || fail "runs row"
sqlite3 a/results.sqlite "SELECT config_toml FROM runs" | grep -q "steps_per_cycle = 3000" || fail "runs.config_toml"
[ "$(sqlite3 a/results.sqlite "SELECT count(*) FROM stages WHERE run_id = 'a'")" = 2 ] || fail "stages rows"
[ "$(sqlite3 a/results.sqlite "SELECT count(*) FROM hysteresis WHERE run_id = 'a'")" = 32 ] || fail "hysteresis rows (2 cycles x 16)"
s8=$(sqlite3 a/results.sqlite "SELECT settlement_mm FROM cycles WHERE run_id = 'a' AND cycle = 8")
awk -F, -v s="$s8" 'END { d = $3 - s; if (d < 0) d = -d; exit !(d < 1e-9) }' a/cycles.csv || fail "database and CSV differ at cycle 8"
echo "sim: reduced model ran: $(tail -1 a.txt | cut -c1-120)"
# tools/tpsa_summary.sh (the numbers of docs/tpsa.md) on this run: the cycle-1 row, both loops,
# the FE profile; the loop area by the shoelace formula is positive and below the stress range x
# the strain range (a loop lies inside its bounding box).
summary=$(dirname "$0")/../../tools/tpsa_summary.sh
"$summary" a > summary.md || fail "tpsa_summary exit $?"
grep -q '^| 1 | ' summary.md && grep -q 'sigma_yy down the FE zone' summary.md || { cat summary.md; fail "summary tables missing"; }
awk -F'|' '/^\| [0-9]+ \| [0-9.]+ \| [0-9.]+ \| [0-9]+ \|$/ { n++ } END { exit !(n == 2) }' summary.md \
  || { cat summary.md; fail "hysteresis loops: expected 2"; }
# Against a known loop: a parallelogram (0, 0) (0.1 %, 100) (0.3 %, 100) (0.2 %, 0) kPa, traversed
# as a cycle: area = base 0.2 % x height 100 kPa = 0.2 kJ/m^3; strain range 0.3 %.
mkdir -p known && printf 'cycle,time_s,settlement_mm
0,0,0
1,1,1
' > known/cycles.csv
printf 'cycle,sample,time_s,plate_stress_kpa,axial_strain_pct
1,1,0,0,0
1,2,0,100,0.1
1,3,0,100,0.3
1,4,0,0,0.2
' > known/hysteresis.csv
"$summary" known > known.md || fail "tpsa_summary on a known loop: exit $?"
grep -q '^| 1 | 0.200 | 0.300 | 100 |$' known.md || { cat known.md; fail "loop area of a known parallelogram"; }
"$summary" > /dev/null 2>&1; [ $? -eq 2 ] || fail "tpsa_summary without a directory: not exit 2"
"$summary" --help > help.txt && grep -q "tpsa_summary.sh DIR" help.txt || fail "tpsa_summary --help"

# Stopped twice (SIGTERM-like stops via --stop-after) and resumed: the same files.
"$exe" sim --config track.toml --out b --quiet --checkpoint-every 1 --stop-after 3 > /dev/null || fail "split 1"
[ "$(sqlite3 b/results.sqlite "SELECT status FROM runs")" = stopped ] || fail "a stopped run is not marked stopped"
"$exe" sim --config track.toml --out b --quiet --checkpoint-every 1 --resume --stop-after 2 > /dev/null || fail "split 2"
"$exe" sim --config track.toml --out b --quiet --checkpoint-every 1 --resume > /dev/null || fail "split 3"
cmp -s a/cycles.csv b/cycles.csv || fail "resumed cycles.csv differs from the uninterrupted run"
cmp -s a/hysteresis.csv b/hysteresis.csv || fail "resumed hysteresis.csv differs"
q="SELECT cycle, settlement_mm, broken_bonds, axial_strain_pct FROM cycles ORDER BY cycle"
[ "$(sqlite3 a/results.sqlite "$q")" = "$(sqlite3 b/results.sqlite "$q")" ] || fail "resumed database cycles differ"
q="SELECT cycle, sample, time_s, plate_stress_kpa FROM hysteresis ORDER BY cycle, sample"
[ "$(sqlite3 a/results.sqlite "$q")" = "$(sqlite3 b/results.sqlite "$q")" ] || fail "resumed database hysteresis differs"
echo "sim: stopped twice and resumed, bit for bit the uninterrupted run (CSV and database)"

# 30 kPa confinement settles less than 10 kPa; both runs into one database for the chain.
sed 's/^cycles = 8/cycles = 8\nconfinement = 30e3/' track.toml > track30.toml
"$exe" sim --config track.toml --out c10 --db chain.sqlite --quiet > /dev/null || fail "sim 10 kPa"
"$exe" sim --config track30.toml --out c30 --db chain.sqlite --quiet > /dev/null || fail "sim 30 kPa"
# Compared over the first cycle: later cycles of this 29-grain sample are dominated by single
# collapse events (measured on seeds 3, 4, 5: after 8 cycles 30 kPa settled less in one seed and
# more in two; after the first cycle less in all three, by 7-13 %, and in a build without FMA too).
s10=$(sqlite3 chain.sqlite "SELECT settlement_mm FROM cycles WHERE run_id = 'c10' AND cycle = 1")
s30=$(sqlite3 chain.sqlite "SELECT settlement_mm FROM cycles WHERE run_id = 'c30' AND cycle = 1")
awk -v a="$s10" -v b="$s30" 'BEGIN { exit !(b < a) }' || fail "30 kPa settled $s30 mm in the first cycle, not less than 10 kPa's $s10 mm"
echo "sim: confinement 30 kPa settles $s30 mm < 10 kPa's $s10 mm in the first cycle"

# Bad configs exit 2 naming the key; nothing is written for them.
expect2() {
  local want=$1 file=$2
  "$exe" sim --config "$file" --out bad --quiet > /dev/null 2> err.txt; local rc=$?
  [ $rc -eq 2 ] || fail "exit $rc (expected 2) for $file"
  grep -q -- "$want" err.txt || { cat err.txt; fail "message lacks \"$want\""; }
}
sed 's/^cycles = 8/cycles = 8\nplate_width = 0.5/' track.toml > wide.toml
sed 's/^height = 0.1/height = 0.3/' track.toml > tall.toml
sed 's/^steps_per_cycle = 3000/steps_per_cycle = 200/' track.toml > coarse.toml
sed 's/^ny = 2/ny = 2\nsoil = 3/' track.toml > typo.toml
sed 's|^sample = .*|sample = "nothere/sample.toml"|' track.toml > nosample.toml
expect2 "load.plate_width" wide.toml
expect2 "ballast.height" tall.toml
expect2 "numerics.steps_per_cycle" coarse.toml
expect2 "soil" typo.toml
expect2 "no such file" nosample.toml
sed 's/^settle_max_steps = 30000/settle_max_steps = 30000\nlocal_damping = 1.5/' track.toml > damp.toml
expect2 "numerics.local_damping = 1.5" damp.toml
"$exe" sim --config track.toml --out a --quiet > /dev/null 2> err.txt; rc=$?
[ $rc -eq 2 ] && grep -q "already finished" err.txt || fail "rerunning a finished run into its database was not refused (exit $rc)"
sed 's/^cycles = 8/cycles = 8\nsides = "loose"/' track.toml > sides.toml
expect2 'load.sides' sides.toml
sed 's/^cycles = 8/cycles = 8\nfailure_strain = 5/' track.toml > fstrain.toml
expect2 'load.failure_strain' fstrain.toml
echo "sim: bad configs refused with exit 2 naming the key"

# A ballast that fails (here: an axial strain limit of 0.1 %) stops the run at that cycle with
# exit 5 and status "failed"; fit --db skips the run (it is a collapse, not a settlement law).
sed 's/^cycles = 8/cycles = 8\nfailure_strain = 0.001/' track.toml > failing.toml
"$exe" sim --config failing.toml --out f --db chain.sqlite --quiet > /dev/null 2> err.txt; rc=$?
[ $rc -eq 5 ] && grep -q "axial strain reached" err.txt || { cat err.txt; fail "a failing ballast: exit $rc (expected 5)"; }
[ "$(sqlite3 chain.sqlite "SELECT status FROM runs WHERE run_id = 'f'")" = failed ] || fail "the failed run is not marked failed"
nf=$(sqlite3 chain.sqlite "SELECT cycles_done FROM runs WHERE run_id = 'f'")
[ "$nf" -ge 1 ] && [ "$nf" -lt 8 ] && [ "$(($(wc -l < f/cycles.csv) - 2))" = "$nf" ] || fail "the failed run: $nf cycles done"
echo "sim: a failing ballast stops at cycle $nf with exit 5, stored as failed"
# Resumed, a failed run stays failed (exit 5 again, nothing rerun).
"$exe" sim --config failing.toml --out f --db chain.sqlite --quiet --resume > /dev/null 2> err.txt; rc=$?
[ $rc -eq 5 ] && [ "$(sqlite3 chain.sqlite "SELECT status FROM runs WHERE run_id = 'f'")" = failed ] \
  || { cat err.txt; fail "a resumed failed run: exit $rc, status $(sqlite3 chain.sqlite "SELECT status FROM runs WHERE run_id = 'f'")"; }
# Side walls that hold 10 kPa and must not move more than 1e-6 of the width: the spread stops it.
sed 's/^failure_spread = .*/failure_spread = 1e-6/' track.toml > spreading.toml
"$exe" sim --config spreading.toml --out sp --quiet > /dev/null 2> err.txt; rc=$?
[ $rc -eq 5 ] && grep -q "spread sideways" err.txt || { cat err.txt; fail "a spreading ballast: exit $rc (expected 5)"; }
# Held side walls: the box keeps its width through the cycles while the side stress rises above
# the 10 kPa that set it (the lateral stress follows the load).
sed 's/^cycles = 8/cycles = 2\nsides = "held"/' track.toml > held.toml
"$exe" sim --config held.toml --out h --quiet > /dev/null || fail "held sides: exit $?"
awk -F, 'NR == 2 { w = $16 } NR > 2 && $16 != w { print "box width " $16 " != " w; exit 1 }
  NR == 3 && !($17 > 12) { print "side stress " $17 " kPa in cycle 1"; exit 1 }' h/cycles.csv || fail "held sides"
sed 's/^cycles = 8/cycles = 2\nsides = "held"\nconfinement_speed = 0.01/' track.toml > heldspeed.toml
expect2 'load.confinement_speed' heldspeed.toml
# The force-driven plate (load.actuator = "force"): the haversine applied as a force on a plate
# of 100 kg/m, m a = F(t) - push. The discs' push on it then peaks near 420 kPa, above it by the
# plate's inertia (measured 444 kPa in cycle 1, 422-434 after), and falls towards 0 between
# pulses (2.7-7 kPa: the plate lifts its load off as it rebounds); the ledger still closes.
sed 's/^cycles = 8/cycles = 3\nactuator = "force"/' track.toml > force.toml
"$exe" sim --config force.toml --out fp --quiet > /dev/null || fail "force-driven plate: exit $?"
grep -q '"actuator": "force", "plate_mass_kg_per_m": 100' fp/run.json || fail "run.json: the actuator"
awk -F, 'NR > 3 && ($11 < 400 || $11 > 460) { print "peak push " $11 " kPa at cycle " $1; exit 1 }
  NR > 2 && $12 > 30 { print "trough push " $12 " kPa at cycle " $1; exit 1 }
  NR > 2 { r = $15; if (r < 0) r = -r; if (r > 1e-3) { print "ledger residual " $15 " at cycle " $1; exit 1 } }
  NR > 3 && $3 <= prev { print "no settlement at cycle " $1; exit 1 } { prev = $3 }' fp/cycles.csv || fail "force-driven plate"
sed 's/^cycles = 8/cycles = 3\nactuator = "hydraulic"/' track.toml > actuator.toml
expect2 'load.actuator' actuator.toml
sed 's/^cycles = 8/cycles = 3\nactuator = "force"\nplate_mass = 1e-6/' track.toml > light.toml
expect2 'load.plate_mass = 1e-06' light.toml
sed 's/^cycles = 8/cycles = 3\nplate_mass = -5/' track.toml > negmass.toml
expect2 'load.plate_mass' negmass.toml
sed 's/^settle_max_steps = 30000/settle_max_steps = 30000\ndt_safety = 1.5/' track.toml > safety.toml
expect2 'numerics.dt_safety' safety.toml
# A subgrade that flows (here: any element squeezed below 99.99 % of its area) stops it too.
sed 's/^cycles = 8/cycles = 8\nfailure_element_area = 0.9999/' track.toml > flowing.toml
"$exe" sim --config flowing.toml --out fl --quiet > /dev/null 2> err.txt; rc=$?
[ $rc -eq 5 ] && grep -q "the subgrade has flowed" err.txt || { cat err.txt; fail "a flowing subgrade: exit $rc (expected 5)"; }

# The chain: fit --db on the two model runs (no lab data), stored for the runtime, which then
# predicts from a replayed traffic log with that calibration.
"$exe" fit --db chain.sqlite --out fit --store rt.sqlite --bootstrap 0 --no-jackknife --allow-extrapolation --quiet > fit.txt \
  2> fit.err || { cat fit.txt fit.err; fail "fit --db exit $?"; }
grep -q "run f skipped: its status is failed" fit.err || fail "fit --db did not skip the failed run"
src=$(sqlite3 rt.sqlite "SELECT count(*) FROM calibration")
[ "$src" -ge 1 ] || fail "no calibration row stored"
cat > rt.toml <<EOC
database = "$PWD/rt.sqlite"
lcm_url = "udpm://239.255.76.67:7699?ttl=0"
EOC
"$runtime" --config rt.toml --init > /dev/null || fail "runtime --init"
sqlite3 rt.sqlite "INSERT INTO segments(segment_id, line, chainage_from_m, chainage_to_m, warning_mm, limit_mm) VALUES ('seg-0', 'L', 0, 100, 20, 30), ('seg-1', 'L', 100, 200, 20, 30);"
"$traffic" --url "file://$PWD/traffic.log?mode=w" --segments 2 --messages 40 --axles 4 --bins 2 > /dev/null 2>&1 || fail "traffic to a log file"
"$runtime" --config rt.toml --replay traffic.log --quiet > /dev/null 2>&1 || fail "runtime --replay"
n=$(sqlite3 rt.sqlite "SELECT count(*) FROM segment_state WHERE axles_total > 0 AND settlement_mm > 0")
[ "$n" = 2 ] || fail "the runtime predicted no settlement from the model's calibration ($n segments)"
echo "sim: chain sim -> fit --db -> tracksettle-runtime: 2 segments predicted from the model's calibration"
