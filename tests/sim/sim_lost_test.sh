#!/usr/bin/env bash
# The sim's lost-disc path: the reduced model with three crafted discs outside its box, thrown
# upward beside the side walls so that they fall past the FE base and are retired by the model's
# domain: a free disc (lost while settling, cycle 0) and a bonded pair (lost while cycling, with
# its intact bond). Checks against the documented rules (offline/sim/README.md, "Lost discs"):
# each loss warned once and listed in run.json with its cycle and intact bonds; cycles.csv's
# lost_discs counts them by cycle; the energy booked as lost (energy.csv dem_lost) is the sum of
# the listed energies; the coupled ledger still closes to 1e-3; the retired bond is not counted
# as a break (cycles.csv broken_bonds = run.json's breaks); and a run stopped before the pair's
# loss and resumed twice crosses it bit for bit.
set -uo pipefail
source "$(dirname "$0")/reduced_sample.sh"
exe=$1; dir=$2
reduced_sample "$exe" "$dir"
cp "$examples/reduced_track.toml" track.toml
# The box spans x = 0..0.4 m; the domain 0.5 box widths beyond it on each side and down to two
# of the largest radii below the FE base (tpsa_model.cpp). The discs start at mid-height outside
# the walls, moving up at 2 and 3 m/s (below the domain's top), and fall outside the FE zone.
# disc ID X VY [GRAIN]: a 10 mm, 0.5 kg disc at mid-height (y = 0.05 m).
disc() {
  printf '[[disc]]\nid = %s\nx = %s\ny = 0.05\nr = 0.01\nmaterial = "ballast"\nmass = 0.5\nvy = %s\n' "$1" "$2" "$3"
  [ -z "${4:-}" ] || printf 'grain = %s\n' "$4"
}
{ disc 1000 -0.1 2.0; disc 1001 0.5 3.0 999; disc 1002 0.52 3.0 999; } >> sample/sample.toml
cat >> sample/sample.toml <<'TOML'
[[bond]]
a = 1001
b = 1002
kn = 62500000000
ks = 62500000000
tensile_strength = 5780000
shear_strength = 5780000
radius_multiplier = 0.5
grain = 999
TOML
"$exe" sim --config track.toml --out a --quiet > /dev/null 2> a.err; rc=$?
[ $rc = 0 ] || { cat a.err; fail "sim exit $rc"; }
[ "$(sqlite3 a/results.sqlite "SELECT status FROM runs")" = finished ] || fail "run not finished"
[ "$(grep -c 'was retired' a.err)" = 3 ] || { cat a.err; fail "expected 3 warnings of a retired disc"; }
lost=$(grep -o '"lost_discs": \[.*\]' a/run.json)
entries() { echo "$lost" | grep -o '{"id": [0-9]*[^}]*}'; }
[ "$(entries | wc -l)" = 3 ] || fail "run.json lost_discs: $lost"
cyc() { entries | grep "\"id\": $1," | sed 's/.*"cycle": \([0-9]*\).*/\1/'; }
bonds() { entries | grep "\"id\": $1," | sed 's/.*"bonds": \([0-9]*\).*/\1/'; }
c0=$(cyc 1000); c1=$(cyc 1001); c2=$(cyc 1002)
[ -n "$c0" ] && [ -n "$c1" ] && [ -n "$c2" ] || fail "run.json lost_discs lacks one of 1000-1002: $lost"
# The free disc is lost while settling (cycle 0: the first part of the split run below holds it).
[ "$c0" = 0 ] || fail "the free disc was lost in cycle $c0, not while settling"
# The pair must be lost while cycling, after cycle 2 (so that the split run below crosses it); a change
# that moves it earlier makes this test weaker, and says so.
[ "$c1" -ge 3 ] && [ "$c2" -ge 3 ] || fail "the bonded pair was lost in cycles $c1/$c2, before cycle 3: the test no longer crosses the resume at cycle 2"
[ $(( $(bonds 1000) + $(bonds 1001) + $(bonds 1002) )) = 1 ] || fail "the pair's one intact bond is not listed with its discs: $lost"
# cycles.csv's lost_discs at cycle k = the discs listed with a cycle <= k.
awk -F, -v c0="$c0" -v c1="$c1" -v c2="$c2" 'NR == 1 { for (k = 1; k <= NF; ++k) if ($k == "lost_discs") c = k; next }
  { want = (c0 <= $1) + (c1 <= $1) + (c2 <= $1); if (!c || $c != want) { print "cycle " $1 ": lost_discs " $c ", expected " want; bad = 1 } }
  END { exit bad }' a/cycles.csv || fail "cycles.csv lost_discs"
