#!/usr/bin/env bash
# The numbers docs/tpsa.md compares with the paper, from one `tracksettle-offline sim` output
# directory: strain, settlement and breakage at the paper's cycle counts, the rate per decade,
# the hysteresis loops (area and the strain range within the cycle), where bonds broke, and
# sigma_yy down the FE zone at the snapshots. Markdown on stdout.
#   tools/tpsa_summary.sh DIR
set -euo pipefail
if [ "${1:-}" = --help ] || [ "${1:-}" = -h ]; then
  sed -n '2,6p' "$0" | sed 's/^# \{0,1\}//'
  exit 0
fi
[ $# -eq 1 ] || { echo "usage: tools/tpsa_summary.sh DIR (--help)" >&2; exit 2; }
dir=$1
[ -f "$dir/cycles.csv" ] || { echo "error: $dir/cycles.csv: no such file (not a sim output directory)" >&2; exit 2; }

echo "### Per cycle ($dir/cycles.csv)"
echo
echo "| N | plate settlement (mm) | ballast axial strain (%) | subgrade settlement (mm) | broken bonds (%) | peak contact force (kN/m) | plate stress max / min (kPa) | side stress (kPa) |"
echo "|---|---|---|---|---|---|---|---|"
awk -F, 'NR > 1 && ($1 == 1 || $1 == 10 || $1 == 100 || $1 == 500 || $1 == 1000 || $1 == 2000 || $1 == 5000 || $1 == 10000) {
  printf "| %d | %.2f | %.2f | %.2f | %.2f | %.1f | %.0f / %.0f | %s |\n", $1, $3, $5, $6, 100 * $8, $9 / 1e3, $11, $12, (NF >= 17 ? sprintf("%.0f", $17) : "-") }
  NR > 1 { last = $0 } END { split(last, v, ","); printf "| last (%d) | %.2f | %.2f | %.2f | %.2f | %.1f | %.0f / %.0f | %s |\n", v[1], v[3], v[5], v[6], 100 * v[8], v[9] / 1e3, v[11], v[12], (length(v) >= 17 ? sprintf("%.0f", v[17]) : "-") }' \
  "$dir/cycles.csv"
echo
echo "Axial strain gained per decade of cycles (percentage points):"
awk -F, 'NR > 1 { e[$1] = $5 } END {
  for (a = 1; a <= 1000; a *= 10) if ((a * 10) in e) printf "  N = %d..%d: %+.2f\n", a, a * 10, e[a * 10] - e[a];
  if ((5000 in e) && (1000 in e)) printf "  N = 1000..5000: %+.2f\n", e[5000] - e[1000];
  if ((10000 in e) && (5000 in e)) printf "  N = 5000..10000: %+.2f\n", e[10000] - e[5000] }' "$dir/cycles.csv"
echo

if [ -f "$dir/hysteresis.csv" ]; then
  echo "### Hysteresis loops ($dir/hysteresis.csv)"
  echo
  echo "(The area closes each cycle's samples from the last back to the first. A ratcheting loop is"
  echo "open, so this is the net work put in over the cycle, its permanent strain's share included,"
  echo "not the dissipation alone; the strain range includes that cycle's permanent strain.)"
  echo
  echo "| N | loop area (kJ/m^3 = kPa x strain) | strain range in the cycle (%) | stress range (kPa) |"
  echo "|---|---|---|---|"
  # The loop's enclosed area by the shoelace formula over the cycle's samples (closed from its
  # last sample back to its first): the energy dissipated per unit volume in the cycle.
  awk -F, 'NR > 1 { n = $1; k[n]++; x[n, k[n]] = $5 / 100; y[n, k[n]] = $4 }
    END { for (n in k) order[++m] = n + 0;
      for (i = 1; i <= m; i++) for (j = i + 1; j <= m; j++) if (order[j] < order[i]) { t = order[i]; order[i] = order[j]; order[j] = t }
      for (i = 1; i <= m; i++) { n = order[i]; a = 0; xl = 1e9; xh = -1e9; yl = 1e9; yh = -1e9;
        for (s = 1; s <= k[n]; s++) { t = (s % k[n]) + 1; a += x[n, s] * y[n, t] - x[n, t] * y[n, s];
          if (x[n, s] < xl) xl = x[n, s]; if (x[n, s] > xh) xh = x[n, s]; if (y[n, s] < yl) yl = y[n, s]; if (y[n, s] > yh) yh = y[n, s] }
        printf "| %d | %.3f | %.3f | %.0f |\n", n, (a < 0 ? -a : a) / 2, 100 * (xh - xl), yh - yl } }' "$dir/hysteresis.csv"
  echo
fi

if [ -f "$dir/run.json" ]; then
  echo "Bond breaks (run.json): $(sed -n 's/.*"bond_breaks": \({[^}]*}\).*/\1/p' "$dir/run.json")"
  echo
fi
shopt -s nullglob
profiles=("$dir"/snapshots/fe_syy_profile_*.csv)
if [ ${#profiles[@]} -gt 0 ]; then
  echo "### sigma_yy down the FE zone at the peak load (snapshots/fe_syy_profile_N.csv, kPa, compression negative)"
  echo
  printf "| depth (mm) |"; for p in "${profiles[@]}"; do n=$(basename "$p" .csv); printf " N = %d mean / under plate / most compressive |" "$((10#${n##*_}))"; done; echo
  printf "|---|"; for p in "${profiles[@]}"; do printf -- "---|"; done; echo
  paste -d, "${profiles[@]}" | awk -F, -v np=${#profiles[@]} 'NR > 1 { printf "| %.1f |", 1000 * $1; for (i = 0; i < np; i++) printf " %.0f / %.0f / %.0f |", $(4 * i + 2), $(4 * i + 4), $(4 * i + 3); printf "\n" }'
  echo
fi
