#!/usr/bin/env bash
# `tracksettle-offline sample` on the stage runner: a preparation stopped twice (--stop-after) and
# resumed ends with every file bit for bit equal to the uninterrupted run's (sample.json but for
# its timing field); and the command-line contract (--help, unknown option, a bad config key,
# the "not prepared" exit code 4 and --keep).
set -euo pipefail
exe=$1; dir=$2; out=$3
rm -rf "$out"; mkdir -p "$out"
fail=0
cfg="$dir/sample_small.toml"
run() { OMP_NUM_THREADS=1 "$exe" sample --config "$cfg" --quiet --no-vtk --keep "$@" > /dev/null; }
# Bonded, then clumped grains (a clump's mass and inertia are derived at each reconfigure: the
# resume must rebuild the world as it was then).
sed 's/^seed = 3$/seed = 3\nkind = "clumped"/' "$dir/sample_small.toml" > "$out/clumped.toml"
for kind in bonded clumped; do
  cfg="$dir/sample_small.toml"; [ $kind = clumped ] && cfg="$out/clumped.toml"
  o="$out/$kind"
  run --out "$o/full"
  steps=$(awk -F': ' '/"steps"/ { gsub(",", "", $2); print $2 }' "$o/full/sample.json")
  [ "$steps" -gt 1000 ] || { echo "FAIL $kind: the full run took only $steps steps"; exit 1; }
  # Two stops, one inside the first lift and one later, then the rest.
  first=$((steps / 3 + 7)); second=$((steps / 3))
  run --out "$o/split" --stop-after "$first" --checkpoint-every 997
  [ ! -f "$o/split/sample.toml" ] || { echo "FAIL $kind: a stopped run wrote its sample"; fail=1; }
  run --out "$o/split" --resume --stop-after "$second" --checkpoint-every 997
  run --out "$o/split" --resume --checkpoint-every 997
  for f in sample.toml layers.csv grains.csv psd.csv discs.csv contacts.csv sample.svg; do
    cmp -s "$o/full/$f" "$o/split/$f" || { echo "FAIL $kind: $f differs after two stops and resumes"; fail=1; }
  done
  grep -v wall_seconds "$o/full/sample.json" > "$o/a.json"; grep -v wall_seconds "$o/split/sample.json" > "$o/b.json"
  cmp -s "$o/a.json" "$o/b.json" || { echo "FAIL $kind: sample.json differs after two stops and resumes"; diff "$o/a.json" "$o/b.json" | head; fail=1; }
  [ $fail -eq 0 ] && echo "PASS $kind: stopped after $first and $((first + second)) of $steps steps, resumed: every file equals the uninterrupted run's"
done
cfg="$dir/sample_small.toml"

# A resume of another configuration is refused (exit 2), nothing lost.
sed 's/seed = 3/seed = 4/' "$cfg" > "$out/other.toml"
set +e
OMP_NUM_THREADS=1 "$exe" sample --config "$out/other.toml" --out "$out/bonded/split" --quiet --no-vtk --resume > /dev/null 2>&1
rc=$?
set -e
[ $rc -eq 2 ] && echo "PASS a resume with another configuration exits 2" || { echo "FAIL resume with another config: exit $rc"; fail=1; }

"$exe" sample --help | grep -q -- "--keep" && echo "PASS sample --help" || { echo "FAIL sample --help"; fail=1; }
set +e
"$exe" sample --out "$out/x" --no-such-flag > /dev/null 2>&1; rc=$?
printf '[sample]\nwidth = -1\n' > "$out/bad.toml"
msg=$("$exe" sample --config "$out/bad.toml" --out "$out/x" 2>&1); rc2=$?
# Not prepared: a unit weight the 2D packing cannot reach (real grain density 2650 kg/m^3).
printf '[sample]\nwidth = 0.3\nheight = 0.05\nseed = 3\ngrain_density = 2650.0\n' > "$out/dense.toml"
OMP_NUM_THREADS=1 "$exe" sample --config "$out/dense.toml" --out "$out/dense" --quiet --no-vtk > /dev/null 2> "$out/dense.err"; rc3=$?
OMP_NUM_THREADS=1 "$exe" sample --config "$out/dense.toml" --out "$out/dense_kept" --quiet --no-vtk --keep > /dev/null 2>&1; rc4=$?
set -e
[ $rc -eq 2 ] && echo "PASS unknown option exits 2" || { echo "FAIL unknown option: exit $rc"; fail=1; }
if [ $rc2 -eq 2 ] && echo "$msg" | grep -q "bad.toml: sample.width"; then echo "PASS bad key: exit 2 naming FILE: key"
else echo "FAIL bad key: exit $rc2: $msg"; fail=1; fi
if [ $rc3 -eq 4 ] && grep -q "NOT PREPARED: unit weight" "$out/dense.err" && [ -f "$out/dense/sample.toml" ] && grep -q '"prepared": false' "$out/dense/sample.json"; then
  echo "PASS a sample off its target unit weight: NOT PREPARED, exit 4, files written"
else echo "FAIL not prepared: exit $rc3: $(cat "$out/dense.err")"; fail=1; fi
[ $rc4 -eq 0 ] && echo "PASS --keep accepts it (exit 0)" || { echo "FAIL --keep: exit $rc4"; fail=1; }
exit $fail
