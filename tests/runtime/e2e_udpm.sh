#!/usr/bin/env bash
# End to end over udpm:// on loopback: the daemon in one process, the traffic publisher in
# another, lcm-logger recording; then (1) the stored state is checked against the published
# cumulative counts, (2) replaying the log into a fresh database gives the same state, and
# (3) crash test: a daemon killed with SIGKILL at random moments and restarted ends with the
# state of an uninterrupted daemon that listened to the same stream, (4) maintenance: a daemon
# killed a few milliseconds after a tamping or renewal keeps the event and the state it reset
# together (the event re-sent after the restart is a duplicate where it landed), (5) the same
# for settlement measurements: the posterior and the measurement log survive SIGKILLs a few
# milliseconds after a measurement.
# Exit 77 (skipped) when multicast is not available here.
set -uo pipefail
rt=$1; pub=$2; dir=$3
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir"
port=$((7700 + RANDOM % 200))
url="udpm://239.255.76.67:$port?ttl=0"
mkconf() {  # name [receiver]
  cat > "$1.toml" <<EOC
database = "$dir/$1.sqlite"
lcm_url = "$url"
receiver = "${2:-direct}"
audit_log = true
[timing]
publish_interval_s = 0.2
commit_interval_s = 0.2
EOC
  "$rt" --config "$1.toml" --init > /dev/null || exit 1
  sqlite3 "$1.sqlite" "INSERT INTO calibration(calibration_id, created_utc, law, params_p10, params_p50, params_p90, load_exponent)
    VALUES(1, '2026-12-13T00:00:00Z', 'log', 'a=1.5 b=1.2', 'a=2 b=1.5', 'a=2.5 b=1.8', 4.0);" || exit 1
  for k in $(seq 0 9); do sqlite3 "$1.sqlite" "INSERT INTO segments(segment_id, line, warning_mm, limit_mm) VALUES('seg-$k', 'L1', 20, 30);"; done
}
state() { sqlite3 "$1.sqlite" "SELECT segment_id, axles_total, printf('%.9e', settlement_mm), printf('%.9e', equivalent_cycles), printf('%.9e', breakage_cycles), last_maintenance_utime, last_maintenance_kind, measurements, printf('%.9e', measurement_info_a), printf('%.9e', measurement_info_b), printf('%.9e', theta_p50), last_measurement_utime FROM segment_state ORDER BY segment_id;"; }
fail() { echo "FAIL: $*"; exit 1; }
# Waits (up to 20 s; the sanitizer build is several times slower) until the committed state of
# database $1 satisfies the SQL condition $2; returns 1 if it never does.
wait_for() {
  for _ in $(seq 100); do
    [ "$(sqlite3 "$1.sqlite" "SELECT ($2) FROM (SELECT 1)" 2> /dev/null)" = "1" ] && return 0
    sleep 0.2
  done
  return 1
}
axles_are() { echo "(SELECT COALESCE(SUM(axles_total), 0) FROM segment_state) = $1"; }

mkconf live; mkconf live_lcm lcm; mkconf replay; mkconf ref; mkconf crash
echo "coalesce_us = 300" >> crash.toml  # [timing]: the killed daemon also coalesces its reads
# A larger socket buffer for the logger: it is the slowest reader of the stream (see the
# README's benchmark) and must not drop datagrams while the machine is busy.
lcm-logger --lcm-url="$url&recv_buf_size=8388608" -q "$dir/traffic.log" & logger=$!
"$rt" --config live.toml --quiet & live=$!
"$rt" --config live_lcm.toml --quiet & live_lcm=$!
sleep 1.5
"$pub" --url "$url" --segments 10 --messages 2000 --axles 4 --rate 4000 2> /dev/null
wait_for live "$(axles_are 8000)"; wait_for live_lcm "$(axles_are 8000)"
kill -TERM $live_lcm; wait $live_lcm; rc_lcm=$?
kill -TERM $live; wait $live; rc=$?
# lcm-logger writes what it received from a queue, flushed every 100 ms, and drops what is still
# queued when interrupted (once in ~10 runs here the last 8 messages of the stream were missing
# from the log): stop it only once its file has stopped growing.
prev=-1
for _ in $(seq 50); do
  size=$(stat -c %s "$dir/traffic.log" 2> /dev/null || echo 0)
  [ "$size" = "$prev" ] && break
  prev=$size; sleep 0.3
