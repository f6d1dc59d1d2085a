#!/usr/bin/env bash
# tracksettle-offline fem on the command line: a small oedometer case runs and writes its files
# (settlement p H / M in load_displacement.csv); bad cases exit 2 naming the key.
set -uo pipefail
exe=$1; dir=$2
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir"
fail() { echo "FAIL: $*"; exit 1; }
cat > oedo.toml <<'TOML'
[mesh]
width = 0.5
height = 1.0
nx = 2
ny = 10
[material]
model = "elastic"
[boundary]
left = "roller"
right = "roller"
bottom = "fixed"
[[load]]
type = "pressure"
x0 = 0.0
x1 = 0.5
value = 100e3
ramp_time = 0.05
[solver]
time = 0.4
gravity = [0.0, 0.0]
damping = 0.8
output_every = 100
TOML
"$exe" fem --case oedo.toml --out out --quiet > run.txt || fail "fem exit code $?"
for f in nodes.csv elements.csv load_displacement.csv run.json vtk/fem.pvd; do [ -s "out/$f" ] || fail "out/$f missing"; done
head -1 out/nodes.csv | grep -q "^id,x,y,ux,uy,vx,vy$" || fail "nodes.csv header"
head -1 out/elements.csv | grep -q "^id,sxx,syy,sxy,szz,plastic_strain$" || fail "elements.csv header"
# Settlement p H / M = 100e3 x 1 / 64.4e6 = 1.553 mm (E = 45 MPa, nu = 0.32), within 0.5 %.
s=$(tail -1 out/load_displacement.csv | cut -d, -f4)
awk -v s="$s" 'BEGIN { M = 45e6 * (1 - 0.32) / ((1 + 0.32) * (1 - 2 * 0.32)); e = 100e3 / M;
  exit !(s > 0.995 * e && s < 1.005 * e) }' || fail "oedometer settlement $s m, expected 100e3 / M"
echo "fem: oedometer settlement $s m"
# Checkpoint and resume: the run split in three (stopped twice, resumed) ends bit for bit where
# the uninterrupted run ends.
"$exe" fem --case oedo.toml --out split --quiet --stop-after 300 > /dev/null || fail "split run 1"
"$exe" fem --case oedo.toml --out split --quiet --resume --stop-after 400 > /dev/null || fail "split run 2"
"$exe" fem --case oedo.toml --out split --quiet --resume > /dev/null || fail "split run 3"
for f in nodes.csv elements.csv load_displacement.csv; do cmp -s out/$f split/$f || fail "resumed $f differs from the uninterrupted run"; done
grep -q '"resumed_from": 700' split/run.json || fail "run.json does not record the resume point"
sed 's/value = 100e3/value = 90e3/' oedo.toml > other.toml
"$exe" fem --case other.toml --out split --quiet --resume > out.txt 2> err.txt; rc=$?
[ $rc -eq 2 ] && grep -q "different input file" err.txt || fail "a checkpoint of another case was not refused (exit $rc)"
echo "fem: stopped twice and resumed, identical to the uninterrupted run; a foreign checkpoint is refused"
# Time functions from the shared library: a sin^2 pulse (the absorption checks' load) and a
# tabulated history from a CSV; the applied pressure column must be value x f(t) at every row.
sed 's/^ramp_time = 0.05$/time_function = "pulse"\npulse_duration = 0.1/' oedo.toml > pulse.toml
"$exe" fem --case pulse.toml --out pulse --quiet > /dev/null || fail "pulse case exit code $?"
awk -F, 'NR > 1 { t = $1; f = (t <= 0.1) ? sin(3.141592653589793 * t / 0.1)^2 : 0; d = $3 - 100e3 * f; if (d < 0) d = -d; if (d > 1e-6 * 100e3) bad++; n++ }
  END { exit !(n > 3 && bad == 0) }' pulse/load_displacement.csv || fail "pulse pressure is not 100e3 sin^2(pi t / 0.1)"
printf 't,f\n0,0\n0.1,1\n0.2,0.25\n' > hist.csv
sed 's/^ramp_time = 0.05$/time_function = "table"\nhistory_file = "hist.csv"/' oedo.toml > table.toml
"$exe" fem --case table.toml --out table --quiet > /dev/null || fail "table case exit code $?"
awk -F, 'NR > 1 { t = $1; f = (t <= 0.1) ? t / 0.1 : (t <= 0.2 ? 1 - 7.5 * (t - 0.1) : 0.25); d = $3 - 100e3 * f; if (d < 0) d = -d; if (d > 1e-6 * 100e3) bad++; n++ }
  END { exit !(n > 3 && bad == 0) }' table/load_displacement.csv || fail "table pressure is not 100e3 f(t) from hist.csv"
