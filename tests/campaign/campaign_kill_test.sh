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
# wait_cycle DIR CASE N: until DIR/cases/CASE's own database has cycle N (up to 40 s).
wait_cycle() {
  local i
  for i in $(seq 1 400); do
    [ "$(sqlite3 "$1/cases/$2/results.sqlite" 'SELECT max(cycle) FROM cycles' 2> /dev/null || echo 0)" -ge "$3" ] 2> /dev/null && return 0
    sleep 0.1
  done
  return 1
}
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
timed "$exe" campaign --plan plan.toml --db ref.sqlite --out ref --jobs 2 --quiet > ref.txt 2>&1 || { rc=$?; cat ref.txt; fail "reference campaign exit $rc"; }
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
  # A worker rank itself SIGKILLed mid-case (mpirun told to outlive a dead process): rank 0 hears
  # nothing from it for --worker-timeout, hands its case to the other rank, where it resumes from
  # its checkpoint; the campaign ends with the uninterrupted campaign's database.
  mpirun --oversubscribe --allow-run-as-root --mca orte_enable_recovery 1 -np 3 "$exe" campaign --plan plan.toml --db w.sqlite \
    --out w --worker-timeout 6 > w.txt 2> w.err &
  cpid=$!
  wait_cycle w c001 7 || fail "c001 never ran to cycle 7"
  simpid=$(pgrep -f -- "sim --config $PWD/w/cases/c001.toml" | head -1)
  rankpid=$(ps -o ppid= -p "$simpid" | tr -d ' ')
  kill -9 "$rankpid"
  wait $cpid; rc=$?
  [ $rc = 0 ] || { cat w.err; fail "a dead worker rank: mpirun exit $rc"; }
  grep -q "worker rank [12] stopped answering" w.err && grep -q "c001 started on rank-[12] (resumed from its checkpoint)" w.err \
    || { cat w.err; fail "the dead rank's case was not handed out again and resumed"; }
  "$here/db_contents.sh" w.sqlite | diff - ref_contents.txt > w.diff || { head -5 w.diff; fail "a dead worker rank changed the results"; }
  echo "ok: worker rank $rankpid SIGKILLed mid-case: its case handed out again, resumed; database equal to the uninterrupted campaign's"
  # A case killed twice fails, with its message and the rows it had: they reach rank 0 although
  # the killed process left them in its write-ahead log.
  "${mpi[@]}" "$exe" campaign --plan plan.toml --db t.sqlite --out t > t.txt 2> t.err &
  cpid=$!
  wait_cycle t c002 7 || fail "c002 never ran to cycle 7"
  first=$(pgrep -f -- "sim --config $PWD/t/cases/c002.toml" | head -1); kill -9 "$first"
  for i in $(seq 1 400); do
    again=$(pgrep -f -- "sim --config $PWD/t/cases/c002.toml.*--resume" | head -1)
    [ -n "$again" ] && [ "$again" != "$first" ] && break; sleep 0.1
  done
  wait_cycle t c002 10 && kill -9 "$again"
  wait $cpid; rc=$?
  [ $rc != 0 ] || fail "mpirun: a campaign with a case failed twice exits 0"
  [ "$(sqlite3 t.sqlite "SELECT status || ':' || attempts FROM campaign_tasks WHERE task_id = 'c002'")" = failed:2 ] || fail "c002 not failed after 2 kills"
  sqlite3 t.sqlite "SELECT error FROM campaign_tasks WHERE task_id = 'c002'" | grep -q "failed 2 times; last: killed by signal 9" || fail "c002's error"
  [ "$(sqlite3 t.sqlite "SELECT status FROM runs WHERE run_id = 'killed.c002'")" = error ] || fail "c002's run row (status error) missing under mpirun"
  [ "$(sqlite3 t.sqlite "SELECT count(*) >= 10 FROM cycles WHERE run_id = 'killed.c002'")" = 1 ] || fail "c002's rows did not reach rank 0"
  echo "ok: a case killed twice under mpirun fails with its message and its $(sqlite3 t.sqlite "SELECT count(*) FROM cycles WHERE run_id = 'killed.c002'") cycle rows"
  # SIGINT to mpirun (Ctrl-C): every rank stops its case, which checkpoints; nothing is counted
  # against a case, and the rerun ends with the uninterrupted campaign's database.
  "${mpi[@]}" "$exe" campaign --plan plan.toml --db i.sqlite --out i > i.txt 2> i.err &
  cpid=$!
  wait_cycle i c001 5 || fail "c001 never ran to cycle 5"
  kill -INT $cpid; wait $cpid
  [ "$(sqlite3 i.sqlite "SELECT sum(attempts) FROM campaign_tasks")" = 0 ] || { cat i.err; fail "SIGINT to mpirun counted attempts"; }
  "${mpi[@]}" "$exe" campaign --plan plan.toml --db i.sqlite --out i --quiet > i2.txt 2>&1 || { cat i2.txt; fail "rerun after SIGINT: exit $?"; }
  "$here/db_contents.sh" i.sqlite | diff - ref_contents.txt > i.diff || { head -5 i.diff; fail "SIGINT and rerun under mpirun changed the results"; }
  echo "ok: SIGINT to mpirun, rerun: no attempt counted, database equal to the uninterrupted campaign's"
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

