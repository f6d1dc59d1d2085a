#!/usr/bin/env bash
# tracksettle-offline campaign on the reduced model (offline/examples/reduced_track.toml, the
# small sample prepared per seed): a 3 x 2 grid x 2 sample seeds, one load level invalid.
# Checks: samples prepared once per seed and shared; each case's rows in the campaign database
# equal to the case's own sim database; the invalid cases fail alone with their message stored;
# a rerun resumes (nothing re-run); fit --db --campaign fits and stores a calibration naming the
# campaign; a changed plan, bad plans and options exit 2 naming the key.
set -uo pipefail
exe=$1; dir=$2
here=$(cd "$(dirname "$0")" && pwd)
examples=$(cd "$here/../../offline/examples" && pwd)
rm -rf "$dir"; mkdir -p "$dir"; cd "$dir"
fail() { echo "FAIL: $*"; exit 1; }
export OMP_NUM_THREADS=1
cp "$examples/reduced_track.toml" track.toml
cp "$examples/small_sample.toml" sample.toml
# Stress 5 kPa is below the track's stress_min (10 kPa): sim refuses those cases (exit 2).
cat > plan.toml <<'TOML'
name = "tiny"
track = "track.toml"
sample = "sample.toml"
seeds = [1, 3]
cycles = 6
design = "grid"
checkpoint_every = 2
[[vary]]
key = "load.stress_max"
values = [230e3, 420e3, 5e3]
[[vary]]
key = "load.confinement"
min = 10e3
max = 30e3
levels = 2
TOML
"$exe" campaign --plan plan.toml --db a.sqlite --jobs 2 --quiet > a.txt 2> a.err
rc=$?
[ $rc = 1 ] || { cat a.txt a.err; fail "campaign exit $rc, expected 1 (the invalid cases failed)"; }
q() { sqlite3 a.sqlite "$1"; }
[ "$(q "SELECT count(*) FROM campaign_tasks WHERE kind = 'case'")" = 12 ] || fail "12 cases expected"
[ "$(q "SELECT count(*) FROM campaign_tasks WHERE kind = 'sample' AND status = 'finished'")" = 2 ] || fail "2 samples, finished"
[ "$(ls tiny/samples | grep -c '^seed-[0-9]*$')" = 2 ] || fail "one sample directory per seed"
[ "$(q "SELECT count(*) FROM campaign_tasks WHERE status = 'finished' AND kind = 'case'")" = 8 ] || { cat a.txt; fail "8 cases finished"; }
bad=$(q "SELECT task_id || ':' || exit_code || ':' || error FROM campaign_tasks WHERE status = 'failed' ORDER BY seq")
[ "$(echo "$bad" | grep -c 'stress_max.*must exceed stress_min')" = 4 ] || { echo "$bad"; fail "the 4 invalid cases fail alone, with sim's message"; }
[ "$(echo "$bad" | grep -c ':2:')" = 4 ] || fail "the invalid cases' exit code (2) stored"
# Each case reads its seed's sample, and its run row names the campaign and the seed.
[ "$(q "SELECT count(*) FROM runs WHERE campaign = 'tiny' AND status = 'finished' AND sample_seed IN (1, 3)")" = 8 ] || fail "runs rows"
grep -q "sample = .../samples/seed-3/sample.toml." tiny/cases/c002.toml || fail "c002 (seed 3) does not read the seed-3 sample"
# The campaign database holds each case's rows exactly as its own sim database does.
for c in c001 c004 c007; do
  rid=$(q "SELECT run_id FROM campaign_tasks WHERE task_id = '$c'")
  for t in cycles hysteresis snapshots; do
    [ "$(q "SELECT * FROM $t WHERE run_id = '$rid' ORDER BY 2, 3")" = "$(sqlite3 tiny/cases/$c/results.sqlite "SELECT * FROM $t WHERE run_id = '$rid' ORDER BY 2, 3")" ] \
      || fail "$c: table $t differs from the case's own database"
  done
