#!/usr/bin/env bash
# tools/bench/tpsa_convergence.sh refuses bad settings before any work, exit 2 with a message
# naming the input: an unknown setting, JITTER not a fraction in [0, 0.2], JITTER with SKINS or
# without an ensemble, REPORT=1 with no runs. Nothing is created in OUT by a refusal.
set -uo pipefail
bench=$(cd "$(dirname "$0")/../../tools/bench" && pwd)/tpsa_convergence.sh
out=$1/out
rm -rf "$1"; mkdir -p "$1"
fail() { echo "FAIL: $*"; exit 1; }
refuses() {  # expected words, then env assignments
  local want=$1; shift
  local msg rc
  msg=$(env OUT="$out" TS_EXE=/nonexistent "$@" bash "$bench" 2>&1 > /dev/null); rc=$?
  [ "$rc" = 2 ] || fail "$* exited $rc, expected 2 ($msg)"
  [[ "$msg" == *"$want"* ]] || fail "$*: message \"$msg\" does not name \"$want\""
  [ ! -e "$out" ] || fail "$*: created $out"
}
refuses 'SETTINGS: "fine"' SETTINGS="default fine"
refuses 'JITTER=abc' JITTER=abc ENSEMBLE=4
refuses 'JITTER=0.3' JITTER=0.3 ENSEMBLE=4
refuses 'JITTER=-0.01' JITTER=-0.01 ENSEMBLE=4
refuses 'cannot be combined with SKINS' JITTER=0.02 SKINS=0.0003,0.0006
refuses 'JITTER needs ENSEMBLE > 1' JITTER=0.02
refuses 'JITTER needs ENSEMBLE > 1' JITTER=0.02e0 ENSEMBLE=1
refuses 'no runs to report' REPORT=1
echo "PASS"
