#!/usr/bin/env bash
# Authenticated messages end to end over udpm:// on loopback (runtime/README.md, "Authenticated
# messages"): a daemon with require_auth = true refuses to start on a key file others can read;
# then a genuine signed publisher and four spoofing publishers share the group: unsigned, the
# right key ids with wrong key bytes (bad tag), a key the daemon does not hold (unknown key),
# and a genuine key used for another source's counts (wrong source). Only the genuine counts
# are applied; every refused message is counted by reason. A signed and an unsigned tamping
# (tracksettle-plan tamped) and measurement (tracksettle-traffic) likewise.
# Usage: e2e_auth.sh RUNTIME TRAFFIC PLAN|- DIR. Exit 77 (skipped) without multicast.
set -uo pipefail
rt=$1; pub=$2; plan=$3; dir=$4
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir"
port=$((7500 + RANDOM % 200))
url="udpm://239.255.76.67:$port?ttl=0"
fail() { echo "FAIL: $*"; exit 1; }
hexkey() { od -An -tx1 -N32 /dev/urandom | tr -d ' \n'; }
keys() {  # file: 32 random bytes for src-0..src-9, planner, car-1 (or the ids given)
  { echo "[keys]"; for id in "${@:2}"; do echo "$id = \"$(hexkey)\""; done; } > "$1"; chmod 600 "$1"
}
ids=(src-0 src-1 src-2 src-3 src-4 src-5 src-6 src-7 src-8 src-9 planner car-1)
keys keys.toml "${ids[@]}"
keys wrong.toml "${ids[@]}"   # the same ids, other bytes: what a guesser has
keys mallory.toml mallory
cat > rt.toml <<EOC
database = "$dir/rt.sqlite"
lcm_url = "$url"
[timing]
publish_interval_s = 0.2
commit_interval_s = 0.2
[security]
require_auth = true
key_file = "$dir/keys.toml"
EOC
"$rt" --config rt.toml --init > /dev/null || fail "--init"
sqlite3 rt.sqlite "INSERT INTO calibration(calibration_id, created_utc, law, params_p10, params_p50, params_p90, load_exponent)
  VALUES(1, '2026-12-13T00:00:00Z', 'log', 'a=1.5 b=1.2', 'a=2 b=1.5', 'a=2.5 b=1.8', 1.0);"
for k in $(seq 0 9); do sqlite3 rt.sqlite "INSERT INTO segments(segment_id, line, warning_mm, limit_mm) VALUES('seg-$k', 'L1', 20, 30);"; done

# A key file the group can read: refused at start, saying so.
chmod 640 keys.toml
"$rt" --config rt.toml --quiet > start.txt 2>&1; rc=$?
[ $rc -eq 2 ] || fail "a mode-0640 key file: exit $rc, expected 2"
grep -q "mode 0640: a key file must be readable by its owner only (chmod 600" start.txt || { cat start.txt; fail "the refusal does not say why"; }
chmod 600 keys.toml

"$rt" --config rt.toml > run.txt 2>&1 & d=$!
sleep 1.5
t0=1767225600000000
# Genuine: 20 rounds of 10 segments, 4 axles a round: 800 axles.
"$pub" --url "$url" --segments 10 --messages 200 --axles 4 --rate 2000 --key-file keys.toml 2> /dev/null || fail "genuine publisher"
# Spoofers, each with a later boot (would count from zero and add 1000 axles a message).
"$pub" --url "$url" --segments 10 --messages 100 --axles 1000 --boot 99 --rate 2000 2> /dev/null
"$pub" --url "$url" --segments 10 --messages 100 --axles 1000 --boot 98 --rate 2000 --key-file wrong.toml 2> /dev/null
"$pub" --url "$url" --segments 10 --messages 100 --axles 1000 --boot 97 --rate 2000 --key-file mallory.toml --key-id mallory 2> /dev/null
"$pub" --url "$url" --segments 10 --messages 100 --axles 1000 --boot 96 --rate 2000 --key-file keys.toml --key-id planner 2> /dev/null
# Maintenance and measurements, signed and not (after the counts' last round, 20 x 600 s on).
u=$((t0 + 600000000 * 20))
"$pub" --url "$url" --measurement seg-5:3.5 --start-utime $u --key-file keys.toml --key-id car-1 2> /dev/null
"$pub" --url "$url" --measurement seg-6:30 --start-utime $u 2> /dev/null
unsigned=101
if [ "$plan" != "-" ]; then
  when=$(date -u -d @$((u / 1000000)) +%Y-%m-%dT%H:%M:%SZ)
  "$plan" tamped seg-3 --time "$when" --url "$url" --key-file keys.toml --key-id planner > /dev/null || fail "signed tamped"
  "$plan" tamped seg-4 --time "$when" --url "$url" > /dev/null || fail "unsigned tamped"
  "$plan" tamped seg-4 --time "$when" --url "$url" --key-file wrong.toml --key-id planner > /dev/null || fail "forged tamped"
  unsigned=102
fi
sleep 1
kill -TERM $d; wait $d; rc=$?
[ $rc -eq 0 ] || { cat run.txt; fail "daemon exit $rc"; }
n=$(sqlite3 rt.sqlite "SELECT COALESCE(SUM(axles_total), 0) FROM segment_state;")
if [ "$n" = "0" ]; then echo "SKIP: nothing received over $url (multicast unavailable?)"; exit 77; fi
[ "$n" = "800" ] || { cat run.txt; fail "$n axles stored, expected the genuine 800"; }
[ "$(sqlite3 rt.sqlite "SELECT measurements FROM segment_state WHERE segment_id = 'seg-5'")" = "1" ] || fail "signed measurement not applied"
[ "$(sqlite3 rt.sqlite "SELECT measurements FROM segment_state WHERE segment_id = 'seg-6'")" = "0" ] || fail "unsigned measurement applied"
[ "$(sqlite3 rt.sqlite "SELECT COUNT(*) FROM measurement")" = "1" ] || fail "measurement log"
bad_tag=100
if [ "$plan" != "-" ]; then
  [ "$(sqlite3 rt.sqlite "SELECT last_maintenance_kind FROM segment_state WHERE segment_id = 'seg-3'")" = "1" ] || fail "signed tamping not applied"
  [ "$(sqlite3 rt.sqlite "SELECT last_maintenance_kind FROM segment_state WHERE segment_id = 'seg-4'")" = "0" ] || fail "unsigned or forged tamping applied"
  bad_tag=101
fi
want="unsigned $unsigned, unknown key 100, bad tag $bad_tag, wrong channel 0, wrong source 100"
grep -q "refused by authentication (counted as rejected): $want" run.txt || { cat run.txt; fail "expected: $want"; }
echo "auth: 800 genuine axles applied; refused and counted: $want"
