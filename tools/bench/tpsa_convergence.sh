#!/usr/bin/env bash
# Convergence of the coupled TPSA model's numerics: settlement and breakage at cycle N with the
# default steps per cycle, with twice as many, and without mass scaling (at the steps per cycle
# that makes scaling unnecessary), each as an ensemble. Usage:
#   [ENSEMBLE=n | SKINS="0.0003 0.0006 ..."] [JITTER=f] [JOBS=2] [SETTINGS="default double unscaled"]
#   tools/bench/tpsa_convergence.sh [TRACK.toml] [N]
# Default: the reduced model of the sim test (small sample prepared here), N = 20, ENSEMBLE=1.
# For the reference (docs/tpsa.md):
#   ENSEMBLE=12 tools/bench/tpsa_convergence.sh offline/examples/tpsa_track_elastic.toml 100
#
# Why ensembles: the neighbour-list skin leaves the physics alone but changes the summation order,
# the rebuild times and so every grain collapse's timing; one run's settlement at N = 20 moves by
# about 25 % (s.d.) with it on the reference model, more than the settings differ (docs/tpsa.md).
# ENSEMBLE=n runs each setting once per skin, n skins from 0.67 to 2.2 times the automatic one
# (SKINS: the skins themselves, m). Each setting is a `campaign` (a grid over numerics.skin, or with
# JITTER a hypercube over the skin and the steps per cycle), so the
# runs go JOBS at a time, one thread each, into one results database; rerun to resume.
# Printed: each setting's mean and standard deviation (with, averaged from cycle 2 on, the peak
# contact force and the plate's push at peak and trough: where an inertial bias shows), and against
# each finer ensemble (doubled steps, unscaled) the difference of the means with its standard
# error: unpaired, sqrt(s1^2/n1 + s2^2/n2), and paired by skin (every setting runs the same skins:
# the mean of the per-skin differences and its standard error s_d/sqrt(n)). SETTINGS: the
# settings to run (a subset of "default double unscaled"; the unscaled is the costliest, ~5x the
# default's time). JITTER=f (for example 0.02): each run's skin and steps per cycle drawn from a
# Latin hypercube, the steps over f of the setting's, centred on it (the unscaled setting's from
# it upwards: it is at its stable limit over 0.8). Without mass scaling the skin alone
# changes only the summation order and the rebuild times, and over a few cycles runs of one dt
# then stay alike: on the reduced model at N = 5, 24 skins at one dt gave a standard error of
# 1 %, while dt 1-4 % apart moved the mean by up to 28 % (docs/tpsa.md). A run starts afresh (OUT
# is emptied) unless RESUME=1, which goes on with the campaigns of the same arguments. REPORT=1
# runs nothing: it prints the report of the runs finished so far in OUT (while the campaigns run,
# or after they were stopped).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
exe=${TS_EXE:-$root/build/offline/cli/tracksettle-offline}
cycles=${2:-20}
jobs=${JOBS:-2}
settings=${SETTINGS:-default double unscaled}
for c in $settings; do
  case $c in default | double | unscaled) ;; *) echo "SETTINGS: \"$c\": expected default, double or unscaled" >&2; exit 2 ;; esac
done
ensemble=${ENSEMBLE:-1}
jitter=${JITTER:-0}
awk -v j="$jitter" 'BEGIN { exit !(j + 0 == j && j >= 0 && j <= 0.2) }' || { echo "JITTER=$jitter: expected a fraction in [0, 0.2] (0.02: steps per cycle spread over 2 % about the setting's)" >&2; exit 2; }
jitter=$(awk -v j="$jitter" 'BEGIN { printf "%g", j + 0 }')  # 0.0, 0e0: off
if [ "$jitter" != 0 ]; then
  [ -z "${SKINS:-}" ] || { echo "JITTER draws the skins from the range the probe gives; it cannot be combined with SKINS" >&2; exit 2; }
  [ "$ensemble" -gt 1 ] || { echo "JITTER needs ENSEMBLE > 1" >&2; exit 2; }
fi
out=${OUT:-$root/out/bench/tpsa_convergence}
# Emptied for a fresh start only when it is this bench's own directory (or empty).
report_only=${REPORT:-0}
if [ "$report_only" = 1 ]; then
  [ -f "$out/convergence.sqlite" ] || { echo "REPORT=1: $out/convergence.sqlite: no runs to report" >&2; exit 2; }
  # The cycle the campaigns ran to, from their plans (not the command line's N, which may be left out).
  planned=$(sed -n 's/^cycles = \([0-9]*\)$/\1/p' "$out"/plan_*.toml 2> /dev/null | sort -u)
  [ "$(echo "$planned" | wc -w)" = 1 ] || { echo "REPORT=1: $out/plan_*.toml: expected one cycle count, found \"$planned\"" >&2; exit 2; }
  cycles=$planned
