#!/usr/bin/env bash
# FE subgrade speed (issue 4): cost per element per explicit step for an elastic and a
# Mohr-Coulomb mesh (same 80 x 40 mesh, weightless, a strip pushed into it at constant
# velocity so most Gauss points of the plastic case go through the return mapping), their
# ratio, and the time to the Prandtl limit load (phi = 14, c = 17 kPa; associated flow and the
# seed paper's psi = 4, whose difference the run reports). One thread, and the Mohr-Coulomb
# mesh on two (element colouring). Best of REPEATS (3).
# Usage: [REPEATS=N] tools/bench/fem_speed.sh
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
"$root/tools/build.sh" > /dev/null
exe="${TRACKSETTLE_BUILD_DIR:-$root/build}/offline/cli/tracksettle-offline"
work=$(mktemp -d /tmp/tracksettle_fembench.XXXXXX)
trap 'rm -rf "$work"' EXIT
case_file() {  # model nx ny width height grading psi seconds velocity
  cat <<TOML
[mesh]
width = $4
height = $5
nx = $2
ny = $3
grading = $6
x_grading = $6
[material]
model = "$1"
cohesion = 17e3
friction_deg = 14.0
dilation_deg = $7
[boundary]
left = "roller"
right = "roller"
bottom = "fixed"
[[load]]
type = "velocity"
x0 = 0.0
x1 = 1.0
value = $9
time_function = "constant"
[solver]
time = $8
gravity = [0.0, 0.0]
damping = 0.8
output_every = 50
vtk = false
TOML
}
best_rate() {  # case file -> best element-steps/s
  local b=0
  for _ in $(seq "${REPEATS:-3}"); do
    "$exe" fem --case "$1" --out "$work/o" --quiet > /dev/null
    r=$(awk -F': ' '/element_steps_per_s/ { gsub(",", "", $2); print $2 }' "$work/o/run.json")
    b=$(awk -v a="$b" -v c="$r" 'BEGIN { print (c > a) ? c : a }')
  done
  echo "$b"
}
case_file elastic 80 40 5.0 2.5 0.2 4.0 0.3 0.05 > "$work/el.toml"
case_file mohr_coulomb 80 40 5.0 2.5 0.2 4.0 0.3 0.05 > "$work/mc.toml"
re=$(OMP_NUM_THREADS=1 best_rate "$work/el.toml"); rp=$(OMP_NUM_THREADS=1 best_rate "$work/mc.toml")
rp2=$(OMP_NUM_THREADS=2 OMP_WAIT_POLICY=PASSIVE best_rate "$work/mc.toml")
"$exe" fem --case "$work/mc.toml" --out "$work/o" --quiet > /dev/null
np=$(awk -F': ' '/plastic_elements/ { gsub(",", "", $2); print $2 }' "$work/o/run.json")
awk -v a="$re" -v b="$rp" -v c="$rp2" -v np="$np" 'BEGIN {
  printf "elastic: %.1f ns per element-step; Mohr-Coulomb: %.1f ns (%d of 3200 elements plastic at the end); ratio %.2f\n",
         1e9 / a, 1e9 / b, np, a / b;
  printf "Mohr-Coulomb on 2 threads: %.1f ns per element-step, speed-up %.2f\n", 1e9 / c, c / b }'
for psi in 14.0 4.0; do
  case_file mohr_coulomb 48 30 5.0 2.5 0.2 $psi 0.8 0.05 > "$work/pr.toml"
  start=$(date +%s.%N)
  "$exe" fem --case "$work/pr.toml" --out "$work/pr" --quiet > /dev/null
  end=$(date +%s.%N)
  awk -F, -v s="$start" -v e="$end" -v psi="$psi" 'NR > 1 && $4 > 0.03 { q += $3; n++ }
    END { printf "Prandtl (phi 14, psi %s): plateau %.1f kPa vs c N_c = 176.3 kPa (%+.1f %%), %.2f s to a settlement of 0.04 b\n",
          psi, q / n / 1e3, 100 * (q / n / 176292 - 1), e - s }' "$work/pr/load_displacement.csv"
done