# The energy booked as lost is the listed discs' kinetic and stored energy (run.json prints 10
# significant digits: 1e-8 relative).
sum=$(echo "$lost" | grep -o '"energy_j": [0-9.e+-]*' | awk '{ s += $2 } END { printf "%.12g", s }')
awk -F, -v s="$sum" 'NR == 1 { for (k = 1; k <= NF; ++k) if ($k == "dem_lost") c = k; next } { v = $c }
  END { d = v - s; if (d < 0) d = -d; if (!c || !(s > 0) || d > 1e-8 * s) { print "dem_lost " v ", listed " s; exit 1 } }' a/energy.csv \
  || fail "energy.csv dem_lost is not the listed discs' energy"
# The coupled ledger closes to 1e-3 of the input work with the losses booked (sim_cli_test.sh). It
# is kept from the start of cycling, so it checks the pair's loss; the free disc's, while settling,
# is checked by its energy in dem_lost above.
awk -F, 'NR > 2 { r = $15; if (r < 0) r = -r; if (r > 1e-3 || $13 <= 0) { print "cycle " $1 ": residual " $15 ", input " $13; exit 1 } }' a/cycles.csv \
  || fail "the coupled energy ledger does not close to 1e-3 with lost discs"
# The bond retired with the pair is not a break; broken bonds never fall.
nb=$(sed -n 's/.*"bond_breaks": {"total": \([0-9]*\).*/\1/p' a/run.json)
[ -n "$nb" ] && [ "$nb" = "$(tail -1 a/cycles.csv | cut -d, -f7)" ] || fail "run.json breaks $nb != cycles.csv's broken_bonds"
awk -F, 'NR > 2 { if ($7 < prev) { print "broken bonds fell at cycle " $1; exit 1 } prev = $7 }' a/cycles.csv || fail "broken bonds"
[ "$(sqlite3 a/results.sqlite "SELECT broken_bonds FROM cycles WHERE cycle = 8")" = "$nb" ] || fail "results.sqlite broken_bonds at cycle 8"
echo "sim: 3 discs lost (cycles $c0, $c1, $c2; one intact bond retired, not a break), counted, their energy booked, the ledger closed"
# Stopped twice before the pair's loss and resumed: the same files. --stop-after counts cycles'
# worth of steps, the settling's included: the first stop is within the first cycle after the
# settling (its steps from the stages table), the second a cycle later (before cycle 2 ends).
spc=$(sed -n 's/^steps_per_cycle = \([0-9]*\)/\1/p' track.toml)
settle=$(sqlite3 a/results.sqlite "SELECT steps FROM stages WHERE name = 'settle'")
[ -n "$spc" ] && [ -n "$settle" ] || fail "steps per cycle ($spc) or the settling's steps ($settle) not found"
"$exe" sim --config track.toml --out b --quiet --checkpoint-every 1 --stop-after $(( (settle + spc - 1) / spc )) > /dev/null 2> b1.err || fail "split 1"
[ "$(grep -c 'was retired' b1.err)" = 1 ] || { cat b1.err; fail "the first part should warn of the free disc only"; }
"$exe" sim --config track.toml --out b --quiet --checkpoint-every 1 --resume --stop-after 1 > /dev/null 2> b2.err || fail "split 2"
[ "$(grep -c 'was retired' b2.err)" = 0 ] || { cat b2.err; fail "the second part warned of a disc (a loss warned twice, or the pair lost early)"; }
"$exe" sim --config track.toml --out b --quiet --checkpoint-every 1 --resume > /dev/null 2> b.err || fail "split 3"
cmp -s a/cycles.csv b/cycles.csv || fail "resumed across the losses: cycles.csv differs"
cmp -s a/energy.csv b/energy.csv || fail "resumed across the losses: energy.csv differs"
[ "$(grep -o '"lost_discs": \[.*\]' b/run.json)" = "$lost" ] || fail "resumed: run.json lost_discs differ"
# Each loss is warned once: the free disc's in the first part, the pair's in the last.
[ "$(grep -c 'was retired' b.err)" = 2 ] || { cat b.err; fail "the last resumed part should warn of the pair's two discs"; }
echo "sim: stopped twice before the pair's loss and resumed: bit for bit the uninterrupted run"
