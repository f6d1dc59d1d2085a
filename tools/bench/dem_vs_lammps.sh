#!/usr/bin/env bash
# Side-by-side DEM benchmark: the same dense periodic hexagonal lattice in tracksettle and in
# LAMMPS (gran/hooke/history). 7,360 discs of 10 mm diameter at centre spacing 9.95 mm (6
# contacts each), density 2700, contact stiffness 1.79e8 N/m, mu = 0.8, no gravity, no walls,
# dt = 2e-6 s, 20,000 steps, small random velocities. Checks that both keep the same contact
# count and prints disc-steps/s for each code, their ratio, and tracksettle's 1 -> 2 thread
# speed-up. Each figure is the best of REPEATS (default 3) runs.
# Usage: [REPEATS=N] [TS_EXE=exe] [BASELINE_EXE=older_exe] tools/bench/dem_vs_lammps.sh [steps]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
steps=${1:-20000}
"$root/tools/deps.sh" lammps
# TS_EXE=path: time that executable instead of building build/ (e.g. a copy, so that a build
# running meanwhile does not replace the binary under the benchmark).
if [ -z "${TS_EXE:-}" ]; then "$root/tools/build.sh" > /dev/null; fi
exe="${TS_EXE:-${TRACKSETTLE_BUILD_DIR:-$root/build}/offline/cli/tracksettle-offline}"
work=$(mktemp -d /tmp/tracksettle_bench.XXXXXX)
trap 'rm -rf "$work"' EXIT

# --- tracksettle scene -------------------------------------------------------------------
ly=$(awk 'BEGIN { printf "%.12g", 46 * sqrt(3) * 0.00995 }')
scene() {  # $1 = track_energy, $2 = bonded (true/false)
  cat <<TOML
[solver]
dt = 2e-6
steps = $steps
output_every = $steps
vtk_every = -1
skin = 0.001
track_energy = $1
periodic_x = [0.0, 0.796]
periodic_y = [0.0, $ly]

[[material]]
name = "ballast"
density = 2700.0
kn = 1.79e8
ks = 1.79e8
friction = 0.8

[[lattice]]
spacing = 0.00995
nx = 80
ny = 46
r = 0.005
material = "ballast"
velocity_noise = 0.001
seed = 87287
TOML
}
scene false > "$work/lattice.toml"
scene true > "$work/lattice_energy.toml"
# The same lattice with every contact bonded (seed paper's bond parameters, strong enough
# that nothing breaks): the cost of parallel bonds per step.
{ scene false; cat <<TOML

[[bond_group]]
discs = "all"
gap = 1e-6
kn = 6.25e10
ks = 6.25e10
tensile_strength = 5.78e9
shear_strength = 5.78e9
radius_multiplier = 0.5
TOML
} > "$work/lattice_bonded.toml"

repeats=${REPEATS:-3}  # best of N: this machine's timings are noisy (shared cores)
run_ts() {  # $1 threads, $2 scene [, $3 executable] -> "disc_steps_per_s contacts" (best of $repeats)
  local bin=${3:-$exe}
  for _ in $(seq "$repeats"); do
    OMP_NUM_THREADS=$1 "$bin" dem --scene "$2" --out "$work/ts_$1" --quiet --no-vtk > /dev/null
    awk -F': ' '/disc_steps_per_second/ { gsub(",", "", $2); r = $2 } /"contacts"/ { gsub(",", "", $2); c = $2 } END { print r, c }' "$work/ts_$1/run.json"
  done | sort -g -r | head -1
}

