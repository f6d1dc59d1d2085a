#!/usr/bin/env bash
# The main job end to end, on the embedded defaults (a SQLite file, LCM on loopback):
#   1. the coupled DEM-FEM TPSA model, reduced (a small bonded sample on an FE subgrade), at two
#      cyclic stress levels, into one results database;
#   2. the settlement and breakage laws fitted to those runs (`fit --db`, no lab data), stored as
#      the runtime's calibration in var/tracksettle.sqlite with a demo line of 20 segments;
#   3. the runtime on udpm loopback, fed two years of heavy-haul traffic at an accelerated clock,
#      and a geometry car's settlement measurements of segments on mixed subgrade;
#   4. the planner's questions (`plan due`, `plan schedule`) and the line report (HTML);
#   5. the runtime stopped cleanly.
# Usage: tools/demo.sh [--quick] [OUT_DIR]   (default out/demo; safe to re-run: it starts afresh)
#   --quick  fewer cycles and six months of traffic, replayed from a log instead of multicast
#            (what `ctest -R demo` runs; set TRACKSETTLE_DEMO_NO_BUILD=1 to skip deps and build).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
quick=0
if [ "${1:-}" = "--quick" ]; then quick=1; shift; fi
case "${1:-}" in -h|--help) sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;; -*) echo "demo: unknown option $1" >&2; exit 2 ;; esac
out=${1:-$root/out/demo}
if [ -z "${TRACKSETTLE_DEMO_NO_BUILD:-}" ]; then
  "$root/tools/deps.sh"
  "$root/tools/build.sh" > /dev/null
fi
b="${TRACKSETTLE_BUILD_DIR:-$root/build}"
exe=$b/offline/cli/tracksettle-offline
rm -rf "$out"; mkdir -p "$out/var"
cycles=$([ $quick = 1 ] && echo 6 || echo 30)
duration=$([ $quick = 1 ] && echo 26w || echo 2y)

echo "== 1. Coupled DEM-FEM model (reduced): a bonded ballast sample on a Mohr-Coulomb subgrade"
"$exe" sample --config "$root/offline/examples/small_sample.toml" --out "$out/sample" --quiet --no-vtk | sed -n 1p
for level in 420 300; do
  # The reduced model (offline/examples/reduced_track.toml) at this stress level.
  sed -e "s/^stress_max = .*/stress_max = ${level}e3/" -e "s/^cycles = .*/cycles = $cycles/" \
      -e "s/^snapshots = .*/snapshots = [$cycles]/" -e "s/^hysteresis = .*/hysteresis = [1, $cycles]/" \
      -e "s/^sample = .*/sample = \"sample\/sample.toml\"\nrun_id = \"demo-${level}kpa\"/" \
      "$root/offline/examples/reduced_track.toml" > "$out/track_$level.toml"
  "$exe" sim --config "$out/track_$level.toml" --out "$out/sim_$level" --db "$out/results.sqlite" --quiet | sed 's/; results in.*//'
done
echo
echo "== 2. Calibration from the model's runs (fit --db; no lab data), stored for the runtime"
db=$out/var/tracksettle.sqlite
"$exe" fit --db "$out/results.sqlite" --out "$out/fit" --store "$db" --allow-extrapolation --bootstrap 200 --quiet \
  --law hyperbolic | sed -n "1p;/<- chosen/p;/^stored/p"
echo
echo "== 3. Runtime: a demo line of 20 segments, $duration of heavy-haul traffic"
port=$((7600 + RANDOM % 100))
url="udpm://239.255.76.67:$port?ttl=0"
cat > "$out/runtime.toml" <<EOC
database = "$db"
lcm_url = "$url"
[timing]
publish_interval_s = 0.5
commit_interval_s = 0.5
EOC
"$b/runtime/tracksettle-runtime" --config "$out/runtime.toml" --init > /dev/null
sqlite3 "$db" "WITH RECURSIVE k(i) AS (SELECT 0 UNION ALL SELECT i + 1 FROM k WHERE i + 1 < 20)
  INSERT INTO segments(segment_id, line, chainage_from_m, chainage_to_m, warning_mm, limit_mm)
  SELECT 'seg-' || i, 'Demo line', 200.0 * i, 200.0 * (i + 1), 20, 30 FROM k;"