fi
if [ "${RESUME:-0}" != 1 ] && [ "$report_only" != 1 ] && [ -d "$out" ] && [ -n "$(ls -A "$out")" ]; then
  [ -f "$out/convergence.sqlite" ] || [ -f "$out/base.toml" ] || [ -f "$out/track_default.toml" ] ||
    { echo "OUT=$out: not empty and not a tpsa_convergence directory; give another" >&2; exit 2; }
  rm -rf "$out"
fi
mkdir -p "$out"
out=$(cd "$out" && pwd)
db=$out/convergence.sqlite
if [ "$report_only" != 1 ]; then
if [ -n "${1:-}" ]; then
  src=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
else
  [ -f "$out/sample/sample.toml" ] ||
    "$exe" sample --config "$root/offline/examples/small_sample.toml" --out "$out/sample" --quiet --no-vtk > /dev/null
  sed -e 's/^snapshots = .*/snapshots = []/' -e 's/^hysteresis = .*/hysteresis = [1]/' -e 's/^\[output\]/[output]\nvtk = false/' \
    -e "s#^sample = .*#sample = \"$out/sample/sample.toml\"#" "$root/offline/examples/reduced_track.toml" > "$out/base.toml"
  src=$out/base.toml
fi
# The cases' configs live in $out: the sample path becomes absolute; no pictures or VTK.
sample=$(sed -n 's/^sample *= *"\(.*\)".*/\1/p' "$src" | head -1)
case $sample in /*) ;; *) sample=$(cd "$(dirname "$src")" && cd "$(dirname "$sample")" && pwd)/$(basename "$sample") ;; esac
spc=$(sed -n 's/^steps_per_cycle *= *\([0-9]*\).*/\1/p' "$src"); spc=${spc:-2000}
variant() {  # name, steps per cycle, mass scaling
  local f=$out/track_$1.toml
  sed -e "s#^sample *=.*#sample = \"$sample\"#" -e "/^steps_per_cycle *=/d" -e "/^mass_scaling *=/d" -e "/^skin *=/d" \
      -e '/^snapshots *=/d' -e '/^hysteresis *=/d' -e '/^vtk *=/d' \
      -e "s/^\[numerics\]/[numerics]\nsteps_per_cycle = $2\nmass_scaling = $3/" \
      -e 's/^\[output\]/[output]\nsnapshots = []\nhysteresis = [1]\nvtk = false/' "$src" > "$f"
  grep -q '^\[numerics\]' "$f" || printf '[numerics]\nsteps_per_cycle = %s\nmass_scaling = %s\n' "$2" "$3" >> "$f"
  grep -q '^\[output\]' "$f" || printf '[output]\nsnapshots = []\nhysteresis = [1]\nvtk = false\n' >> "$f"
}
probe() {  # config, skin, dir: a one-cycle run (or its refusal) in dir
  local cfg=$out/probe.toml
  sed "s/^\[numerics\]/[numerics]\nskin = $2/" "$1" > "$cfg"
  rm -rf "$3"
  "$exe" sim --config "$cfg" --out "$3" --cycles 1 --quiet > "$3.txt" 2>&1
}
variant default "$spc" true
# The skins: given, or spread about the automatic one (a one-cycle probe reads it).
if [ -n "${SKINS:-}" ]; then
  skins=$(echo "$SKINS" | tr ',' ' ')
elif [ "$ensemble" -le 1 ]; then
  skins=0
else
  probe "$out/track_default.toml" 0 "$out/probe_default" || { echo "probe failed: $(tail -2 "$out/probe_default.txt")" >&2; exit 1; }
  auto=$(sed -n 's/.*"skin_m": \([0-9.e+-]*\).*/\1/p' "$out/probe_default/run.json")
  [ -n "$auto" ] || { echo "$out/probe_default/run.json: no skin_m (an older tracksettle-offline?)" >&2; exit 1; }
  skins=$(awk -v a="$auto" -v n="$ensemble" 'BEGIN { for (k = 0; k < n; ++k) printf "%.4g ", a * (0.67 + 1.53 * k / (n - 1)) }')