done
kill -INT $logger; wait $logger 2> /dev/null
[ $rc -eq 0 ] || fail "daemon exit code $rc after SIGTERM"
n=$(sqlite3 live.sqlite "SELECT COALESCE(SUM(axles_total), 0) FROM segment_state;")
if [ "$n" = "0" ]; then echo "SKIP: nothing received over $url (multicast unavailable?)"; exit 77; fi
# 2000 messages over 10 segments = 200 rounds of cumulative counts 4 x round: 800 axles each.
[ "$n" = "8000" ] || fail "live: $n axles stored, expected 8000 (lost or doubled counts)"
[ $rc_lcm -eq 0 ] || fail "daemon with LCM's receiver: exit code $rc_lcm after SIGTERM"
[ "$(state live)" = "$(state live_lcm)" ] || { diff <(state live) <(state live_lcm); fail "LCM's receiver and the direct one differ"; }
echo "live: 8000 axles over 10 segments stored; the direct udpm reader and LCM's receiver agree"

"$rt" --config replay.toml --replay "$dir/traffic.log" --quiet || fail "replay exit code $?"
[ "$(state live)" = "$(state replay)" ] || { diff <(state live) <(state replay); fail "replay differs from live"; }
echo "replay: identical to live"

# Crash test: the reference listens throughout; the other is killed and restarted.
"$rt" --config ref.toml --quiet & ref=$!
"$rt" --config crash.toml --quiet & crash=$!
sleep 1.5
"$pub" --url "$url" --segments 10 --messages 6000 --axles 3 --boot 5 --rate 2000 2> /dev/null & p=$!
kills=0
while kill -0 $p 2> /dev/null; do
  sleep 0.$((2 + RANDOM % 6))
  kill -0 $p 2> /dev/null || break
  kill -KILL $crash; wait $crash 2> /dev/null; kills=$((kills + 1))
  sleep 0.$((1 + RANDOM % 3))
  "$rt" --config crash.toml --quiet & crash=$!
done
# Re-send the last round (duplicates where it arrived) until both hold the final counts (the
# restarted daemon may still be starting).
for _ in $(seq 10); do
  sleep 1
  "$pub" --url "$url" --segments 10 --messages 10 --axles 3 --boot 5 --start-seq 600 2> /dev/null
  wait_for crash "$(axles_are 18000)" && wait_for ref "$(axles_are 18000)" && break
done
# Maintenance: round 600 + r - 1 was the last (committed by both), a tamping or renewal at its
# time goes out, the daemon is killed 0-40 ms later and restarted, the event is sent again
# until it is stored (a duplicate where it had landed), then round 600 + r (30 axles after it).
t0=1767225600000000
for r in 1 2 3 4 5 6; do
  kind=tamping; [ $((r % 3)) = 0 ] && kind=renewal
  u=$((t0 + 600000000 * (600 + r - 2)))
  seg="seg-$((r % 10))"
  n=$((18000 + 30 * (r - 1)))
  wait_for crash "$(axles_are $n)" && wait_for ref "$(axles_are $n)" || fail "round $((600 + r - 1)) not stored"
  "$pub" --url "$url" --maintenance "$seg:$kind" --start-utime $u 2> /dev/null
  sleep 0.0$((RANDOM % 5))
  kill -KILL $crash; wait $crash 2> /dev/null; kills=$((kills + 1))
  "$rt" --config crash.toml --quiet & crash=$!
  stored="(SELECT last_maintenance_utime FROM segment_state WHERE segment_id = '$seg') = $u"
  for _ in $(seq 10); do
    sleep 0.5
    "$pub" --url "$url" --maintenance "$seg:$kind" --start-utime $u 2> /dev/null
    wait_for crash "$stored" && break
  done
  wait_for ref "$stored" || fail "reference: $kind of $seg not stored"
  "$pub" --url "$url" --segments 10 --messages 10 --axles 3 --boot 5 --start-seq $((600 + r)) 2> /dev/null
