#!/usr/bin/env bash
# tracksettle-traffic's timetable and replay modes end to end through the runtime, without
# multicast (LCM's file:// provider writes the log the runtime's --replay reads): two years of
# heavy haul with counter restarts are stored by the runtime as exactly the axles the recorded
# timetable CSV lists (restarts lose and double nothing); replaying that CSV gives the same
# state; the same seed gives the same traffic; usage errors exit 2 naming the input.
set -uo pipefail
pub=$1; rt=$2; dir=$3
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir"
fail() { echo "FAIL: $*"; exit 1; }
expect2() {  # pattern args...
  local pattern=$1; shift
  "$pub" "$@" > out.txt 2> err.txt; local rc=$?
  [ $rc -eq 2 ] || fail "$* -> exit $rc, expected 2"
  grep -q -- "$pattern" err.txt || fail "$* -> stderr lacks $pattern: $(cat err.txt)"
}
"$pub" --help > out.txt || fail "--help exit $?"
grep -q timetable out.txt || fail "--help does not mention the timetable mode"
expect2 "--duration" --heavy-haul --duration 2x --url "file://$dir/x.log?mode=w"
expect2 "--speedup" --heavy-haul --speedup -1 --url "file://$dir/x.log?mode=w"
expect2 "exclude each other" --heavy-haul --replay-csv none.csv
printf '[[train]]\naxle_t = 30\nwagons = 4\n' > bad.toml
expect2 "train\[0\].wagons: unknown key" --timetable bad.toml --url "file://$dir/x.log?mode=w"
expect2 "missing.csv: cannot open" --replay-csv missing.csv --url "file://$dir/x.log?mode=w"

cat > line.toml <<'EOT'
seed = 42
segments = 6
segments_per_station = 2
restarts_per_year = 6
[[train]]
name = "loaded"
axle_t = 30
axles = 208
per_day = 12
speed_kmh = 60
[[train]]
name = "empty"
axle_t = 5
axles = 208
per_day = 12
speed_kmh = 80
EOT
start=1798761600000000
"$pub" --timetable line.toml --duration 2y --speedup 0 --start-utime $start --url "file://$dir/live.log?mode=w" \
  --record rec.csv 2> /dev/null || fail "timetable exit $?"
"$pub" --timetable line.toml --duration 2y --speedup 0 --start-utime $start --url "file://$dir/again.log?mode=w" \
  --record again.csv 2> /dev/null || fail "timetable (again) exit $?"
cmp -s rec.csv again.csv || fail "the same seed gave different traffic"
"$pub" --replay-csv rec.csv --speedup 0 --url "file://$dir/replayed.log?mode=w" 2> /dev/null || fail "replay-csv exit $?"
mkdb() {
  cat > $1.toml <<EOC
database = "$dir/$1.sqlite"
[model]
max_axles_per_message = 1000000
EOC
  "$rt" --config $1.toml --init > /dev/null || fail "init $1"
  sqlite3 $1.sqlite "INSERT INTO calibration(calibration_id, created_utc, law, params_p10, params_p50, params_p90, load_exponent)
    VALUES(1, '2026-12-13T00:00:00Z', 'log', 'a=0.9 b=0.45', 'a=1.2 b=0.6', 'a=1.6 b=0.8', 4.0);"
  for k in $(seq 0 5); do sqlite3 $1.sqlite "INSERT INTO segments VALUES('seg-$k', 'L', $((k * 200)), $((k * 200 + 200)), 10, 15);"; done
}
mkdb live; mkdb replayed
"$rt" --config live.toml --replay live.log --quiet || fail "runtime replay of the timetable: exit $?"
"$rt" --config replayed.toml --replay replayed.log --quiet || fail "runtime replay of the CSV replay: exit $?"
want=$(awk -F, 'NR > 1 { a[$3] += $4 + $5 } END { for (s in a) print s "|" a[s] }' rec.csv | sort)
got=$(sqlite3 live.sqlite "SELECT segment_id, axles_total FROM segment_state ORDER BY 1")
[ "$got" = "$want" ] || { echo "want: $want"; echo "got: $got"; fail "runtime's axles differ from the recorded timetable"; }
restarts=$(sqlite3 live.sqlite "SELECT COUNT(*) FROM source_cursor WHERE boot_id > 1")
[ "$restarts" -gt 0 ] || fail "no counter restart reached the runtime"
st() { sqlite3 $1.sqlite "SELECT segment_id, axles_total, printf('%.9e', settlement_mm) FROM segment_state ORDER BY 1"; }
# The CSV replay has no boots (one counter from its start), the same axles and settlement.
[ "$(st live)" = "$(st replayed)" ] || { diff <(st live) <(st replayed); fail "CSV replay differs from the timetable"; }
echo "timetable: 2 years, $restarts restarted cursors; runtime stored exactly the recorded axles; CSV replay identical; same seed, same traffic"
