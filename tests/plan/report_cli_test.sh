#!/usr/bin/env bash
# tracksettle-report on the command line: --help, usage and database errors (exit 2, named, the
# database untouched), and the output's persistence: killed with SIGKILL at random moments while
# writing, the report file is either the previous complete one or the new complete one (it is
# written to FILE.tmp and renamed).
set -uo pipefail
report=$1; rt=$2; dir=$3
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir"
fail() { echo "FAIL: $*"; exit 1; }
echo "database = \"$dir/db.sqlite\"" > rt.toml
"$rt" --config rt.toml --init > /dev/null || fail "runtime --init"
python3 - "$dir/db.sqlite" <<'PY'
import sqlite3, sys
c = sqlite3.connect(sys.argv[1])
c.execute("INSERT INTO calibration(calibration_id, created_utc, law, params_p10, params_p50, params_p90, load_exponent) "
          "VALUES(1, '2026-12-13T00:00:00Z', 'log', 'a=0.9 b=0.45', 'a=1.2 b=0.6', 'a=1.6 b=0.8', 4.0)")
for k in range(20000):
    s = 3 + (k * 7919 % 1000) / 100.0
    c.execute("INSERT INTO segments VALUES(?, ?, ?, ?, 10, 15)", ("seg-%05d" % k, "L%d" % (k % 4), k // 4 * 200.0, k // 4 * 200.0 + 200))
    c.execute("INSERT INTO segment_state VALUES(?,1,1000,0,?,?,?,0,0.03,1,1,1798761600000000,0,0,0,-1,0,0,0,1,1,1,0)", ("seg-%05d" % k, 0.8 * s, s, 1.2 * s))
c.commit()
PY
sum=$(md5sum db.sqlite)
expect() {  # code pattern args...
  local code=$1 pattern=$2; shift 2
  "$report" "$@" > out.txt 2> err.txt; local rc=$?
  [ $rc -eq "$code" ] || fail "$* -> exit $rc, expected $code ($(cat err.txt))"
  [ -z "$pattern" ] || grep -q -- "$pattern" err.txt || fail "$* -> stderr lacks $pattern: $(cat err.txt)"
  [ "$(md5sum db.sqlite)" = "$sum" ] || fail "$* changed the database"
}
expect 0 "" --help
expect 2 "--out" --db db.sqlite
expect 2 "--bogus" --db db.sqlite --out r.html --bogus
expect 2 "--db" --db missing.sqlite --out r.html
expect 2 "--within" --db db.sqlite --out r.html --within 3q
expect 2 "--now" --db db.sqlite --out r.html --now tomorrow
expect 2 "--line" --db db.sqlite --out r.html --line nowhere
sqlite3 foreign.sqlite "CREATE TABLE t(x);"
expect 2 "not a tracksettle" --db foreign.sqlite --out r.html
[ -e r.html ] && fail "a failed run wrote r.html"
expect 1 "cannot write" --db db.sqlite --out /nonexistent/dir/r.html
echo "usage errors: exit 2 naming the argument, database unchanged"

t0=$(date +%s%N)
"$report" --db db.sqlite --out r.html > /dev/null || fail "report exit $?"
run_ms=$(( ($(date +%s%N) - t0) / 1000000 ))
tail -c 8 r.html | grep -q "</html>" || fail "report incomplete"
kills=0 midwrite=0
for i in $(seq 1 12); do
  "$report" --db db.sqlite --out r.html --now 2027-0$((1 + i % 9))-01 > /dev/null 2>&1 & p=$!
  sleep "$(awk -v ms=$run_ms -v r=$RANDOM 'BEGIN { printf "%.3f", ms * r / 32768 / 1000 }')"  # a moment inside a run
  kill -KILL $p 2> /dev/null && kills=$((kills + 1))
  wait $p 2> /dev/null
  [ -e r.html.tmp ] && midwrite=$((midwrite + 1)) && rm r.html.tmp
  tail -c 8 r.html | grep -q "</html>" || fail "after a SIGKILL r.html is not a complete report"
  grep -c "<!DOCTYPE html>" r.html | grep -qx 1 || fail "after a SIGKILL r.html holds two reports"
done
[ $kills -gt 0 ] || fail "never killed a running report"
echo "persistence: $kills SIGKILLs ($midwrite while the new file was being written; a run takes $run_ms ms), r.html always a complete report"
