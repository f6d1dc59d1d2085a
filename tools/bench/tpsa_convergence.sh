#!/usr/bin/env bash
# Convergence of the coupled TPSA model's numerics: settlement and breakage at cycle N with the
# default steps per cycle, with twice as many, and without mass scaling (at the steps per cycle
# that makes scaling unnecessary). Usage:
#   [SKINS="0 0.0006 0.0008"] tools/bench/tpsa_convergence.sh [TRACK.toml] [N]
# Default: the reduced model of the sim test (small sample prepared here), N = 20. For the
# reference: tools/bench/tpsa_convergence.sh offline/examples/tpsa_track.toml 100 (hours).
# SKINS: run each case once per neighbour-list skin (m; 0: automatic). The skin leaves the physics
# alone, so its spread is the run-to-run scatter a single comparison cannot see past
# (docs/tpsa.md): with several skins the table ends with each case's mean and standard
# deviation, and the difference of the means against its standard error.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
exe=${TS_EXE:-$root/build/offline/cli/tracksettle-offline}
cycles=${2:-20}
skins=${SKINS:-0}
out=${OUT:-$root/out/bench/tpsa_convergence}
rm -rf "$out"; mkdir -p "$out"
if [ -n "${1:-}" ]; then
  config=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
else
  "$exe" sample --config "$root/offline/examples/small_sample.toml" --out "$out/sample" --quiet --no-vtk > /dev/null
  sed -e 's/^snapshots = .*/snapshots = []/' -e 's/^hysteresis = .*/hysteresis = [1]/' -e 's/^\[output\]/[output]\nvtk = false/' \
    "$root/offline/examples/reduced_track.toml" > "$out/track.toml"
  config=$out/track.toml
fi
spc=$(sed -n 's/^steps_per_cycle *= *\([0-9]*\).*/\1/p' "$config"); spc=${spc:-2000}
run() {  # case name, steps per cycle, mass scaling, skin
  local name=$1 s=$2 ms=$3 skin=$4
  local tag=${name}_skin$skin
  # Beside the config (its sample path is relative to it), removed after the run.
  local cfg; cfg=$(dirname "$config")/.conv_$$_$tag.toml
  sed -e "s/^steps_per_cycle *=.*/steps_per_cycle = $s/" -e "/^mass_scaling *=/d" -e "/^skin *=/d" \
      -e "s/^\[numerics\]/[numerics]\nmass_scaling = $ms\nskin = $skin/" "$config" > "$cfg"
  grep -q '^\[numerics\]' "$config" || printf '[numerics]\nsteps_per_cycle = %s\nmass_scaling = %s\nskin = %s\n' "$s" "$ms" "$skin" >> "$cfg"
  cp "$cfg" "$out/$tag.toml"
  local t0=$SECONDS
  "$exe" sim --config "$cfg" --out "$out/$tag" --cycles "$cycles" --quiet > "$out/$tag.txt" 2>&1 \
    || { rm -f "$cfg"; echo "$tag: failed: $(tail -2 "$out/$tag.txt")" >&2; return 1; }
  rm -f "$cfg"
  local row; row=$(tail -1 "$out/$tag/cycles.csv")
  local scale; scale=$(sed -n 's/.*"mass_scale": \([0-9.e+-]*\).*/\1/p' "$out/$tag/run.json")
  echo "$name,$skin,$s,$scale,$(echo "$row" | cut -d, -f3),$(echo "$row" | cut -d, -f8),$((SECONDS - t0)),$(echo "$row" | cut -d, -f5)"
}
# Without scaling: the steps per cycle that keep dt within the DEM's stable step, from the
# refusal's own message where the first guess (the default's scale) is too coarse.
run_unscaled() {  # skin
  local ms; ms=$(sed -n 's/.*"mass_scale": \([0-9.e+-]*\).*/\1/p' "$out/default_skin$1/run.json")
  local guess; guess=$(awk -v s="$spc" -v m="$ms" 'BEGIN { printf "%d", s * sqrt(m) * 1.1 + 1 }')
  run unscaled "$guess" false "$1" 2> /dev/null && return 0
  local need; need=$(sed -n 's/.*raise it to at least \([0-9]*\).*/\1/p' "$out/unscaled_skin$1.txt" | head -1 || true)
  [ -n "$need" ] && run unscaled "$need" false "$1"
}
echo "case,skin_m,steps_per_cycle,mass_scale,settlement_mm,broken_bond_fraction,wall_s,axial_strain_pct" | tee "$out/convergence.csv"
for skin in $skins; do
  run default "$spc" true "$skin" | tee -a "$out/convergence.csv"
  run double "$((2 * spc))" true "$skin" | tee -a "$out/convergence.csv"
  run_unscaled "$skin" | tee -a "$out/convergence.csv" || echo "unscaled (skin $skin): failed" >&2
done
# Per case: mean and standard deviation over the skins; each case against the unscaled one, the
# difference of the means with its standard error (sqrt(s1^2/n1 + s2^2/n2)).
awk -F, 'NR > 1 { n[$1]++; s[$1] += $5; q[$1] += $5 * $5; b[$1] += $6; bq[$1] += $6 * $6 }
  END {
    for (c in n) { m[c] = s[c] / n[c]; v[c] = n[c] > 1 ? (q[c] - n[c] * m[c] * m[c]) / (n[c] - 1) : 0; if (v[c] < 0) v[c] = 0
      mb[c] = b[c] / n[c]; vb[c] = n[c] > 1 ? (bq[c] - n[c] * mb[c] * mb[c]) / (n[c] - 1) : 0; if (vb[c] < 0) vb[c] = 0
      printf "%s: %d run(s), settlement %.3f +- %.3f mm (s.d.), broken bonds %.2f +- %.2f %%\n", c, n[c], m[c], sqrt(v[c]), 100 * mb[c], 100 * sqrt(vb[c]) }
    if ("unscaled" in n) for (c in n) if (c != "unscaled") {
      se = sqrt(v[c] / n[c] + v["unscaled"] / n["unscaled"])
      printf "%s vs unscaled: settlement %+.1f %%", c, 100 * (m[c] - m["unscaled"]) / m["unscaled"]
      if (n[c] > 1 && n["unscaled"] > 1) printf " +- %.1f %% (standard error)", 100 * se / m["unscaled"]
      printf ", breakage %+.1f %%\n", (mb["unscaled"] > 0 ? 100 * (mb[c] - mb["unscaled"]) / mb["unscaled"] : 0) } }' "$out/convergence.csv"
echo "(goal: the default within 5 % of the finer settings; runs in $out/convergence.csv)"