done
[ "$(q "SELECT count(*) FROM cycles WHERE run_id LIKE 'tiny.%'")" = 56 ] || fail "8 runs x 7 cycle rows"
# The grid's values reach the runs: deviator = stress_max - confinement (kPa).
[ "$(q "SELECT group_concat(deviator_kpa || '/' || confining_kpa, ' ') FROM (SELECT * FROM runs WHERE sample_seed = 1 ORDER BY run_id)")" = \
  "220.0/10.0 200.0/30.0 410.0/10.0 390.0/30.0" ] || fail "runs' load cases: $(q "SELECT deviator_kpa, confining_kpa FROM runs")"
# Rerun: it resumes, runs nothing, and the contents stay.
"$here/db_contents.sh" a.sqlite > before.txt
"$exe" campaign --plan plan.toml --db a.sqlite --jobs 2 > again.txt 2> again.err
grep -q "resuming campaign tiny: 14 of 14 tasks ended" again.err || { cat again.err; fail "a rerun does not resume"; }
grep -q "started" again.err && fail "a rerun of an ended campaign started tasks"
"$here/db_contents.sh" a.sqlite > after.txt
cmp -s before.txt after.txt || fail "a rerun changed the database"
# A changed plan is refused, naming the campaign; nothing is changed.
sed 's/cycles = 6/cycles = 7/' plan.toml > changed.toml
"$exe" campaign --plan changed.toml --db a.sqlite --quiet > /dev/null 2> changed.err; rc=$?
[ $rc = 2 ] && grep -q 'differs from the one campaign "tiny" began with' changed.err || { cat changed.err; fail "changed plan: exit $rc"; }
"$here/db_contents.sh" a.sqlite | cmp -s - before.txt || fail "a refused plan changed the database"
# fit --db --campaign: the joint fit over the campaign's finished runs, stored for the runtime.
# (The reduced model's 29 grains rearrange in its first cycles: a curve may dip by ~10 % of its
# small range, hence the looser monotone tolerance.)
"$exe" fit --db a.sqlite --campaign tiny --out fit --store runtime.sqlite --bootstrap 40 --ref-deviator-kpa 300 \
  --ref-confining-kpa 20 --monotone-tolerance 0.3 --quiet > fit.txt 2> fit.err; rc=$?
[ $rc = 0 ] || { cat fit.err; fail "fit --campaign exit $rc"; }
grep -q '"campaign": "tiny"' fit/record.json || fail "record.json does not name the campaign"
grep -q "replicates: 4 condition(s)" fit.txt || { cat fit.txt; fail "the 4 replicated conditions"; }
[ "$(sqlite3 runtime.sqlite "SELECT count(*) FROM calibration WHERE data LIKE '%campaign tiny%'")" = 1 ] || fail "calibration row naming the campaign"
"$exe" fit --db a.sqlite --campaign nosuch --out fit2 --quiet > /dev/null 2> nosuch.err; rc=$?
[ $rc = 2 ] && grep -q "no run of that campaign" nosuch.err || fail "fit --campaign nosuch: exit $rc"
# A sample that misses its targets (seed 2 of small_sample.toml: exit 4) fails at once with its
# cases; `keep_samples = true` added to the plan runs them again, and the rerun finishes them.
cat > keep.toml <<'TOML'
name = "keep"
track = "track.toml"
sample = "sample.toml"
seeds = [2]
cycles = 3
design = "grid"
[[vary]]
key = "load.stress_max"
values = [300e3, 420e3]
TOML
"$exe" campaign --plan keep.toml --db a.sqlite --quiet > keep1.txt 2>&1; rc=$?
[ $rc = 1 ] || { cat keep1.txt; fail "keep: exit $rc, expected 1"; }
[ "$(q "SELECT group_concat(task_id || ':' || status || ':' || attempts, ' ') FROM (SELECT * FROM campaign_tasks WHERE campaign = 'keep' ORDER BY seq)")" = \
  "sample-s2:failed:0 c001:failed:0 c002:failed:0" ] || fail "keep: the sample and its cases failed at once"
