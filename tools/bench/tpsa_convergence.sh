#!/usr/bin/env bash
# Convergence of the coupled TPSA model's numerics: settlement and breakage at cycle N with the
# default steps per cycle, with twice as many, and without mass scaling (at the steps per cycle
# that makes scaling unnecessary). Usage:
#   tools/bench/tpsa_convergence.sh [TRACK.toml] [N]
# Default: the reduced model of the sim test (small sample prepared here), N = 20. For the
# reference: tools/bench/tpsa_convergence.sh offline/examples/tpsa_track.toml 100 (hours).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
exe=${TS_EXE:-$root/build/offline/cli/tracksettle-offline}
cycles=${2:-20}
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
run() {  # name, extra TOML lines replacing [numerics] keys
  local name=$1 s=$2 ms=$3
  # Beside the config (its sample path is relative to it), removed after the run.
  local cfg; cfg=$(dirname "$config")/.conv_$$_$name.toml
  sed -e "s/^steps_per_cycle *=.*/steps_per_cycle = $s/" -e "/^mass_scaling *=/d" \
      -e "s/^\[numerics\]/[numerics]\nmass_scaling = $ms/" "$config" > "$cfg"
  grep -q '^\[numerics\]' "$config" || printf '[numerics]\nsteps_per_cycle = %s\nmass_scaling = %s\n' "$s" "$ms" >> "$cfg"
  cp "$cfg" "$out/$name.toml"
  local t0=$SECONDS
  "$exe" sim --config "$cfg" --out "$out/$name" --cycles "$cycles" --quiet > "$out/$name.txt" 2>&1 \
    || { rm -f "$cfg"; echo "$name: failed: $(tail -2 "$out/$name.txt")"; return 1; }
  rm -f "$cfg"
  local row; row=$(tail -1 "$out/$name/cycles.csv")
  local scale; scale=$(sed -n 's/.*"mass_scale": \([0-9.e+-]*\).*/\1/p' "$out/$name/run.json")
  echo "$name,$s,$scale,$(echo "$row" | cut -d, -f3),$(echo "$row" | cut -d, -f8),$((SECONDS - t0)),$(echo "$row" | cut -d, -f5)"
}
echo "case,steps_per_cycle,mass_scale,settlement_mm,broken_bond_fraction,wall_s,axial_strain_pct" | tee "$out/convergence.csv"
run default "$spc" true | tee -a "$out/convergence.csv"
run double "$((2 * spc))" true | tee -a "$out/convergence.csv"
# Without scaling: steps per cycle so that dt is within the DEM's stable step (from the default run).
est=$(sed -n 's/.*"dt_s": \([0-9.e+-]*\).*/\1/p' "$out/default/run.json")
ms=$(sed -n 's/.*"mass_scale": \([0-9.e+-]*\).*/\1/p' "$out/default/run.json")
unscaled=$(awk -v s="$spc" -v m="$ms" 'BEGIN { n = s * sqrt(m) * 1.1; printf "%d", n + 1 }')
if ! run unscaled "$unscaled" false > "$out/unscaled.row" 2> /dev/null; then
  need=$(sed -n 's/.*raise it to at least \([0-9]*\).*/\1/p' "$out/unscaled.txt" | head -1 || true)
  if [ -n "$need" ]; then run unscaled "$need" false > "$out/unscaled.row" 2> /dev/null || true; fi
fi
cat "$out/unscaled.row" | tee -a "$out/convergence.csv"
awk -F, 'NR == 2 { s0 = $4; b0 = $5 } NR > 2 { printf "%s vs default: settlement %+.1f %%, breakage %+.1f %%\n", $1,
  100 * ($4 - s0) / s0, (b0 > 0 ? 100 * ($5 - b0) / b0 : 0) }' "$out/convergence.csv"
echo "(goal: the default within 5 % of the finer settings; table in $out/convergence.csv)"
