#!/usr/bin/env bash
# Runtime throughput over udpm:// on loopback, 10,000 segments (issue 6's benchmark).
# For each offered rate, a fresh daemon (publish_interval_s = 0: a prediction goes out as soon
# as a count is applied) listens while tracksettle-traffic sends load counts round-robin over
# the segments, each stamped with the wall clock; tracksettle-listen taps the predictions
# (latency = receipt - utime of the count) and the daemon's status. Reported per rate: messages
# sent / received by the daemon (loss), CPU microseconds per message of the daemon (all its
# threads, user + system, from /proc), p50/p99/max latency, peak resident memory (VmHWM).
# Peer in the same script: lcm-logger receiving the same stream alone (the cost of LCM's receive
# path plus a disk write), so the daemon's CPU per message is also given as a ratio to it.
# Three configurations: "latency" (publish_interval_s = 0: every applied count is published at
# once) at moderate rates; "throughput" (publish_interval_s = 1, the default) up to as fast as
# the publisher can send (rate 0); "coalesced" (throughput with coalesce_us = 500: the reader
# lets datagrams gather after a small batch, fewer system calls per message, ~0.5-1 ms more
# latency); "signed" (issue 12 §2: throughput with require_auth = true, every count in an
# HMAC-SHA256 envelope signed with its source's key, 10,000 keys) against "unsigned", the same
# run without authentication, alternately at each rate (the cost per message of authentication
# is the difference of the two CPU figures).
# Usage: tools/bench/runtime_throughput.sh [seconds per rate]
# Env: LATENCY_RATES, THROUGHPUT_RATES, COALESCED_RATES, SIGNED_RATES (lists), URL_OPTS (e.g.
# "&recv_buf_size=8388608").
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
secs=${1:-3}
"$root/tools/build.sh" > /dev/null
b="${TRACKSETTLE_BUILD_DIR:-$root/build}"
rt=$b/runtime/tracksettle-runtime; pub=$b/tools/tracksettle-traffic; tap=$b/tools/tracksettle-listen
work=$(mktemp -d /tmp/tracksettle_rtbench.XXXXXX)
trap 'kill $(jobs -p) 2> /dev/null || true; rm -rf "$work"' EXIT
nseg=10000
port=$((7900 + RANDOM % 90))
url="udpm://239.255.76.67:$port?ttl=0${URL_OPTS:-}"
hz=$(getconf CLK_TCK)
cpu_ticks() { awk '{ print $14 + $15 }' "/proc/$1/stat"; }

mkconf() {  # publish interval, coalesce_us, signed (1: require_auth with the bench's keys)
  cat > "$work/base.toml" <<EOC
database = "$work/rt.sqlite"
lcm_url = "$url"
[timing]
publish_interval_s = $1
commit_interval_s = 1.0
status_interval_s = 0.5
coalesce_us = ${2:-0}
EOC
  if [ "${3:-0}" = 1 ]; then printf '[security]\nrequire_auth = true\nkey_file = "%s"\n' "$work/keys.toml" >> "$work/base.toml"; fi
}
# One key per source (src-0 .. src-9999), as a line of wayside counters would have.
python3 -c "
import secrets
print('[keys]')
for i in range($nseg): print('src-%d = \"%s\"' % (i, secrets.token_hex(32)))" > "$work/keys.toml"
chmod 600 "$work/keys.toml"
mkconf 1.0
"$rt" --config "$work/base.toml" --init > /dev/null
sqlite3 "$work/rt.sqlite" <<SQL
INSERT INTO calibration(calibration_id, created_utc, law, params_p10, params_p50, params_p90, load_exponent)
  VALUES(1, '2026-12-13T00:00:00Z', 'log', 'a=1.5 b=1.2', 'a=2 b=1.5', 'a=2.5 b=1.8', 4.0);