q "SELECT error FROM campaign_tasks WHERE task_id = 'sample-s2'" | grep -q "NOT PREPARED" || fail "keep: the sample's message"
printf 'keep_samples = true\n' | cat - keep.toml > keep2.toml
"$exe" campaign --plan keep2.toml --db a.sqlite --quiet > keep2.txt 2>&1 || { cat keep2.txt; fail "keep_samples rerun: exit $?"; }
[ "$(q "SELECT count(*) FROM campaign_tasks WHERE campaign = 'keep' AND status = 'finished'")" = 3 ] || fail "keep_samples: not finished"
# --status: read-only, every campaign of the database.
"$exe" campaign --db a.sqlite --status > status.txt || fail "--status exit $?"
grep -q "^campaign tiny (grid, 12 cases" status.txt && grep -q "^campaign keep " status.txt || { cat status.txt; fail "--status"; }
"$exe" campaign --db a.sqlite --status --name nosuch > /dev/null 2>&1; [ $? = 2 ] || fail "--status --name nosuch: not exit 2"

# Bad plans: exit 2, the message names the key; nothing is written.
check_bad() {  # KEY-TEXT TOML...
  local want=$1; shift
  printf '%s\n' "$@" > bad.toml
  "$exe" campaign --plan bad.toml --db bad.sqlite --quiet > /dev/null 2> bad.err; local rc=$?
  [ $rc = 2 ] && grep -q -- "$want" bad.err || { cat bad.err; fail "bad plan ($want): exit $rc"; }
  [ ! -e bad.sqlite ] || fail "a refused plan ($want) created the database"
}
check_bad "name" 'track = "track.toml"'
check_bad "name = \"a b\"" 'name = "a b"' 'track = "track.toml"'
check_bad "track = \"nosuch.toml\"" 'name = "x"' 'track = "nosuch.toml"'
check_bad "seeds" 'name = "x"' 'track = "track.toml"' 'seeds = [1]'
check_bad "seeds.*listed twice" 'name = "x"' 'track = "track.toml"' 'sample = "sample.toml"' 'seeds = [2, 2]'
check_bad "design" 'name = "x"' 'track = "track.toml"' 'design = "random"'
check_bad "max.*must exceed min" 'name = "x"' 'track = "track.toml"' '[[vary]]' 'key = "load.frequency"' 'min = 5' 'max = 5'
check_bad "levels.*applies to design" 'name = "x"' 'track = "track.toml"' '[[vary]]' 'key = "load.frequency"' 'min = 5' 'max = 9' 'levels = 3'
check_bad "expected TABLE.KEY" 'name = "x"' 'track = "track.toml"' '[[vary]]' 'key = "frequency"' 'values = [1]'
check_bad "varied twice" 'name = "x"' 'track = "track.toml"' '[[vary]]' 'key = "load.frequency"' 'values = [1]' '[[vary]]' 'key = "load.frequency"' 'values = [2]'
check_bad "nosuch" 'name = "x"' 'track = "track.toml"' 'nosuch = 1'
# A key every case's sim refuses (a typo) is the plan's error, found before anything is written.
check_bad "every case of the plan is refused.*stres_max" 'name = "x"' 'track = "track.toml"' '[[vary]]' 'key = "load.stres_max"' 'values = [1e5, 2e5]'
"$exe" campaign --help > help.txt || fail "--help exit $?"
grep -q -- "--jobs" help.txt || fail "--help lists no --jobs"
"$exe" campaign --plan plan.toml --db a.sqlite --nosuch > /dev/null 2>&1; [ $? = 2 ] || fail "unknown option: not exit 2"
echo "PASS campaign: 12 cases on 2 local workers (4 invalid, failed alone), samples once per seed, resume, fit --campaign, bad plans"
