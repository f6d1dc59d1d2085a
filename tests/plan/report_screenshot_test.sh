#!/usr/bin/env bash
# The line report and the calibrator's report.html opened in headless Chromium (Debian
# `chromium`, installed by tools/deps.sh): each must render (a non-blank screenshot, its charts'
# SVG present) with no console messages (errors, failed loads). A control page with a
# deliberate console error must be caught, so the check can fail. Exit 77 (skipped) without
# chromium.
set -uo pipefail
report=$1; offline=$2; fitdata=$3; rt=$4; dir=$5
here=$(cd "$(dirname "$0")" && pwd)
command -v chromium > /dev/null || { echo "SKIP: chromium not installed (tools/deps.sh installs it)"; exit 77; }
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir"
fail() { echo "FAIL: $*"; exit 1; }
# shoot PAGE PNG: screenshot with the console logged to PNG.log.
shoot() {
  timeout 120 chromium --headless --no-sandbox --disable-gpu --no-first-run --disable-background-networking \
    --enable-logging=stderr --v=0 --window-size=1300,1800 --user-data-dir="$dir/profile" \
    --screenshot="$2" "file://$1" > /dev/null 2> "$2.log" || fail "chromium failed on $1: $(tail -3 "$2.log")"
  [ -s "$2" ] || fail "no screenshot of $1"
}
console() { grep -E ":CONSOLE|Uncaught|Failed to load|ERR_FILE_NOT_FOUND|net::ERR" "$1.log"; }

echo '<html><body><p>control</p><script>console.error("deliberate");</script></body></html>' > control.html
shoot "$dir/control.html" control.png
console control.png > /dev/null || fail "the console check does not see a deliberate console error"

echo "database = \"$dir/db.sqlite\"" > rt.toml
"$rt" --config rt.toml --init > /dev/null || fail "runtime --init"
sqlite3 db.sqlite "INSERT INTO calibration(calibration_id, created_utc, law, params_p10, params_p50, params_p90, load_exponent, data)
  VALUES(1, '2026-12-13T00:00:00Z', 'log', 'a=0.9 b=0.45', 'a=1.2 b=0.6', 'a=1.6 b=0.8', 4.0, 'screenshot test');" || fail "calibration"
for k in $(seq 0 19); do
  s=$(awk -v k=$k 'BEGIN { printf "%.3f", 4 + 9 * (0.5 + 0.5 * sin(k * 0.7)) }')
  sqlite3 db.sqlite "INSERT INTO segments VALUES('seg-$k', 'Demo', $((k * 200)), $((k * 200 + 200)), 10, 15);
    INSERT INTO segment_state VALUES('seg-$k', 1, 100000, 0, 0.75 * $s, $s, 1.3 * $s, 0, 0.035, 1, 1, 1798761600000000, 0, 0, 0, -1, 0, 0, 0, 1, 1, 1, 0);" \
    || fail "segments"
done
"$report" --db db.sqlite --out line.html > /dev/null || fail "tracksettle-report exit $?"
[ "$(grep -o '<svg class="line-chart"' line.html | wc -l)" = 1 ] || fail "line.html: no line chart"
grep -q '<svg class="forecast"' line.html || fail "line.html: no forecast charts"
shoot "$dir/line.html" line.png
python3 "$here/png_check.py" line.png 64 0.05 || fail "line.png looks blank"
! console line.png || fail "line.html: console messages"
echo "line report: rendered, charts present, no console messages"

"$offline" fit --data "$fitdata" --out fit --bootstrap 10 --quiet > /dev/null || fail "tracksettle-offline fit exit $?"
grep -q '<svg\|src="fit.svg"' fit/report.html || fail "calibrator report: no chart"
shoot "$dir/fit/report.html" fit.png
python3 "$here/png_check.py" fit.png 64 0.05 || fail "fit.png looks blank"
! console fit.png || fail "calibrator report.html: console messages"
echo "calibrator report: rendered, chart present, no console messages"
