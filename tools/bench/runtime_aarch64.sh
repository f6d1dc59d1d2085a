#!/usr/bin/env bash
# The aarch64 runtime (tools/build.sh --target aarch64) under qemu-user against the native one,
# in the same script: stripped binary size, resident memory with 10,000 segments loaded (idle,
# and peak under load: the qemu process, so the emulator's own memory and translation cache are
# included), and the load-count rate each sustains with zero loss over udpm loopback, fed by
# the native publisher. Under qemu the rate is a relative figure only: qemu is not a board.
# Usage: tools/bench/runtime_aarch64.sh [seconds per rate]   Env: RATES (default "5000 20000 50000")
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
secs=${1:-3}
"$root/tools/build.sh" > /dev/null
"$root/tools/build.sh" --target aarch64 > /dev/null
b="${TRACKSETTLE_BUILD_DIR:-$root/build}"; a="${TRACKSETTLE_AARCH64_DIR:-$root/build-aarch64}"
sr="$a/sysroot"
pub=$b/tools/tracksettle-traffic
emu=(qemu-aarch64 -L /usr/aarch64-linux-gnu -E "LD_LIBRARY_PATH=$sr/usr/lib/aarch64-linux-gnu:$sr/lib/aarch64-linux-gnu")
work=$(mktemp -d /tmp/tracksettle_armbench.XXXXXX)
trap 'kill $(jobs -p) 2> /dev/null || true; rm -rf "$work"' EXIT
nseg=10000
port=$((7300 + RANDOM % 90))
url="udpm://239.255.76.67:$port?ttl=0"
hz=$(getconf CLK_TCK)
cat > "$work/rt.toml" <<EOC
database = "$work/rt.sqlite"
lcm_url = "$url"
[timing]
publish_interval_s = 1.0
EOC
"$b/runtime/tracksettle-runtime" --config "$work/rt.toml" --init > /dev/null
sqlite3 "$work/rt.sqlite" <<SQL
INSERT INTO calibration(calibration_id, created_utc, law, params_p10, params_p50, params_p90, load_exponent)
  VALUES(1, '2026-12-13T00:00:00Z', 'log', 'a=1.5 b=1.2', 'a=2 b=1.5', 'a=2.5 b=1.8', 4.0);
WITH RECURSIVE k(i) AS (SELECT 0 UNION ALL SELECT i + 1 FROM k WHERE i + 1 < $nseg)
INSERT INTO segments(segment_id, line, warning_mm, limit_mm) SELECT 'seg-' || i, 'L1', 20, 30 FROM k;
SQL
cp "$work/rt.sqlite" "$work/empty.sqlite"
strip -o "$work/native" "$b/runtime/tracksettle-runtime"
aarch64-linux-gnu-strip -o "$work/arm" "$a/runtime/tracksettle-runtime"
echo "stripped tracksettle-runtime: x86-64 $(( $(stat -c %s "$work/native") / 1024 )) KiB, aarch64 $(( $(stat -c %s "$work/arm") / 1024 )) KiB ($(file -b "$work/arm" | cut -d, -f1-2))"
printf '%-8s %9s %9s %9s %7s %10s %11s %9s %9s\n' daemon offered sent applied lost achieved cpu_us/msg idle_MiB peak_MiB
for who in native aarch64; do
  for r in ${RATES:-5000 20000 50000}; do
    cp "$work/empty.sqlite" "$work/rt.sqlite"; rm -f "$work/rt.sqlite-wal" "$work/rt.sqlite-shm"
    if [ $who = native ]; then "$work/native" --config "$work/rt.toml" 2> "$work/err.txt" & d=$!
    else "${emu[@]}" "$work/arm" --config "$work/rt.toml" 2> "$work/err.txt" & d=$!; fi
    for _ in $(seq 100); do grep -q "listening" "$work/err.txt" 2> /dev/null && break; sleep 0.1; done
    sleep 1
    idle_kb=$(awk '/VmRSS/ { print $2 }' "/proc/$d/status")
    c0=$(awk '{ print $14 + $15 }' "/proc/$d/stat")
    n=$(( r * secs )); n=$(( n - n % nseg )); [ $n -gt 0 ] || n=$nseg
    start=$(date +%s.%N)
    "$pub" --url "$url" --segments $nseg --messages $n --axles 2 --bins 3 --rate $r 2> /dev/null
    end=$(date +%s.%N)
    sleep 3
    c1=$(awk '{ print $14 + $15 }' "/proc/$d/stat")
    peak_kb=$(awk '/VmHWM/ { print $2 }' "/proc/$d/status")
    kill -TERM $d; wait $d || true
    got=$(sed -n 's/.*stopped: received [0-9]*, applied \([0-9]*\),.*/\1/p' "$work/err.txt")
    got=${got:-0}
    read -r ach cpu < <(awk -v n=$n -v s=$start -v e=$end -v c0=$c0 -v c1=$c1 -v hz=$hz \
      'BEGIN { printf "%.0f %.2f\n", n / (e - s), (c1 - c0) / hz * 1e6 / n }')
    printf '%-8s %9d %9d %9d %7d %10s %11s %9.1f %9.1f\n' $who $r $n $got $((n - got)) $ach $cpu \
      "$(awk -v k=$idle_kb 'BEGIN { print k / 1024 }')" "$(awk -v k=$peak_kb 'BEGIN { print k / 1024 }')"
  done
done