# 1b. SIGTERM to the coordinator, then SIGHUP to its process group (a closed terminal): the cases
# checkpoint and nothing is counted against them. Then one checkpoint is damaged: that case starts
# again from scratch. The rerun ends with the uninterrupted campaign's database.
"$exe" campaign --plan plan.toml --db s.sqlite --out s --jobs 2 > s1.txt 2> s1.err &
cpid=$!
wait_cycle s c001 5 || fail "c001 never ran to cycle 5"
kill -TERM $cpid; wait $cpid; rc=$?
[ $rc = 130 ] || { cat s1.err; fail "SIGTERM: exit $rc, expected 130"; }
setsid "$exe" campaign --plan plan.toml --db s.sqlite --out s --jobs 2 > s2.txt 2> s2.err &
cpid=$!
wait_cycle s c003 5 || fail "c003 never ran to cycle 5"
kill -HUP -- -$cpid; wait $cpid; rc=$?
[ $rc = 130 ] || { cat s2.err; fail "SIGHUP to the group: exit $rc, expected 130"; }
[ "$(sqlite3 s.sqlite "SELECT sum(attempts) FROM campaign_tasks")" = 0 ] || { sqlite3 s.sqlite "SELECT task_id, attempts, error FROM campaign_tasks"; fail "a stop was counted as an attempt"; }
damaged=
for c in $(sqlite3 s.sqlite "SELECT task_id FROM campaign_tasks WHERE kind = 'case' AND status = 'pending' ORDER BY seq"); do
  if [ -f "s/cases/$c/checkpoint.bin" ]; then damaged=$c; head -c 100 /dev/urandom > "s/cases/$c/checkpoint.bin"; break; fi
done
[ -n "$damaged" ] || fail "no stopped case with a checkpoint to damage"
"$exe" campaign --plan plan.toml --db s.sqlite --out s --jobs 2 > s3.txt 2> s3.err || { cat s3.err; fail "rerun after the stops: exit $?"; }
grep -q "$damaged: its checkpoint was refused" s3.err || { cat s3.err; fail "the damaged checkpoint of $damaged was not started again"; }
"$here/db_contents.sh" s.sqlite | diff - ref_contents.txt > s.diff || { head -5 s.diff; fail "stops and a damaged checkpoint changed the results"; }
echo "ok: SIGTERM, SIGHUP to the group, a damaged checkpoint ($damaged): no attempt counted, database equal to the uninterrupted campaign's"

# 2. The campaign SIGKILLed at random moments and rerun (kill_rounds: 8 rounds).
fail=0
round_check() {
  if [ -f c.sqlite ] && ! sqlite3 c.sqlite "SELECT count(*) FROM campaign_tasks" > /dev/null 2>&1; then
    echo "FAIL round $1: the database does not open"; fail=1
  fi
}
kill_rounds "$(kill_window 2500)" round_check "$exe" campaign --plan plan.toml --db c.sqlite --out c --jobs 2 --quiet
"$exe" campaign --plan plan.toml --db c.sqlite --out c --jobs 2 --quiet > c.txt 2> c.err || { cat c.err; fail "the last rerun: exit $?"; }
"$here/db_contents.sh" c.sqlite | diff - ref_contents.txt > c.diff \
  || { head -5 c.diff; fail "a campaign killed $kills times and rerun ends with other results (seed $seed)"; }
[ "$kills" -ge 3 ] || fail "only $kills of 8 campaigns were alive to be killed: the test did not test"
[ $fail = 0 ] || exit 1
echo "PASS campaign: a killed case resumed; killed $kills times at random (seed $seed) and rerun: the same database"
