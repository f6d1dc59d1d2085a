#!/usr/bin/env bash
# Runs `tracksettle-offline dem` on scene files and checks its CSV output against closed forms.
set -euo pipefail
exe=$1; scenes=$2; out=$3
rm -rf "$out"; mkdir -p "$out"
fail=0
check() {  # name, awk expression that prints "ok" or a message
  if [ "$2" = ok ]; then echo "PASS $1"; else echo "FAIL $1: $2"; fail=1; fi
}

"$exe" --help | grep -q "dem" || { echo "FAIL --help does not list dem"; fail=1; }

# Free fall: last row of discs.csv at t = 0.5 s.
"$exe" dem --scene "$scenes/free_fall.toml" --out "$out/ff" --quiet > /dev/null
r=$(awk -F, 'NR > 1 { t = $2; y = $5; vy = $7 } END {
  ye = 2.0 + 1.5 * t - 0.5 * 9.81 * t * t; ve = 1.5 - 9.81 * t
  if ((t - 0.5) < 1e-12 && (0.5 - t) < 1e-12 && (y - ye) < 1e-12 && (ye - y) < 1e-12 && (vy - ve) < 1e-12 && (ve - vy) < 1e-12) print "ok";
  else printf "t=%g y=%.15g expected %.15g vy=%g expected %g", t, y, ye, vy, ve }' "$out/ff/discs.csv")
