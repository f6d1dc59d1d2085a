#!/usr/bin/env bash
# Campaign throughput: cases per hour with 1 and 2 workers, on local workers (--jobs) and under
# mpirun (-np 2 and -np 3: rank 0 coordinates), on the same plan in the same script; the goal is
# a speed-up of at least 0.9 x the workers. Usage:
#   [CASES=8] [CYCLES=40] tools/bench/campaign_scaling.sh
# The plan: CASES load levels (a Latin hypercube over the maximum stress) of the reduced model
# on one sample prepared here first, so only the cases are timed (each case: start, read the
# sample, settle, CYCLES cycles, store). Each case runs on 1 OpenMP thread.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
exe=${TS_EXE:-$root/build/offline/cli/tracksettle-offline}
cases=${CASES:-8}
cycles=${CYCLES:-40}
out=${OUT:-$root/out/bench/campaign_scaling}
rm -rf "$out"; mkdir -p "$out"; cd "$out"
export OMP_NUM_THREADS=1
"$exe" sample --config "$root/offline/examples/small_sample.toml" --out sample --quiet --no-vtk > /dev/null
sed -e 's/^snapshots = .*/snapshots = []/' -e 's/^hysteresis = .*/hysteresis = [1]/' -e 's/^\[output\]/[output]\nvtk = false/' \
  "$root/offline/examples/reduced_track.toml" > track.toml
cat > plan.toml <<TOML
name = "scaling"
track = "track.toml"
cycles = $cycles
points = $cases
seed = 1
[[vary]]
key = "load.stress_max"
min = 230e3
max = 460e3
TOML
have_mpi=0
if "$exe" campaign --help | grep -q "This build: with MPI" && command -v mpirun > /dev/null; then have_mpi=1; fi
declare -A rate
run() {  # name, workers, launcher... (the command line before `campaign`), then -- and the options after it
  local name=$1 workers=$2; shift 2
  local pre=() post=()
  while [ "$1" != -- ]; do pre+=("$1"); shift; done
  shift; post=("$@")
  rm -rf "$name" "$name.sqlite"*
  local t0 t1
  t0=$(date +%s.%N)
  "${pre[@]}" campaign --plan plan.toml --db "$name.sqlite" --out "$name" --quiet ${post[@]+"${post[@]}"} > "$name.txt" 2>&1 || { cat "$name.txt"; exit 1; }
  t1=$(date +%s.%N)
  local n; n=$(sqlite3 "$name.sqlite" "SELECT count(*) FROM campaign_tasks WHERE status = 'finished'")
  [ "$n" = "$cases" ] || { echo "$name: $n of $cases cases finished"; exit 1; }
  rate[$name]=$(awk -v n="$n" -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", n / (b - a) * 3600 }')
  printf '%-14s %d worker(s): %3d cases in %6.1f s = %7.1f cases/h\n' "$name" "$workers" "$n" "$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')" "${rate[$name]}"
}
echo "campaign scaling: $cases cases of $cycles cycles (reduced model), $(getconf _NPROCESSORS_ONLN) cores"
run local_1 1 "$exe" -- --jobs 1
run local_2 2 "$exe" -- --jobs 2
if [ $have_mpi = 1 ]; then
  mpi=(mpirun --oversubscribe --allow-run-as-root)
  # --jobs is ignored under mpirun: one case per worker rank.
  run mpi_np2 1 "${mpi[@]}" -np 2 "$exe" --
  run mpi_np3 2 "${mpi[@]}" -np 3 "$exe" --
fi
echo
awk -v a="${rate[local_1]}" -v b="${rate[local_2]}" 'BEGIN { s = b / a; printf "local: 2 workers / 1 = %.2f (goal >= 1.8: %s)\n", s, (s >= 1.8 ? "met" : "NOT met") }'
if [ $have_mpi = 1 ]; then
  awk -v a="${rate[mpi_np2]}" -v b="${rate[mpi_np3]}" 'BEGIN { s = b / a; printf "mpirun: 2 workers / 1 = %.2f (goal >= 1.8: %s)\n", s, (s >= 1.8 ? "met" : "NOT met") }'
  awk -v a="${rate[local_2]}" -v b="${rate[mpi_np3]}" 'BEGIN { printf "mpirun -np 3 / --jobs 2 = %.2f (the task farm'"'"'s overhead)\n", b / a }'
else
  echo "mpirun: not measured (this build has no MPI or mpirun is missing)"
fi
