#!/usr/bin/env bash
# The campaign's persistence under crashes, on local workers (MODE=local) or under mpirun
# (MODE=mpi; exit 77, skipped, where this build has no MPI or mpirun is missing):
#   1. a worker's case process is SIGKILLed mid-case: the case is handed out again, resumes from
#      its checkpoint, and the campaign ends with the database of an uninterrupted campaign;
#   2. (local) the campaign itself is SIGKILLed at random moments (its case processes get SIGTERM
#      and checkpoint) and rerun each time: it ends with the same database;
#   3. (mpi) the same plan under mpirun -np 3 and with --jobs 2 give the same database contents.
# "The same" is tests/campaign/db_contents.sh: every row, without wall times, dates and workers.
set -uo pipefail
exe=$1; dir=$2; mode=$3
here=$(cd "$(dirname "$0")" && pwd)
examples=$(cd "$here/../../offline/examples" && pwd)
source "$here/../cli/torn_rows.sh"
fail() { echo "FAIL: $*"; exit 1; }
if [ "$mode" = mpi ]; then
  "$exe" campaign --help | grep -q "This build: with MPI" || { echo "SKIP: this build has no MPI"; exit 77; }
  command -v mpirun > /dev/null || { echo "SKIP: no mpirun"; exit 77; }
  mpi=(mpirun --oversubscribe --allow-run-as-root -np 3)
fi
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir"
export OMP_NUM_THREADS=1
cp "$examples/reduced_track.toml" track.toml
cp "$examples/small_sample.toml" sample.toml
# 2 load levels x 2 seeds, 40 cycles each (~3 s a case), a checkpoint every 3 cycles.
cat > plan.toml <<'TOML'
name = "killed"
track = "track.toml"
sample = "sample.toml"
seeds = [1, 3]
cycles = 40
design = "grid"
checkpoint_every = 3
[[vary]]
key = "load.stress_max"
values = [300e3, 420e3]
TOML
"$exe" campaign --plan plan.toml --db ref.sqlite --out ref --jobs 2 --quiet > ref.txt 2>&1 || { cat ref.txt; fail "reference campaign exit $?"; }
"$here/db_contents.sh" ref.sqlite > ref_contents.txt
[ "$(sqlite3 ref.sqlite "SELECT count(*) FROM runs WHERE status = 'finished'")" = 4 ] || fail "reference: 4 finished runs"

# 1. A case process killed mid-case (after its first checkpoints): handed out again, resumed.
run=(${mpi[@]+"${mpi[@]}"} "$exe" campaign --plan plan.toml --db k.sqlite --out k --jobs 2)
"${run[@]}" > k.txt 2> k.err &
cpid=$!
victim=
for i in $(seq 1 400); do  # up to 40 s
  if [ -f k/cases/c002/results.sqlite ] && [ "$(sqlite3 k/cases/c002/results.sqlite 'SELECT max(cycle) FROM cycles' 2> /dev/null)" -ge 7 ] 2> /dev/null; then
    victim=$(pgrep -f -- "sim --config $PWD/k/cases/c002.toml" | head -1)
    break
  fi
  sleep 0.1
done
[ -n "$victim" ] || { kill $cpid; fail "c002 never ran to cycle 7"; }
kill -9 "$victim"
wait $cpid; rc=$?
[ $rc = 0 ] || { cat k.err; fail "campaign with a killed case: exit $rc"; }
grep -q "c002 ended (killed by signal 9" k.err && grep -q "c002 started on .* (resumed from its checkpoint)" k.err \
  || { cat k.err; fail "the killed case was not handed out again and resumed"; }
[ "$(sqlite3 k.sqlite "SELECT attempts FROM campaign_tasks WHERE task_id = 'c002'")" = 1 ] || fail "the kill is not counted as c002's attempt"
"$here/db_contents.sh" k.sqlite | diff - ref_contents.txt > k.diff || { head -5 k.diff; fail "a killed and resumed case changed the results"; }
echo "ok: case process $victim killed at cycle >= 7, handed out again, resumed: database equal to the uninterrupted campaign's"

if [ "$mode" = mpi ]; then
  # 3. The tiny plan of campaign_cli_test.sh (with its invalid load level) under mpirun and locally.
  sed -e 's/^name = .*/name = "tiny"/' -e 's/^cycles = 40/cycles = 6/' -e 's/^values = .*/values = [230e3, 420e3, 5e3]/' plan.toml > tiny.toml
  "$exe" campaign --plan tiny.toml --db j.sqlite --out j --jobs 2 --quiet > j.txt 2>&1; rc=$?
  [ $rc = 1 ] || { cat j.txt; fail "--jobs 2: exit $rc (expected 1: the invalid cases)"; }
  "${mpi[@]}" "$exe" campaign --plan tiny.toml --db m.sqlite --out m --quiet > m.txt 2>&1; rc=$?
  [ $rc = 1 ] || { cat m.txt; fail "mpirun -np 3: exit $rc (expected 1: the invalid cases)"; }
  grep -q "on 2 MPI worker rank(s)" m.txt || grep -q "rank-2" <(sqlite3 m.sqlite "SELECT worker FROM campaign_tasks") || fail "mpirun did not farm to worker ranks"
  # (An invalid case's message names its config file: in the campaign's directory, m/ or j/.)
  "$here/db_contents.sh" m.sqlite | sed "s|$PWD/m/|DIR/|g" > m_contents.txt
  "$here/db_contents.sh" j.sqlite | sed "s|$PWD/j/|DIR/|g" > j_contents.txt
  diff m_contents.txt j_contents.txt > m.diff || { head -5 m.diff; fail "mpirun -np 3 and --jobs 2 give different databases"; }
  echo "PASS campaign under mpirun: a killed case resumed; -np 3 and --jobs 2 give the same database"
  exit 0
fi

# 2. The campaign SIGKILLed at random moments and rerun (kill_rounds: 8 rounds).
fail=0
round_check() {
  if [ -f c.sqlite ] && ! sqlite3 c.sqlite "SELECT count(*) FROM campaign_tasks" > /dev/null 2>&1; then
    echo "FAIL round $1: the database does not open"; fail=1
  fi
}
kill_rounds 2500 round_check "$exe" campaign --plan plan.toml --db c.sqlite --out c --jobs 2 --quiet
"$exe" campaign --plan plan.toml --db c.sqlite --out c --jobs 2 --quiet > c.txt 2> c.err || { cat c.err; fail "the last rerun: exit $?"; }
"$here/db_contents.sh" c.sqlite | diff - ref_contents.txt > c.diff \
  || { head -5 c.diff; fail "a campaign killed $kills times and rerun ends with other results (seed $seed)"; }
[ "$kills" -ge 3 ] || fail "only $kills of 8 campaigns were alive to be killed: the test did not test"
[ $fail = 0 ] || exit 1
echo "PASS campaign: a killed case resumed; killed $kills times at random (seed $seed) and rerun: the same database"