# --- LAMMPS input ----------------------------------------------------------------------------
cat > "$work/in.lattice" <<LMP
units           si
dimension       2
atom_style      sphere
boundary        p p p
lattice         hex 0.00995
region          box block 0 80 0 46 -0.5 0.5
create_box      1 box
create_atoms    1 box
set             type 1 diameter 0.01
set             type 1 density/disc 2700
velocity        all create 1.5e16 87287 loop geom
pair_style      gran/hooke/history 1.79e8 1.79e8 0.0 0.0 0.8 0
pair_coeff      * *
comm_modify     vel yes
neighbor        0.001 bin
neigh_modify    delay 0 every 1 check yes
fix             1 all nve/sphere disc
fix             2 all enforce2d
compute         cc all contact/atom
compute         nc all reduce sum c_cc
thermo_style    custom step atoms c_nc
thermo          $steps
timestep        2e-6
run             $steps
LMP
lmp_rate=$(for _ in $(seq "$repeats"); do
  ( cd "$work" && OMP_NUM_THREADS=1 lmp -in in.lattice -log lammps.log -screen none )
  awk '/^Loop time of/ { printf "%.6g\n", $12 * $9 / $4 }' "$work/lammps.log"
done | sort -g -r | head -1)
lmp_contacts=$(awk '/^ *Step/ { getline; getline; c = $3 } END { printf "%d", c / 2 }' "$work/lammps.log")

read -r ts1 c1 < <(run_ts 1 "$work/lattice.toml")
read -r ts2 c2 < <(run_ts 2 "$work/lattice.toml")
read -r ts1e _ < <(run_ts 1 "$work/lattice_energy.toml")
read -r ts1b _ < <(run_ts 1 "$work/lattice_bonded.toml")
# BASELINE_EXE=path/to/an/older/tracksettle-offline: the same runs with that build, side by side
# (a change's speed before and after, on the same machine in the same minute).
if [ -n "${BASELINE_EXE:-}" ]; then
  read -r base1 _ < <(run_ts 1 "$work/lattice.toml" "$BASELINE_EXE")
  read -r base2 _ < <(run_ts 2 "$work/lattice.toml" "$BASELINE_EXE")
  read -r base1b _ < <(run_ts 1 "$work/lattice_bonded.toml" "$BASELINE_EXE")
fi

echo "dem_vs_lammps: 7360 discs, $steps steps, dt 2e-6 s, periodic hexagonal lattice"
printf "  %-44s %12s %10s\n" "run" "disc-steps/s" "contacts"
printf "  %-44s %12.4g %10s\n" "LAMMPS gran/hooke/history, 1 core" "$lmp_rate" "$lmp_contacts"
printf "  %-44s %12.4g %10s\n" "tracksettle, 1 thread" "$ts1" "$c1"
printf "  %-44s %12.4g %10s\n" "tracksettle, 2 threads" "$ts2" "$c2"
printf "  %-44s %12.4g\n" "tracksettle, 1 thread, energy ledger on" "$ts1e"
printf "  %-44s %12.4g\n" "tracksettle, 1 thread, every contact bonded" "$ts1b"
awk -v a="$ts1" -v b="$lmp_rate" -v c="$ts2" -v e="$ts1e" -v f="$ts1b" 'BEGIN {
  printf "  cost of bonds per step (plain / bonded):  %.2f  (target < 2)\n", a / f
  printf "  ratio tracksettle/LAMMPS (1 thread):     %.2f  (target >= 3, aim 5)\n", a / b
  printf "  ratio with the energy ledger on:         %.2f\n", e / b
  printf "  speed-up 1 -> 2 threads:                 %.2f  (target >= 1.7)\n", c / a }'
if [ -n "${BASELINE_EXE:-}" ]; then
  printf "  %-44s %12.4g\n" "baseline build, 1 thread" "$base1"
  printf "  %-44s %12.4g\n" "baseline build, 2 threads" "$base2"
  printf "  %-44s %12.4g\n" "baseline build, 1 thread, every contact bonded" "$base1b"
  awk -v a="$ts1" -v b="$base1" -v c="$ts2" -v d="$base2" -v e="$ts1b" -v f="$base1b" 'BEGIN {
    printf "  this build / baseline: 1 thread %.3f, 2 threads %.3f, bonded %.3f\n", a / b, c / d, e / f }'
fi
if [ "$c1" = "$lmp_contacts" ] && [ "$c2" = "$lmp_contacts" ]; then
  echo "  contact counts agree: $c1"
else
  echo "  CONTACT COUNTS DIFFER: tracksettle $c1 / $c2, LAMMPS $lmp_contacts"; exit 1
fi