done
wait_for crash "$(axles_are 18180)"; wait_for ref "$(axles_are 18180)"
# Measurements: one on each of four segments (at the last round's time plus r seconds, after
# their tamping), the daemon killed 0-40 ms later, re-sent until stored.
for r in 1 2 3 4; do
  u=$((t0 + 600000000 * 605 + 1000000 * r))
  seg="seg-$((r + 2))"
  "$pub" --url "$url" --measurement "$seg:$((8 + r)).25:1.5" --start-utime $u 2> /dev/null
  sleep 0.0$((RANDOM % 5))
  kill -KILL $crash; wait $crash 2> /dev/null; kills=$((kills + 1))
  "$rt" --config crash.toml --quiet & crash=$!
  stored="(SELECT last_measurement_utime FROM segment_state WHERE segment_id = '$seg') = $u"
  for _ in $(seq 10); do
    sleep 0.5
    "$pub" --url "$url" --measurement "$seg:$((8 + r)).25:1.5" --start-utime $u 2> /dev/null
    wait_for crash "$stored" && break
  done
  wait_for ref "$stored" || fail "reference: measurement of $seg not stored"
done
kill -TERM $ref $crash; wait $ref; wait $crash
[ "$(state ref)" = "$(state crash)" ] || { diff <(state ref) <(state crash); fail "state after $kills SIGKILLs differs from the uninterrupted run"; }
m=$(sqlite3 crash.sqlite "SELECT SUM(axles_total) FROM segment_state;")
[ "$m" = "18180" ] || fail "crash: $m axles, expected 18180"
maint() { sqlite3 "$1.sqlite" "SELECT segment_id, utime, kind FROM maintenance ORDER BY 1, 2, 3;"; }
[ "$(maint ref | wc -l)" = "6" ] || fail "reference: $(maint ref | wc -l) maintenance rows, expected 6"
[ "$(maint ref)" = "$(maint crash)" ] || { diff <(maint ref) <(maint crash); fail "maintenance log after the SIGKILLs differs from the uninterrupted run"; }
# The log and the state agree: each segment's newest logged event is its stored last one.
sqlite3 crash.sqlite "SELECT s.segment_id, s.last_maintenance_utime, COALESCE((SELECT MAX(utime) FROM maintenance m WHERE m.segment_id = s.segment_id), 0) FROM segment_state s;" \
  | awk -F'|' '$2 != $3 { bad = 1; print "maintenance log and state disagree: " $0 } END { exit bad }' || fail "a maintenance event without the state it reset"
[ $kills -gt 0 ] || fail "the crash test never killed the daemon"
meas() { sqlite3 "$1.sqlite" "SELECT segment_id, utime, source_id, kind, settlement_mm, sigma_mm, printf('%.9e', forecast_mm) FROM measurement ORDER BY 1, 2;"; }
[ "$(meas ref | wc -l)" = "4" ] || fail "reference: $(meas ref | wc -l) measurement rows, expected 4"
[ "$(meas ref)" = "$(meas crash)" ] || { diff <(meas ref) <(meas crash); fail "measurement log after the SIGKILLs differs from the uninterrupted run"; }
[ "$(sqlite3 crash.sqlite "SELECT COUNT(*) FROM segment_state WHERE measurements = 1 AND theta_p50 != 1")" = "4" ] \
  || fail "crash: the four measured segments do not all hold a posterior"
# The audit log is written in the same transactions as the state: per segment its increments
# add up to the stored axle count, however often the daemon was killed.
audit_sum() { sqlite3 "$1.sqlite" "SELECT s.segment_id, s.axles_total, COALESCE((SELECT SUM(axles) FROM audit a WHERE a.segment_id = s.segment_id), 0) FROM segment_state s ORDER BY 1;"; }
audit_sum crash | awk -F'|' '$2 != $3 { bad = 1; print "audit mismatch: " $0 } END { exit bad }' || fail "audit log and state disagree after the crashes"
# Live and replay log the same axles (the row counts may differ: lcm-logger can miss a message
# under load, and the next cumulative count then carries its axles).
[ "$(sqlite3 live.sqlite 'SELECT SUM(axles) FROM audit')" = "$(sqlite3 replay.sqlite 'SELECT SUM(axles) FROM audit')" ] || fail "audit: replay logs other axles than live"
echo "audit: per segment the logged increments add up to the stored axles after the crashes; replay logs the same axles as live"
echo "crash: $kills SIGKILLs (6 right after a tamping or renewal, 4 after a measurement), final state, maintenance and measurement logs identical to the uninterrupted daemon (18180 axles)"
