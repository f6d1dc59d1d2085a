#!/usr/bin/env bash
# tracksettle-plan's command line: help, usage errors (exit 2, naming the argument, the database
# byte for byte untouched), a query while another process holds a write transaction, and
# `tamped` received by a running tracksettle-runtime over udpm loopback (that part exits 77,
# skipped, when multicast is unavailable, as tests/runtime/e2e_udpm.sh does).
set -uo pipefail
plan=$1; rt=$2; pub=$3; dir=$4
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir"
fail() { echo "FAIL: $*"; exit 1; }
port=$((7900 + RANDOM % 90))
url="udpm://239.255.76.67:$port?ttl=0"
cat > rt.toml <<EOC
database = "$dir/db.sqlite"
lcm_url = "$url"
[timing]
publish_interval_s = 0.2
commit_interval_s = 0.2
EOC
"$rt" --config rt.toml --init > /dev/null || fail "runtime --init"
sqlite3 db.sqlite "INSERT INTO calibration(calibration_id, created_utc, law, params_p10, params_p50, params_p90, load_exponent)
  VALUES(1, '2026-12-13T00:00:00Z', 'log', 'a=1.5 b=1.2', 'a=2 b=1.5', 'a=2.5 b=1.8', 4.0);" || fail "calibration"
for k in 0 1 2; do
  sqlite3 db.sqlite "INSERT INTO segments VALUES('seg-$k', 'L1', $((k * 200)), $((k * 200 + 200)), 20, 30);" || fail "segments"
done
sum() { md5sum db.sqlite | cut -d' ' -f1; }
before=$(sum)

# expect CODE PATTERN ARGS...: exit code and a stderr line matching PATTERN.
expect() {
  local code=$1 pattern=$2; shift 2
  "$plan" "$@" > out.txt 2> err.txt; local rc=$?
  [ $rc -eq "$code" ] || fail "$* -> exit $rc, expected $code ($(cat err.txt))"
  [ -z "$pattern" ] || grep -q -- "$pattern" err.txt || fail "$* -> stderr does not name $pattern: $(cat err.txt)"
  [ "$(sum)" = "$before" ] || fail "$* changed the database"
}
expect 0 "" --help
for s in due segment whatif schedule tamped; do expect 0 "" $s --help; done
grep -q "tamping plan" <("$plan" --help) || fail "--help lists no subcommands"
expect 2 "" --db db.sqlite
expect 2 "frobnicate" --db db.sqlite frobnicate
expect 2 "--bogus" --db db.sqlite due --bogus
expect 2 "--within" --db db.sqlite due --within 5x
expect 2 "--within" --db db.sqlite due --within -3d
expect 2 "--format" --db db.sqlite --format xml due
expect 2 "--limit-mm" --db db.sqlite due --limit-mm abc
expect 2 "--now" --db db.sqlite --now 2027-13-01 due
expect 2 "--crews" --db db.sqlite schedule --per-week 2
expect 2 "--crews" --db db.sqlite schedule --crews 0 --per-week 2
expect 2 "--horizon" --db db.sqlite schedule --crews 1 --per-week 2 --horizon 2
expect 2 "--axle-load" --db db.sqlite whatif --axle-load lots
expect 2 "--traffic-factor" --db db.sqlite whatif --traffic-factor 0
expect 2 "--kind" --db db.sqlite tamped seg-1 --kind polish
expect 2 "--time" --db db.sqlite tamped seg-1 --time yesterday
expect 2 "ID" --db db.sqlite tamped seg-9
expect 2 "seg-9" --db db.sqlite segment seg-9
expect 2 "--db" --db missing.sqlite due
[ -e missing.sqlite ] && fail "a query created missing.sqlite"
expect 2 "--db" due
sqlite3 foreign.sqlite "CREATE TABLE t(x);"
fsum=$(md5sum foreign.sqlite)
expect 2 "not a tracksettle runtime database" --db foreign.sqlite due
[ "$(md5sum foreign.sqlite)" = "$fsum" ] || fail "the foreign database changed"
echo "not sqlite" > text.sqlite
expect 2 "not a tracksettle runtime database" --db text.sqlite due
expect 2 "--config" --config nope.toml due
for f in table csv json; do expect 0 "" --db db.sqlite --format $f due --within 10y; done
expect 0 "" --db db.sqlite segment seg-1
expect 0 "" --db db.sqlite schedule --crews 1 --per-week 1
python3 -c 'import json,sys; json.load(open(sys.argv[1]))' out.txt 2> /dev/null || \
  { "$plan" --db db.sqlite --format json schedule --crews 1 --per-week 1 | python3 -m json.tool > /dev/null || fail "schedule json does not parse"; }
