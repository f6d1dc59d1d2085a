#!/usr/bin/env bash
# The pictures of docs/tpsa.md from a `tracksettle-offline sim` output directory: its plots and
# the snapshots of the paper's Figs. 4 and 5, as PNG (rsvg-convert, Debian package librsvg2-bin).
#   tools/tpsa_figures.sh DIR OUTDIR [PREFIX]
# Writes OUTDIR/PREFIX<name>.png for settlement, settlement_log, breakage, hysteresis and every
# snapshots/forces_N, bonds_N and fe_syy_N picture present (PREFIX default: none).
set -euo pipefail
if [ "${1:-}" = --help ] || [ "${1:-}" = -h ]; then
  sed -n '2,6p' "$0" | sed 's/^# \{0,1\}//'
  exit 0
fi
[ $# -ge 2 ] && [ $# -le 3 ] || { echo "usage: tools/tpsa_figures.sh DIR OUTDIR [PREFIX] (--help)" >&2; exit 2; }
dir=$1 outdir=$2 prefix=${3:-}
[ -f "$dir/cycles.csv" ] || { echo "error: $dir/cycles.csv: no such file (not a sim output directory)" >&2; exit 2; }
command -v rsvg-convert > /dev/null || { echo "error: rsvg-convert not found: apt-get install librsvg2-bin" >&2; exit 1; }
mkdir -p "$outdir"
n=0
shopt -s nullglob
for svg in "$dir"/settlement.svg "$dir"/settlement_log.svg "$dir"/breakage.svg "$dir"/hysteresis.svg \
    "$dir"/snapshots/forces_*.svg "$dir"/snapshots/bonds_*.svg "$dir"/snapshots/fe_syy_*.svg; do
  [ -f "$svg" ] || continue
  name=$(basename "$svg" .svg)
  width=900
  case $name in settlement* | breakage | hysteresis) width=800 ;; esac
  rsvg-convert -w "$width" -b white "$svg" -o "$outdir/$prefix$name.png"
  n=$((n + 1))
done
echo "tpsa_figures: $n pictures in $outdir"
