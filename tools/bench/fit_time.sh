#!/usr/bin/env bash
# Calibrator speed: time to fit all four settlement families (global DIRECT-L + local stage)
# to one 10,000-point curve (N = 1..10,000, every cycle; Sato law with 1 % multiplicative noise), without
# bootstrap, best of REPEATS (default 3). Peer in the same script: the same fits with the
# derivative-free BOBYQA local stage instead of L-BFGS with analytic gradients. Also prints the
# cost of a 200-replicate bootstrap. Goal (issue 5): all families under 1 s.
# Usage: [REPEATS=N] tools/bench/fit_time.sh
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
"$root/tools/build.sh" > /dev/null
exe="${TRACKSETTLE_BUILD_DIR:-$root/build}/offline/cli/tracksettle-offline"
work=$(mktemp -d /tmp/tracksettle_fitbench.XXXXXX)
trap 'rm -rf "$work"' EXIT
awk 'BEGIN { srand(42); print "source,confining_kPa,cyclic_deviator_max_kPa,frequency_Hz,quantity,cycles,value_mm";
  for (n = 1; n <= 10000; ++n) {
    s = 12 * (1 - exp(-0.002 * n)) + 6e-5 * n;
    u1 = rand(); u2 = rand(); z = sqrt(-2 * log(u1 + 1e-300)) * cos(6.283185307 * u2);
    printf "bench,10,420,15,settlement_mm,%d,%.6f\n", n, s * (1 + 0.01 * z) } }' > "$work/curve.csv"
best() {  # args...: best wall time of the fit (its own "fit: X s" line)
  local b=1e9
  for _ in $(seq "${REPEATS:-3}"); do
    t=$("$exe" fit --data "$work/curve.csv" --out "$work/o" --quiet --no-per-condition --monotone-tolerance 0.2 "$@" | awk '/^fit:/ { print $2 }')
    b=$(awk -v a="$b" -v c="$t" 'BEGIN { print (c < a) ? c : a }')
  done
  echo "$b"
}
t_lbfgs=$(best --bootstrap 0)
t_bobyqa=$(best --bootstrap 0 --local bobyqa)
t_boot=$(best --bootstrap 200)
"$exe" fit --data "$work/curve.csv" --out "$work/o" --quiet --no-per-condition --monotone-tolerance 0.2 --bootstrap 0 | sed -n '2,6p'
echo "10,000 points, 4 families: L-BFGS (analytic gradient) $t_lbfgs s; BOBYQA peer $t_bobyqa s;" \
     "ratio $(awk -v a="$t_bobyqa" -v b="$t_lbfgs" 'BEGIN { printf "%.2f", a / b }'); with 200 bootstrap replicates $t_boot s"
echo "goal: all families under 1 s: $(awk -v a="$t_lbfgs" 'BEGIN { print (a < 1.0) ? "met" : "NOT met" }')"