fi
variant double "$((2 * spc))" true
# Without scaling: the steps per cycle the DEM's stable step needs at the largest skin (which
# lists the most pairs, so the smallest step), read from the refusal's own message, over 0.8 (the
# scaled runs' safety: dt at 0.8 of the stable estimate). An automatic skin (0) is taken as the
# largest given one or, with none, the probe's.
largest=$(printf '%s\n' $skins | sort -g | tail -1)
if [ "$largest" = 0 ] || awk -v l="$largest" 'BEGIN { exit !(l + 0 == 0) }'; then
  [ -f "$out/probe_default/run.json" ] || probe "$out/track_default.toml" 0 "$out/probe_default" || true
  largest=$(sed -n 's/.*"skin_m": \([0-9.e+-]*\).*/\1/p' "$out/probe_default/run.json" 2> /dev/null)
  largest=${largest:-0}
fi
ms=1; [ -f "$out/probe_default/run.json" ] && ms=$(sed -n 's/.*"mass_scale": \([0-9.e+-]*\).*/\1/p' "$out/probe_default/run.json")
need=$(awk -v s="$spc" -v m="$ms" 'BEGIN { printf "%d", s * sqrt(m) * 1.1 + 1 }')
variant unscaled "$need" false
if [[ " $settings " == *" unscaled "* ]] && ! probe "$out/track_unscaled.toml" "$largest" "$out/probe_unscaled"; then
  need=$(sed -n 's/.*raise it to at least \([0-9]*\).*/\1/p' "$out/probe_unscaled.txt" | head -1)
  [ -n "$need" ] || { echo "unscaled probe failed: $(tail -2 "$out/probe_unscaled.txt")" >&2; exit 1; }
  need=$(awk -v n="$need" 'BEGIN { printf "%d", n / 0.8 + 1 }')
  variant unscaled "$need" false
fi
values=$(printf '%s\n' $skins | paste -sd, -)
for c in $settings; do
  if [ "$jitter" != 0 ]; then
    # Jittered: a Latin hypercube of ENSEMBLE points over the skins' range and steps per cycle
    # spread over JITTER of the setting's, centred on it, but for the unscaled setting upwards
    # from it (its steps are the stable limit over 0.8); the same seed, so every setting has the
    # same skins and the same relative jitter: pairs by skin still pair.
    base=$(sed -n 's/^steps_per_cycle = \([0-9]*\)$/\1/p' "$out/track_$c.toml" | head -1)
    lo_share=0.5; [ "$c" = unscaled ] && lo_share=0
    lo=$(awk -v b="$base" -v j="$jitter" -v l="$lo_share" 'BEGIN { printf "%d", b - int(b * j * l + 0.5) }')
    hi=$(awk -v b="$base" -v j="$jitter" -v l="$lo_share" 'BEGIN { d = int(b * j * (1 - l) + 0.5); if (d < 1) d = 1; printf "%d", b + d }')
    smin=$(printf '%s\n' $skins | sort -g | head -1); smax=$(printf '%s\n' $skins | sort -g | tail -1)
    design="design = \"lhs\"
points = $ensemble
seed = 1
[[vary]]
key = \"numerics.skin\"
min = $smin
max = $smax
[[vary]]
key = \"numerics.steps_per_cycle\"
min = $lo
max = $hi"
  else
    design="design = \"grid\"
[[vary]]
key = \"numerics.skin\"
values = [$values]"
  fi
  cat > "$out/plan_$c.toml" <<EOF
name = "conv_$c"
track = "track_$c.toml"
cycles = $cycles
threads = 1
checkpoint_every = $(( cycles > 50 ? 50 : cycles ))
$design
EOF
  echo "$c: $(printf '%s\n' $skins | wc -l) run(s) of $cycles cycles, $jobs at a time" >&2
  "$exe" campaign --plan "$out/plan_$c.toml" --db "$db" --jobs "$jobs" --quiet > "$out/campaign_$c.txt" 2>&1 ||
    echo "conv_$c: $(tail -3 "$out/campaign_$c.txt")" >&2
done
fi
# One row per run at cycle N, then per setting mean and s.d., and each against the unscaled.
sqlite3 -csv -header "$db" "
  SELECT substr(r.campaign, 6) AS setting, json_extract(t.params_json, '\$.\"numerics.skin\"') AS skin_m,
         json_extract(r.settings_json, '\$.steps_per_cycle') AS steps_per_cycle,
         json_extract(r.settings_json, '\$.mass_scale') AS mass_scale, c.settlement_mm, c.broken_bond_fraction,
         round(r.wall_s, 1) AS wall_s, c.axial_strain_pct,
         (SELECT round(avg(k.peak_contact_force_n), 1) FROM cycles k WHERE k.run_id = r.run_id AND k.cycle >= 2) AS peak_force_n,
         (SELECT round(avg(k.plate_stress_max_kpa), 1) FROM cycles k WHERE k.run_id = r.run_id AND k.cycle >= 2) AS plate_max_kpa,
         (SELECT round(avg(k.plate_stress_min_kpa), 1) FROM cycles k WHERE k.run_id = r.run_id AND k.cycle >= 2) AS plate_min_kpa
  FROM runs r JOIN cycles c ON c.run_id = r.run_id AND c.cycle = $cycles
  JOIN campaign_tasks t ON t.campaign = r.campaign AND t.run_id = r.run_id
  WHERE r.campaign IN ('conv_default', 'conv_double', 'conv_unscaled') AND r.status = 'finished'
  ORDER BY r.campaign, skin_m" > "$out/convergence.csv"
