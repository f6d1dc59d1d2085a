# Sourced by the SIGKILL tests. torn_rows DIR prints the CSV files in DIR holding a torn row
# (a line whose field count differs from the header's). A kill mid-write may leave one
# unterminated last line, which the resume drops: that one is not counted.
torn_rows() {
  local f bad last
  for f in "$1"/*.csv; do
    [ -f "$f" ] || continue
    bad=$(awk -F, 'NR == 1 { n = NF } NR > 1 && NF != n { c++ } END { print c + 0 }' "$f")
    last=$(tail -c 1 "$f" | od -An -c | tr -d ' ')
    if [ "$bad" -gt 1 ] || { [ "$bad" -eq 1 ] && [ "$last" = '\n' ]; }; then echo "$f ($bad torn rows)"; fi
  done
}

# kill_rounds MAX_MS CHECK CMD...: 8 rounds of CMD (a resuming run) started in the background
# and SIGKILLed after a random 20..MAX_MS ms, seeded by KILL_SEED (else $RANDOM; the seed is
# printed, so a failure can be rerun). CMD's stderr goes to ${ERR_DIR:-.}/err_ROUND.txt and its
# stdout is dropped. After each round the function CHECK is called with the round number; it
# reports a problem by printing FAIL and setting fail=1. Sets `seed` and `kills` (the rounds
# whose process was still alive to be killed).
kill_rounds() {
  local max_ms=$1 check=$2 round pid ms
  shift 2
  seed=${KILL_SEED:-$RANDOM}
  echo "kill seed $seed, each kill within 20..$max_ms ms"
  RANDOM=$seed
  kills=0
  for round in $(seq 1 8); do
    "$@" > /dev/null 2> "${ERR_DIR:-.}/err_$round.txt" &
    pid=$!  # the program itself (not a subshell), so the kill reaches it
    ms=$((RANDOM % (max_ms - 19) + 20))
    sleep "$((ms / 1000)).$(printf '%03d' $((ms % 1000)))"
    if kill -9 "$pid" 2> /dev/null; then kills=$((kills + 1)); fi
    set +e; wait "$pid" 2> /dev/null; set -e
    "$check" "$round"
  done
}

# timed CMD...: runs CMD, sets `full_ms` to its wall time in milliseconds and returns CMD's
# exit status (redirect the call as CMD's own).
timed() {
  local t0 rc=0; t0=$(date +%s%N)
  "$@" || rc=$?
  full_ms=$(( ($(date +%s%N) - t0) / 1000000 ))
  return $rc
}

# kill_window MAX_MS: the longest random delay for kill_rounds, an eighth of the uninterrupted
# run's wall time `full_ms` (from timed), at most MAX_MS and at least 40 ms. The first three
# rounds then cover at most three eighths of the work (a resumed run also loses what it did after
# its last checkpoint, and starts up again), so at least three runs are alive to be killed unless
# the rounds run more than 2.6 times faster than the timed run did (a fixed delay let a faster
# machine finish in two rounds). Below full_ms = 320 ms the 40 ms floor decides.
kill_window() {
  local w=$(( full_ms / 8 ))
  [ "$w" -le "$1" ] || w=$1
  [ "$w" -ge 40 ] || w=40
  echo "$w"
}
