#!/usr/bin/env bash
# Prints a campaign database's contents without what legitimately differs between two runs of
# the same campaign: wall times, dates, which worker ran a task. Two databases with the same
# results print the same text (tests/campaign: --jobs 2 against mpirun, killed against not).
set -euo pipefail
db=$1
sqlite3 -batch "$db" <<'SQL'
.mode list
SELECT 'runs', run_id, deviator_kpa, confining_kpa, frequency_hz, min_stress_kpa, cycles_planned, cycles_done, status,
       config_toml, config_fingerprint, code_version, campaign, sample_seed, ballast_height_m, plate_width_m, box_width_m,
       settings_json, error FROM runs ORDER BY run_id;
SELECT 'cycles', run_id, cycle, settlement_mm, broken_bond_fraction, ballast_compression_mm, axial_strain_pct,
       subgrade_settlement_mm, broken_bonds, peak_contact_force_n, mean_contact_force_n, plate_stress_max_kpa,
       plate_stress_min_kpa, input_work_j, energy_residual_rel, time_s, coupled_energy_residual_rel
       FROM cycles ORDER BY run_id, cycle;
SELECT 'hysteresis', * FROM hysteresis ORDER BY run_id, cycle, sample;
SELECT 'stages', run_id, stage, name, steps, sim_time_s, note FROM stages ORDER BY run_id, stage;
SELECT 'snapshots', * FROM snapshots ORDER BY run_id, cycle, kind;
SELECT 'campaigns', name, plan_toml, design, cases, code_version, status FROM campaigns ORDER BY name;
SELECT 'tasks', campaign, task_id, seq, kind, run_id, depends_on, point, sample_seed, params_json, config_toml, status,
       exit_code, error, cycles_done, cycles_planned FROM campaign_tasks ORDER BY campaign, seq;
SQL