start=$(( ($(date +%s) - 2 * 365 * 86400) * 1000000 ))
# Mixed subgrade quality: the line's segments are not alike, and the model does not know which is
# which. A track geometry car measures them (sigma 1.5 mm): seg-5..9 on soft subgrade settle 1.6x
# the forecast, seg-14..19 on a stiff one 0.7x, the rest as forecast. The runtime learns each
# segment's scale factor from its measurement (runtime/README.md, measured settlement).
measure() {
  local seg s f
  for seg in $(seq 0 19); do
    f=1.0; [ "$seg" -ge 5 ] && [ "$seg" -le 9 ] && f=1.6; [ "$seg" -ge 14 ] && f=0.7
    s=$(sqlite3 "$db" "SELECT printf('%.2f', settlement_mm * $f) FROM segment_state WHERE segment_id = 'seg-$seg'")
    [ -n "$s" ] || continue
    if [ "$1" = replay ]; then  # one LCM log per message, replayed at once (no multicast needed)
      "$b/tools/tracksettle-traffic" --url "file://$out/measurement.log?mode=w" --measurement "seg-$seg:$s" > /dev/null 2>&1
      "$b/runtime/tracksettle-runtime" --config "$out/runtime.toml" --replay "$out/measurement.log" --quiet
    else
      "$b/tools/tracksettle-traffic" --url "$1" --measurement "seg-$seg:$s" > /dev/null 2>&1
    fi
  done
  echo "demo: geometry car: 20 segments measured (seg-5..9 at 1.6x their forecast, seg-14..19 at 0.7x)"
}
if [ $quick = 1 ]; then
  # No multicast needed: the traffic goes to an LCM log that the runtime replays.
  "$b/tools/tracksettle-traffic" --heavy-haul --duration "$duration" --speedup 0 --start-utime "$start" \
    --url "file://$out/traffic.log?mode=w" > /dev/null
  "$b/runtime/tracksettle-runtime" --config "$out/runtime.toml" --replay "$out/traffic.log" --quiet
  measure replay
else
  "$b/runtime/tracksettle-runtime" --config "$out/runtime.toml" --quiet & rt=$!
  "$b/tools/tracksettle-listen" --url "$url" --summary > "$out/listen.txt" & tap=$!
  sleep 1
  echo "demo: publishing $duration of trains as fast as the runtime takes them (progress below)"
  "$b/tools/tracksettle-traffic" --heavy-haul --duration "$duration" --speedup 0 --start-utime "$start" --url "$url" \
    --rate 20000 2>&1 | tail -2
  sleep 1.5
  measure "$url"
  sleep 1
  kill -INT $tap; wait $tap || true
  kill -TERM $rt; wait $rt && echo "demo: runtime stopped cleanly (exit 0)"
fi
got=$(sqlite3 "$db" "SELECT COALESCE(SUM(axles_total), 0) FROM segment_state;")
if [ "$got" = 0 ]; then
  echo "demo: the runtime received nothing over $url: multicast on loopback is unavailable here"
  echo "demo: (see runtime/README.md: route 239.0.0.0/8 via lo), or run tools/demo.sh --quick (log replay)."
  exit 1
fi
echo "stored state: $(sqlite3 "$db" "SELECT count(*) || ' segments, ' || SUM(axles_total) || ' axles; settlement P50 ' ||
  printf('%.1f', MIN(settlement_mm)) || '-' || printf('%.1f', MAX(settlement_mm)) || ' mm (P10 ' || printf('%.1f', MIN(settlement_p10_mm)) ||
  ', P90 ' || printf('%.1f', MAX(settlement_p90_mm)) || ' mm); warning 20 mm, limit 30 mm' FROM segment_state")"
echo
echo "== 4. The planner's questions"
echo "-- plan due --within 2y"
"$b/tools/tracksettle-plan" --config "$out/runtime.toml" due --within 2y | sed -n 1,12p
echo "-- plan segment seg-7 (soft subgrade: its measurement beside the forecast)"
"$b/tools/tracksettle-plan" --config "$out/runtime.toml" segment seg-7 | sed -n 1,45p
echo "-- plan schedule --crews 1 --per-week 2"
"$b/tools/tracksettle-plan" --config "$out/runtime.toml" schedule --crews 1 --per-week 2 | sed -n 1,12p
"$b/tools/tracksettle-report" --config "$out/runtime.toml" --out "$out/report.html" > /dev/null
echo
# The sample's own figures (sample.json), not a description that can go stale.
grains=$(sed -n 's/^ *"grains": \([0-9]*\).*/\1/p' "$out/sample/sample.json")
width_mm=$(sed -n 's/^ *"width_m": \([0-9.e+-]*\).*/\1/p' "$out/sample/sample.json" | awk '{ printf "%.0f", 1000 * $1 }')
echo "demo: what these numbers are. The laws come from a reduced coupled model ($grains grains in a"
echo "demo: $width_mm x 100 mm box on a 50 mm subgrade, $cycles cycles): they show the chain sim -> fit --db ->"
echo "demo: runtime -> planner working end to end, in millimetres; they are not a field forecast."
echo
echo "demo: done. Outputs in $out:"
echo "  sample/        the prepared ballast sample (sample.toml, sample.json, layers.csv)"
echo "  sim_420/ sim_300/  cycles.csv hysteresis.csv run.json settlement*.svg breakage.svg fem/ dem/ (ParaView)"
echo "  results.sqlite the model's results database (tables runs, cycles, stages, hysteresis, snapshots)"
echo "  fit/           report.html (open in a browser) record.json summary.txt fit.svg"
echo "  var/tracksettle.sqlite  the runtime's database (calibration, segments, segment_state)"
echo "  report.html    the line report (open in a browser)"
