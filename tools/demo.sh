#!/usr/bin/env bash
# The main job end to end, on the embedded defaults (a SQLite file, LCM on loopback). The coupled
# DEM-FEM TPSA model is not built yet, so the chain runs from lab data: it says so below.
#   1. DEM: ballast-sized discs deposited into a box; a small bonded ballast sample compacted
#      lift by lift to 15.3 kN/m^3 (ParaView output).
#   2. Calibration: the settlement laws fitted to the Sun et al. (2016) cyclic triaxial curves,
#      stored in the runtime's SQLite database.
#   3. Runtime: tracksettle-runtime on udpm loopback, 20 track segments, synthetic wayside
#      counts from tracksettle-traffic, predictions tapped with tracksettle-listen.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/out/demo}
"$root/tools/deps.sh"
"$root/tools/build.sh" > /dev/null
b="${TRACKSETTLE_BUILD_DIR:-$root/build}"
exe=$b/offline/cli/tracksettle-offline
mkdir -p "$out"
echo "demo: the coupled TPSA model (DEM ballast on an FE subgrade) is not built yet; the"
echo "demo: calibration below uses lab curves, and the DEM part runs on its own."
echo
echo "== 1. DEM: deposition and a small bonded ballast sample"
"$exe" dem --scene "$root/offline/examples/deposition.toml" --out "$out/deposition" --quiet
"$exe" sample --config "$root/offline/examples/small_sample.toml" --out "$out/sample" --quiet
echo
echo "== 2. Calibration: laws fitted to Sun et al. (2016), stored for the runtime"
db=$out/runtime.sqlite
rm -f "$db" "$db-wal" "$db-shm"
"$exe" fit --data "$root/calibration_data/sun_indraratna_nimbalkar_2016_cyclic_triaxial.csv" \
  --out "$out/fit" --store "$db" --quiet | sed -n '1,7p;/^stored/p'
echo
echo "== 3. Runtime: 20 segments, synthetic traffic over LCM loopback"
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
  SELECT 'seg-' || i, 'Demo line', 100.0 * i, 100.0 * (i + 1), 20, 30 FROM k;"
"$b/runtime/tracksettle-runtime" --config "$out/runtime.toml" & rt=$!
"$b/tools/tracksettle-listen" --url "$url" --summary > "$out/listen.txt" & tap=$!
sleep 1
# 20 segments x 100 reports of 4 axles each, 10 minutes apart in message time.
"$b/tools/tracksettle-traffic" --url "$url" --segments 20 --messages 2000 --axles 4 --bins 3 --rate 2000
sleep 1.5
kill -INT $tap; wait $tap || true
kill -TERM $rt; wait $rt || true
got=$(sqlite3 "$db" "SELECT COALESCE(SUM(axles_total), 0) FROM segment_state;")
if [ "$got" = 0 ]; then
  echo "demo: the runtime received nothing over $url: multicast on loopback is unavailable here"
  echo "demo: (see runtime/README.md: route 239.0.0.0/8 via lo, or use --replay with a log)."
else
  echo "stored state (segment, axles, settlement P10/P50/P90 mm). The laws are fitted to triaxial"
  echo "strains at 10-60 kPa confinement times a 300 mm layer: they show the chain working, they"
  echo "over-predict track settlement and are not a track forecast."
  sqlite3 -column "$db" "SELECT segment_id, axles_total, printf('%.2f', settlement_p10_mm) AS p10,
    printf('%.2f', settlement_mm) AS p50, printf('%.2f', settlement_p90_mm) AS p90 FROM segment_state
    ORDER BY settlement_mm DESC LIMIT 5;"
  sed -n 's/^predictions=/predictions published and tapped: /p' "$out/listen.txt"
fi
echo
echo "demo: done. Outputs in $out:"
echo "  deposition/  discs.csv walls.csv energy.csv run.json, vtk/*.pvd (ParaView; glyph discs by 'radius')"
echo "  sample/      sample.toml (a scene), sample.json, layers.csv, psd.csv, grains.csv, vtk/*.pvd"
echo "  fit/         report.html (open in a browser) record.json summary.txt fit.svg conditions.svg fits.csv bands.csv"
echo "  runtime.sqlite (calibration, segments, segment_state), runtime.toml, listen.txt"