check "free fall y(t) = y0 + v0 t - g t^2/2" "$r"
# The monitor: every 7 steps (dt = 1e-4), each row on the closed form.
r=$(awk -F, 'NR > 1 { n++; t = $2; ye = 2.0 + 1.5 * t - 0.5 * 9.81 * t * t; d = $7 - ye; if (d < 0) d = -d; if (d > 1e-12) bad++; if ($1 % 7 != 0) off++ }
  END { if (n == int(5000 / 7) + 1 && bad == 0 && off == 0) print "ok"; else printf "rows %d (expected %d), %d off the closed form, %d off the cadence", n, int(5000 / 7) + 1, bad, off }' "$out/ff/monitor.csv")
check "monitor.csv every 7 steps on y0 + v0 t - g t^2/2" "$r"
[ -f "$out/ff/vtk/discs.pvd" ] && check "ParaView series written" ok || check "ParaView series written" "no vtk/discs.pvd"

# Impact with dashpots: restitution from the final velocities.
"$exe" dem --scene "$scenes/impact.toml" --out "$out/imp" --quiet --no-vtk > /dev/null
r=$(awk -F, 'NR > 1 && $1 == 40000 { v[$3] = $6 } END {
  e = (v[2] - v[1]) / 1.0; z = 0.3; ee = exp(-3.141592653589793 * z / sqrt(1 - z * z))
  if ((e - ee) / ee < 5e-3 && (ee - e) / ee < 5e-3) print "ok"; else printf "e=%g expected %g", e, ee }' "$out/imp/discs.csv")
check "impact restitution exp(-pi z/sqrt(1-z^2))" "$r"

# Column: wall reactions equal the weight at the end; --no-vtk names no ParaView file.
"$exe" dem --scene "$scenes/column.toml" --out "$out/col" --quiet --no-vtk > "$out/col.txt"
grep -q "ParaView: open" "$out/col.txt" || [ -d "$out/col/vtk" ] && check "--no-vtk: no ParaView file named or written" "$(cat "$out/col.txt")" \
  || check "--no-vtk: no ParaView file named or written" ok
r=$(awk -F, 'NR > 1 { if ($1 != s) { s = $1; fy = 0 } fy += $5 } END {
  w = 2700 * 3.141592653589793 * (0.01^2 + 0.009^2 + 0.011^2) * 9.81
  if ((-fy - w) / w < 1e-3 && (w + fy) / w > -1e-3) print "ok"; else printf "wall fy=%g weight %g", -fy, w }' "$out/col/walls.csv")
check "column wall reactions = weight" "$r"
[ "$(wc -l < "$out/col/contacts.csv")" -ge 4 ] && check "contacts.csv written" ok || check "contacts.csv written" "too few rows"
r=$(awk -F, 'NR > 1 { b = $10; s = ($8 > s ? $8 : s) } END { if (b < 0) b = -b; if (b < 1e-2 * s) print "ok"; else printf "balance %g vs gravity work %g", b, s }' "$out/col/energy.csv")
check "energy.csv balance column" "$r"

# Bad input: exit code 2 and a message naming the key.
sed 's/^r = 0.01$/r = -0.01/' "$scenes/free_fall.toml" > "$out/bad.toml"
set +e
msg=$("$exe" dem --scene "$out/bad.toml" --out "$out/bad" 2>&1); rc=$?
set -e
[ $rc -eq 2 ] && echo "$msg" | grep -q 'disc\[0\].r = -0.01: radius must be > 0' \
  && check "bad input exits 2 naming disc[0].r" ok || check "bad input exits 2 naming disc[0].r" "rc=$rc msg=$msg"
set +e
"$exe" dem --scene "$out/missing.toml" --out "$out/bad" > /dev/null 2>&1; rc=$?
"$exe" dem --out "$out/bad" > /dev/null 2>&1; rc2=$?
"$exe" frobnicate > /dev/null 2>&1; rc3=$?
set -e
[ $rc -eq 2 ] && check "missing scene file exits 2" ok || check "missing scene file exits 2" "rc=$rc"
[ $rc2 -eq 2 ] && check "missing --scene exits 2" ok || check "missing --scene exits 2" "rc=$rc2"
[ $rc3 -eq 2 ] && check "unknown subcommand exits 2" ok || check "unknown subcommand exits 2" "rc=$rc3"

# Checkpoint and resume: bonds (breaking), a clump, a servo and walls; the run split in three
# (stopped twice, resumed) writes the same files, bit for bit, as the uninterrupted run.
"$exe" dem --scene "$scenes/resume.toml" --out "$out/rs_full" --quiet > /dev/null
"$exe" dem --scene "$scenes/resume.toml" --out "$out/rs_part" --quiet --stop-after 1700 > /dev/null
"$exe" dem --scene "$scenes/resume.toml" --out "$out/rs_part" --quiet --resume --stop-after 2300 > /dev/null
"$exe" dem --scene "$scenes/resume.toml" --out "$out/rs_part" --quiet --resume > /dev/null
r=ok
for f in discs.csv walls.csv energy.csv bonds.csv bond_breaks.csv servo.csv clumps.csv monitor.csv contacts.csv vtk/discs.pvd; do
  cmp -s "$out/rs_full/$f" "$out/rs_part/$f" || r="$f differs after stop and resume"
done
nb=$(($(wc -l < "$out/rs_full/bond_breaks.csv") - 1))
[ "$nb" -gt 0 ] || r="no bond broke: the test does not cover breakage"
check "checkpoint/resume: split run bitwise equal to the uninterrupted one ($nb bond breaks)" "$r"
set +e
"$exe" dem --scene "$scenes/free_fall.toml" --out "$out/rs_part" --quiet --resume > /dev/null 2> "$out/rs_err.txt"; rc=$?
set -e
[ $rc -eq 2 ] && grep -q "different input file" "$out/rs_err.txt" && r=ok || r="a checkpoint of another scene was not refused (exit $rc)"
check "checkpoint of another scene refused, exit 2" "$r"
# The checkpoint guards every input: a history CSV the scene reads is part of the fingerprint.
cp "$scenes/free_fall.toml" "$out/hist_scene.toml"
printf '\n[[load]]\ndisc = 1\nfy = 1.0\nhistory = { type = "table", file = "push.csv" }\n' >> "$out/hist_scene.toml"
printf 't,f\n0,0\n0.5,1\n' > "$out/push.csv"
"$exe" dem --scene "$out/hist_scene.toml" --out "$out/hist" --quiet --stop-after 1000 > /dev/null
printf 't,f\n0,0\n0.5,2\n' > "$out/push.csv"
set +e
"$exe" dem --scene "$out/hist_scene.toml" --out "$out/hist" --quiet --resume > /dev/null 2> "$out/hist_err.txt"; rc=$?
set -e
[ $rc -eq 2 ] && grep -q "different input file" "$out/hist_err.txt" && r=ok || r="a changed history file was not refused (exit $rc)"
check "checkpoint refused after a history file it read changed, exit 2" "$r"

# clumps.csv: the clump's computed mass; resume.toml's clump is two touching discs (r = 12 and
# 8 mm at 20 mm): the union is both discs, rho pi (r1^2 + r2^2), to the quadtree's 1e-3.
r=$(awk -F, 'NR == 2 { m = $5; e = 2700 * 3.141592653589793 * (0.012^2 + 0.008^2); d = (m - e) / e; if (d < 1e-3 && d > -1e-3) print "ok"; else printf "mass %g expected %g", m, e }' "$out/rs_full/clumps.csv")
check "clumps.csv: union mass rho pi (r1^2 + r2^2)" "$r"
grep -q '"clumps": \[{"id"' "$out/rs_full/run.json" && check "run.json lists the clumps" ok || check "run.json lists the clumps" "no clumps entry"

exit $fail