echo "usage errors: exit 2 naming the argument; the database unchanged byte for byte"

# A writer holds a write transaction for 3 s: the query still answers with the committed state.
sqlite3 db.sqlite "INSERT INTO segment_state VALUES('seg-0',1,100,0,1,2,3,0,0.01,1,1,1798761600000000,0,0,0,-1,0,0,0,1,1,1,0);"
{ echo "BEGIN IMMEDIATE; UPDATE segment_state SET settlement_mm = 25 WHERE segment_id = 'seg-0';"; sleep 3; echo "COMMIT;"; } \
  | sqlite3 db.sqlite & writer=$!
sleep 0.5
v=$(timeout 10 "$plan" --db db.sqlite --format csv segment seg-0 | grep '^settlement_mm,') || fail "query blocked or failed during a write transaction"
[ "$v" = "settlement_mm,2" ] || fail "reader saw '$v', expected the committed settlement_mm,2"
wait $writer || fail "the writer could not commit after the reader"
[ "$(sqlite3 db.sqlite "SELECT settlement_mm FROM segment_state WHERE segment_id='seg-0'")" = "25.0" ] || fail "writer's commit lost"
sqlite3 db.sqlite "DELETE FROM segment_state;"
echo "WAL: a query answers (committed state) while another process holds a write transaction, which then commits"

# tamped -> a running runtime resets the segment.
"$rt" --config rt.toml --quiet & daemon=$!
sleep 1.5
"$pub" --url "$url" --segments 3 --messages 30 --axles 50 --rate 300 2> /dev/null
sleep 1
n=$(sqlite3 db.sqlite "SELECT COALESCE(SUM(axles_total), 0) FROM segment_state;")
if [ "$n" = "0" ]; then kill -TERM $daemon; wait $daemon; echo "SKIP: nothing received over $url (multicast unavailable?)"; exit 77; fi
s1=$(sqlite3 db.sqlite "SELECT settlement_mm > 0 FROM segment_state WHERE segment_id='seg-1';")
[ "$s1" = "1" ] || fail "seg-1 did not settle before the tamping"
others=$(sqlite3 db.sqlite "SELECT segment_id, settlement_mm FROM segment_state WHERE segment_id != 'seg-1' ORDER BY 1;")
"$plan" --config rt.toml tamped seg-1 --time 2026-06-01T00:00:00Z > out.txt || fail "tamped: exit $?"
sleep 1
kill -TERM $daemon; wait $daemon || fail "runtime exit $?"
got=$(sqlite3 db.sqlite "SELECT settlement_p10_mm, settlement_mm, settlement_p90_mm, last_maintenance_utime FROM segment_state WHERE segment_id='seg-1';")
[ "$got" = "0.0|0.0|0.0|1780272000000000" ] || fail "seg-1 after tamped: $got"
[ "$(sqlite3 db.sqlite "SELECT segment_id, kind, utime FROM maintenance;")" = "seg-1|tamping|1780272000000000" ] || fail "maintenance row"
[ "$(sqlite3 db.sqlite "SELECT segment_id, settlement_mm FROM segment_state WHERE segment_id != 'seg-1' ORDER BY 1;")" = "$others" ] \
  || fail "tamped changed other segments"
echo "tamped: the running runtime reset seg-1 (and only seg-1) and recorded the tamping"