sed 's/^ramp_time = 0.05$/time_function = "table"\nhistory = [0.0, 1.0, 0.0, 2.0]/' oedo.toml > bad_table.toml
"$exe" fem --case bad_table.toml --out bt --quiet > /dev/null 2> err.txt; rc=$?
[ $rc -eq 2 ] && grep -q "load\[0\].history" err.txt && grep -q "increase" err.txt || fail "a table with falling times was not refused naming load[0].history (exit $rc)"
echo "fem: pulse and table load histories applied as value x f(t); a bad table refused"
# Monitors: the top-centre node (by its point) and the top element every 50 steps. The node's
# final uy is the oedometer settlement -p H / M (as above, 0.5 %), the element's syy is -p (the
# stress equals the applied pressure through the column, elastic, 0.5 %), and a run stopped twice
# writes the same monitor.csv.
cat oedo.toml > mon.toml
cat >> mon.toml <<'TOML'
[[monitor]]
name = "top"
points = [0.25, 1.0]
elements = [19]
every = 50
TOML
"$exe" fem --case mon.toml --out mon --quiet > /dev/null || fail "monitor case exit code $?"
[ "$(head -1 mon/monitor.csv)" = "step,time_s,monitor,kind,id,x,y,ux,uy,vx,vy,sxx,syy,sxy,szz,plastic_strain" ] || fail "monitor.csv header"
awk -F, 'BEGIN { M = 45e6 * (1 - 0.32) / ((1 + 0.32) * (1 - 2 * 0.32)); e = 100e3 / M }
  NR > 1 && $4 == "node" { uy = $9; n++ } NR > 1 && $4 == "element" { syy = $13; ne++ }
  END { exit !(n > 10 && ne == n && $5 + 0 == 19 && -uy > 0.995 * e && -uy < 1.005 * e && -syy > 0.995 * 100e3 && -syy < 1.005 * 100e3) }' mon/monitor.csv \
  || fail "monitor rows: top node settlement or element stress off the closed form"
"$exe" fem --case mon.toml --out mon_split --quiet --stop-after 333 > /dev/null || fail "monitor split 1"
"$exe" fem --case mon.toml --out mon_split --quiet --resume --stop-after 200 > /dev/null || fail "monitor split 2"
"$exe" fem --case mon.toml --out mon_split --quiet --resume > /dev/null || fail "monitor split 3"
cmp -s mon/monitor.csv mon_split/monitor.csv || fail "monitor.csv of the resumed run differs"
sed 's/^elements = \[19\]/elements = [20]/' mon.toml > bad_mon.toml
"$exe" fem --case bad_mon.toml --out bm --quiet > /dev/null 2> err.txt; rc=$?
[ $rc -eq 2 ] && grep -q "monitor\[0\].elements" err.txt || fail "an element outside the mesh was not refused (exit $rc)"
echo "fem: monitors follow the closed form, survive a split run, and refuse ids outside the mesh"
expect2() {
  local want=$1; shift
  "$@" > out.txt 2> err.txt; local rc=$?
  [ $rc -eq 2 ] || fail "exit $rc (expected 2) for: $*"
  grep -q -- "$want" err.txt || { cat err.txt; fail "message lacks \"$want\""; }
}
sed 's/^nu = .*//; s/^model = "elastic"/model = "elastic"\nnu = 0.7/' oedo.toml > bad_nu.toml
sed 's/^nx = 2/nx = 0/' oedo.toml > bad_nx.toml
sed 's/^left = "roller"/left = "sticky"/' oedo.toml > bad_bc.toml
sed 's/^x1 = 0.5/x1 = 0.9/' oedo.toml > bad_load.toml
sed 's/^damping = 0.8/dampnig = 0.8/' oedo.toml > typo.toml
expect2 "nu" "$exe" fem --case bad_nu.toml --out o2
expect2 "mesh.nx" "$exe" fem --case bad_nx.toml --out o2
expect2 "boundary.left" "$exe" fem --case bad_bc.toml --out o2
expect2 "x1" "$exe" fem --case bad_load.toml --out o2
expect2 "dampnig" "$exe" fem --case typo.toml --out o2
expect2 "missing.toml" "$exe" fem --case missing.toml --out o2
echo "fem: bad cases exit 2 naming the key"
