#!/usr/bin/env bash
# tracksettle-plan query speed on 100,000 segments (issue 14: each query under a second), side
# by side with the sqlite3 shell running the equivalent SQL on the same database (the log law's
# time to limit written out in SQL; the schedule's peer computes and orders the deadlines, the
# first step of the plan). Best of 3 runs each (wall and CPU time), output to /dev/null.
# Usage: tools/bench/plan_speed.sh [segments]   (builds tracksettle-plan/runtime if needed)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
n=${1:-100000}
b="${TRACKSETTLE_BUILD_DIR:-$root/build}"
[ -f "$b/build.ninja" ] || [ -f "$b/Makefile" ] || "$root/tools/build.sh" > /dev/null
cmake --build "$b" --target tracksettle-plan tracksettle-runtime > /dev/null
plan=$b/tools/tracksettle-plan
work=$(mktemp -d /tmp/tracksettle_planbench.XXXXXX)
trap '[ -n "${KEEP:-}" ] || rm -rf "$work"' EXIT
db=$work/line.sqlite
echo "database = \"$db\"" > "$work/rt.toml"
"$b/runtime/tracksettle-runtime" --config "$work/rt.toml" --init > /dev/null
# Segments of 100 m on 10 lines; settlement 14-25 mm (limit 25), 600-6,600 axles/day, heavy-haul mix
# (a 30 t and a 5 t bin in each source cursor), as a running runtime would have stored them.
python3 - "$db" "$n" <<'PY'
import sqlite3, struct, sys
db, n = sys.argv[1], int(sys.argv[2])
c = sqlite3.connect(db)
c.execute("INSERT INTO calibration(calibration_id, created_utc, law, params_p10, params_p50, params_p90, load_exponent) "
          "VALUES(1, '2026-12-13T00:00:00Z', 'log', 'a=1.5 b=1.2', 'a=2 b=1.5', 'a=2.5 b=1.8', 4.0)")
t0 = 1798761600000000
segs, state, cur = [], [], []
for k in range(n):
    sid = "seg-%06d" % k
    line, pos = "L%d" % (k % 10), (k // 10) * 100.0
    segs.append((sid, line, pos, pos + 100.0, 20.0, 25.0))
    s50 = 14.0 + 10.8 * ((k * 7919) % 1000) / 1000.0
    rate = (600 + (k * 104729) % 6000) / 86400.0
    state.append((sid, 1, 100000, 0.0, 0.9 * s50, s50, 1.1 * s50, 0.0, rate, 1.0, 1.0, t0, 0.0, 0, 0, -1.0))
    cur.append(("src-%06d" % k, sid, 1, 10, 2, struct.pack("<2f", 5.0, 30.0), struct.pack("<2q", 50000, 50000), -1.0))
c.executemany("INSERT INTO segments VALUES(?,?,?,?,?,?)", segs)
c.executemany("INSERT INTO segment_state VALUES(?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,0,0,0,1,1,1,0)", state)
c.executemany("INSERT INTO source_cursor VALUES(?,?,?,?,?,?,?,?)", cur)
c.commit()
PY
now=2027-01-01T00:00:00Z
# Log law on curve (a, b) at load factor F: N(s) = exp((s/F - a)/b), or s/F/a below a.
nsql() { echo "(CASE WHEN $1/mean_factor >= $2 THEN exp(($1/mean_factor - $2)/$3) ELSE $1/mean_factor/$2 END)"; }
date50="(last_utime + ($(nsql limit_mm 2 1.5) - $(nsql settlement_mm 2 1.5)) / rate_cycles_per_s * 1e6)"
date10="(last_utime + ($(nsql limit_mm 2.5 1.8) - $(nsql settlement_p90_mm 2.5 1.8)) / rate_cycles_per_s * 1e6)"
date90="(last_utime + ($(nsql limit_mm 1.5 1.2) - $(nsql settlement_p10_mm 1.5 1.2)) / rate_cycles_per_s * 1e6)"
j="FROM segments JOIN segment_state USING(segment_id)"
sql_due="SELECT segment_id, line, settlement_mm, limit_mm, $date10, $date50 AS d, $date90 $j WHERE d <= 1798761600e6 + 180*86400e6 ORDER BY d;"
sql_segment="SELECT * $j WHERE segment_id = 'seg-050000'; SELECT * FROM maintenance WHERE segment_id = 'seg-050000';"
date50w="(last_utime + ($(nsql limit_mm 2 1.5) - $(nsql settlement_mm 2 1.5)) / (1.2 * rate_cycles_per_s) * 1e6)"
sql_whatif="SELECT segment_id, line, $date50, $date50w AS d $j ORDER BY d;"
sql_schedule="SELECT segment_id, line, chainage_from_m, $date10 AS d $j WHERE d < 1798761600e6 + 2*365.25*86400e6 ORDER BY d;"
best() {  # command... -> "wall cpu" seconds, the best of 3 runs each (cpu = user + system)
  local bw=999 bc=999 w c
  for _ in 1 2 3; do
    /usr/bin/time -o "$work/time" -f "%e %U %S" "$@" > /dev/null 2>&1 || true
    read -r w c < <(awk '{ print $1, $2 + $3 }' "$work/time")
    bw=$(awk -v a="$w" -v b="$bw" 'BEGIN { print (a < b ? a : b) }')
    bc=$(awk -v a="$c" -v b="$bc" 'BEGIN { print (a < b ? a : b) }')
  done
  echo "$bw $bc"
}
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg) on $(nproc) cores (wall times on a shared machine include waiting)"
printf "%-34s %9s %9s %9s %9s %8s\n" "query ($n segments)" "plan wall" "plan cpu" "sql wall" "sql cpu" "cpu ratio"
row() {  # name sql plan-args...
  local name=$1 sql=$2; shift 2
  local pw pc sw sc
  read -r pw pc < <(best "$plan" --db "$db" --now $now "$@")
  read -r sw sc < <(best sqlite3 "$db" "$sql")
  printf "%-34s %9s %9s %9s %9s %8.2f\n" "$name" "$pw" "$pc" "$sw" "$sc" "$(awk -v a="$pc" -v b="$sc" 'BEGIN { print (b > 0 ? a / b : 0) }')"
}
row "due --within 180d" "$sql_due" due --within 180d
row "segment seg-050000" "$sql_segment" segment seg-050000
row "whatif --traffic-factor 1.2" "$sql_whatif" whatif --traffic-factor 1.2
row "schedule --crews 4 --per-week 5" "$sql_schedule" schedule --crews 4 --per-week 5 --horizon 2y
# The same answer: the due lists have the same segments in the same order.
a=$("$plan" --db "$db" --now $now --format csv due --within 180d | tail -n +2 | cut -d, -f2 | md5sum)
s=$(sqlite3 "$db" "$sql_due" | cut -d'|' -f1 | md5sum)
[ "$a" = "$s" ] && echo "due list identical to the SQL's ($("$plan" --db "$db" --now $now --format csv due --within 180d | tail -n +2 | wc -l) segments)" \
  || echo "WARNING: due list differs from the SQL's"