WITH RECURSIVE k(i) AS (SELECT 0 UNION ALL SELECT i + 1 FROM k WHERE i + 1 < $nseg)
INSERT INTO segments(segment_id, line, warning_mm, limit_mm) SELECT 'seg-' || i, 'L1', 20, 30 FROM k;
SQL
cp "$work/rt.sqlite" "$work/empty.sqlite"
strip -o "$work/rt.stripped" "$rt"
size_kb=$(( $(stat -c %s "$work/rt.stripped") / 1024 ))
echo "tracksettle-runtime: stripped binary ${size_kb} KiB; $nseg segments; $secs s per rate; $(nproc) cores"
best_rate=0; best_cpu=0
run_rates() {  # mode publish_interval coalesce_us rates...
local mode=$1 pi=$2 co=$3; shift 3
local signed=0 sign_args=()
if [ "$mode" = signed ]; then signed=1; sign_args=(--key-file "$work/keys.toml"); fi
mkconf "$pi" "$co" $signed
echo "-- $mode: publish_interval_s = $pi, coalesce_us = $co"
printf '%-10s %10s %10s %8s %10s %9s %9s %9s %9s\n' offered sent applied lost achieved cpu_us/msg p50_us p99_us rss_MiB
for r in "$@"; do
  cp "$work/empty.sqlite" "$work/rt.sqlite"; rm -f "$work/rt.sqlite-wal" "$work/rt.sqlite-shm"
  "$rt" --config "$work/base.toml" --quiet & d=$!
  "$tap" --url "$url" --summary > "$work/tap.txt" & t=$!
  sleep 1.5
  c0=$(cpu_ticks $d)
  n=$(( r > 0 ? r * secs : 1000000 ))
  n=$(( n - n % nseg )); [ $n -gt 0 ] || n=$nseg
  start=$(date +%s.%N)
  "$pub" --url "$url" --segments $nseg --messages $n --axles 2 --bins 3 --rate $r --utime-now "${sign_args[@]}" 2> /dev/null
  end=$(date +%s.%N)
  sleep 1.5
  c1=$(cpu_ticks $d)
  rss_kb=$(awk '/VmHWM/ { print $2 }' "/proc/$d/status")
  kill -INT $t; wait $t || true
  kill -TERM $d; wait $d || true
  got=$(awk -F= '$1 == "applied" { print $2 }' "$work/tap.txt")  # (a refused signed message would not count)
  got=${got:-0}
  p50=$(awk -F= '$1 == "latency_p50_us" { print $2 }' "$work/tap.txt")
  p99=$(awk -F= '$1 == "latency_p99_us" { print $2 }' "$work/tap.txt")
  # Idle CPU over the 3 s of settling (timers, 10,000-row commits) is included: an upper bound.
  read -r ach cpu < <(awk -v n=$n -v s=$start -v e=$end -v c0=$c0 -v c1=$c1 -v hz=$hz \
    'BEGIN { printf "%.0f %.2f\n", n / (e - s), (c1 - c0) / hz * 1e6 / n }')
  printf '%-10s %10d %10d %8d %10s %9s %9s %9s %9.1f\n' "${r/#0/max}" $n $got $((n - got)) $ach $cpu "$p50" "$p99" \
    "$(awk -v k=$rss_kb 'BEGIN { print k / 1024 }')"
  if [ "$mode" = throughput ] || [ "$mode" = coalesced ]; then
    if [ $got -eq $n ] && [ $ach -gt $best_rate ]; then best_rate=$ach; best_cpu=$cpu; fi
  fi
done
}
run_rates latency 0.0 0 ${LATENCY_RATES:-10000 50000}
run_rates throughput 1.0 0 ${THROUGHPUT_RATES:-50000 100000 0}
run_rates coalesced 1.0 500 ${COALESCED_RATES:-100000 0}
for r in ${SIGNED_RATES:-100000 0}; do  # unsigned and signed alternately, rate by rate
  run_rates unsigned 1.0 0 $r
  run_rates signed 1.0 0 $r
done
echo "highest sustained rate with zero loss (throughput or coalesced): $best_rate msg/s (daemon CPU $best_cpu us/msg)"

# Peer: lcm-logger alone on the same stream at that rate.
if [ $best_rate -gt 0 ]; then
  lcm-logger --lcm-url="$url" -q -f "$work/peer.log" > /dev/null 2>&1 & l=$!
  sleep 1.5
  c0=$(cpu_ticks $l)
  n=$(( best_rate * secs )); n=$(( n - n % nseg )); [ $n -gt 0 ] || n=$nseg
  "$pub" --url "$url" --segments $nseg --messages $n --axles 2 --bins 3 --rate $best_rate --utime-now 2> /dev/null
  sleep 1.5
  c1=$(cpu_ticks $l)
  kill -INT $l; wait $l 2> /dev/null || true
  logged=$(python3 - "$work/peer.log" <<'PY' 2> /dev/null || echo "?"
import struct, sys
n = 0
with open(sys.argv[1], 'rb') as f:
    while True:
        h = f.read(28)
        if len(h) < 28: break
        _, _, _, cl, dl = struct.unpack('>IQQII', h)
        f.seek(cl + dl, 1); n += 1
print(n)
PY
)
  peer=$(awk -v n=$n -v c0=$c0 -v c1=$c1 -v hz=$hz 'BEGIN { printf "%.2f", (c1 - c0) / hz * 1e6 / n }')
  echo "peer lcm-logger at $best_rate msg/s: logged $logged of $n, CPU $peer us/msg;" \
       "daemon/logger CPU ratio $(awk -v a=$best_cpu -v b=$peer 'BEGIN { printf "%.2f", (b > 0 ? a / b : 0) }')"
fi