column -s, -t "$out/convergence.csv"
# Planned against finished runs per setting: a run that failed or did not finish is not in the
# ensemble, and is named here.
sqlite3 "$db" "SELECT r.run_id || ': ' || r.status || coalesce(' (' || nullif(r.error, '') || ')', '') FROM runs r
  WHERE r.campaign IN ('conv_default', 'conv_double', 'conv_unscaled') AND r.status != 'finished'" | sed 's/^/not in the ensemble: /' >&2
awk -F, 'NR > 1 { n[$1]++; s[$1] += $5; q[$1] += $5 * $5; b[$1] += $6; bq[$1] += $6 * $6; pf[$1] += $9; px[$1] += $10; pn[$1] += $11
    run[$1, $2] = $5; brk[$1, $2] = $6; skin[$2] = 1 }
  END {
    k = split("default double unscaled", order, " ")
    for (i = 1; i <= k; ++i) { c = order[i]; if (!(c in n)) continue
      m[c] = s[c] / n[c]; v[c] = n[c] > 1 ? (q[c] - n[c] * m[c] * m[c]) / (n[c] - 1) : 0; if (v[c] < 0) v[c] = 0
      mb[c] = b[c] / n[c]; vb[c] = n[c] > 1 ? (bq[c] - n[c] * mb[c] * mb[c]) / (n[c] - 1) : 0; if (vb[c] < 0) vb[c] = 0
      printf "%s: %d run(s), settlement %.3f +- %.3f mm (s.d.), broken bonds %.2f +- %.2f %%; from cycle 2 on, peak contact force %.0f N/m, plate push %.1f / %.1f kPa\n",
        c, n[c], m[c], sqrt(v[c]), 100 * mb[c], 100 * sqrt(vb[c]), pf[c] / n[c], px[c] / n[c], pn[c] / n[c] }
    # Each coarser setting against each finer one: default vs double, default and double vs unscaled.
    split("default:double default:unscaled double:unscaled", pairs, " ")
    for (i = 1; i <= 3; ++i) { split(pairs[i], pq, ":"); c = pq[1]; f = pq[2]; if (!(c in n) || !(f in n)) continue
      if (!(m[f] > 0)) { printf "%s vs %s: the finer mean settlement is %g: no relative difference\n", c, f, m[f]; continue }
      se = sqrt(v[c] / n[c] + v[f] / n[f]); seb = sqrt(vb[c] / n[c] + vb[f] / n[f])
      printf "%s vs %s: settlement %+.1f %%", c, f, 100 * (m[c] - m[f]) / m[f]
      if (n[c] > 1 && n[f] > 1) printf " +- %.1f %% (standard error)", 100 * se / m[f]
      printf ", breakage %+.1f %%", (mb[f] > 0 ? 100 * (mb[c] - mb[f]) / mb[f] : 0)
      if (n[c] > 1 && n[f] > 1 && mb[f] > 0) printf " +- %.1f %%", 100 * seb / mb[f]
      # Paired by skin: the runs of both settings at one skin start from the same state.
      np = 0; sd = 0; sdq = 0; sbd = 0; sbdq = 0
      for (k in skin) if (((c, k) in run) && ((f, k) in run)) {
        d = run[c, k] - run[f, k]; e = brk[c, k] - brk[f, k]; np++; sd += d; sdq += d * d; sbd += e; sbdq += e * e }
      if (np > 1) {
        md = sd / np; vd = (sdq - np * md * md) / (np - 1); if (vd < 0) vd = 0
        mbd = sbd / np; vbd = (sbdq - np * mbd * mbd) / (np - 1); if (vbd < 0) vbd = 0
        printf "; paired by skin (%d pairs): settlement %+.1f +- %.1f %%", np, 100 * md / m[f], 100 * sqrt(vd / np) / m[f]
        if (mb[f] > 0) printf ", breakage %+.1f +- %.1f %%", 100 * mbd / mb[f], 100 * sqrt(vbd / np) / mb[f] }
      printf "\n" } }' "$out/convergence.csv"
echo "(goal: the default within 5 % of the finer settings; runs in $out/convergence.csv, $db)"
