#!/usr/bin/env bash
# Every JSON the real tools write holds to its published schema (common/config/*.proto, read by
# the output kit's strict reader): a run's summary.json and latency.json over DDS, sysid's
# report.json on the real AERO's records, table.json, the core of bench.json, the --json of
# simulate, design and bound. A number that could not be computed is null, never "nan" or a
# string, and the reader refuses a file that breaks its schema.
source "$(dirname "$0")/lib.sh"
CLI="$AERO_BUILD_DIR/tools/cli"
check() {  # SCHEMA FILE...
  "$CLI/aero_json_check" "$@" > "$TMP/check.txt" 2>&1 || fail "$(cat "$TMP/check.txt")"
}
no_nan() {  # FILE: no non-finite number spelled as a word or a string
  ! grep -qiE '(^|[^a-z_])(-?nan|-?inf(inity)?)([^a-z_]|$)' "$1" || fail "$1 spells a non-finite number: $(grep -oiE '.{30}(nan|inf).{10}' "$1" | head -n 3)"
}

# A run over DDS: summary.json and latency.json. Nobody shadows cascade, so its predicted index
# cannot be computed: null.
aero_run --scenario short --plant nonlinear --shadow lqr --out "$TMP/run" > "$TMP/run.txt" 2>&1 \
  || fail "run failed: $(tail -n 12 "$TMP/run.txt")"
check summary "$TMP/run/summary.json"
check latency "$TMP/run/latency.json"
no_nan "$TMP/run/summary.json"
[[ $(jq '.controllers.cascade.predicted_pi == null and .controllers.cascade.cmd_rms_diff == null' "$TMP/run/summary.json") == true ]] \
  || fail "cascade in charge has a shadow's numbers: $(jq -c .controllers.cascade "$TMP/run/summary.json")"
[[ $(jq '.controllers.lqr.predicted_pi | type' "$TMP/run/summary.json") == '"number"' ]] \
  || fail "lqr's predicted index: $(jq -c .controllers.lqr "$TMP/run/summary.json")"
[[ $(jq '[.steps, .lost_samples, .repeats, .samples.sensors] | map(type) | unique' "$TMP/run/summary.json") == '[
  "number"
]' ]] || fail "counts are not numbers: $(jq -c '[.steps, .lost_samples, .repeats]' "$TMP/run/summary.json")"
[[ $(jq '.hops_us.periods | type' "$TMP/run/latency.json") == '"number"' ]] || fail "latency.json: $(cat "$TMP/run/latency.json")"

# The reader refuses what breaks a schema: a count as a string (what json_util wrote), an
# unknown field, a "nan".
jq '.steps = (.steps | tostring)' "$TMP/run/summary.json" > "$TMP/bad1.json"
jq '.bogus = 1' "$TMP/run/summary.json" > "$TMP/bad2.json"
jq '.wall_s = "NaN"' "$TMP/run/summary.json" > "$TMP/bad3.json"
refused() {  # FILE MESSAGE
  local rc=0
  "$CLI/aero_json_check" summary "$1" > "$TMP/bad.txt" 2>&1 || rc=$?
  [[ $rc == 1 ]] && grep -q "$2" "$TMP/bad.txt" || fail "$1: exit $rc: $(cat "$TMP/bad.txt")"
}
refused "$TMP/bad1.json" 'steps: a non-negative integer, got string'
refused "$TMP/bad2.json" 'bogus: no such field'
refused "$TMP/bad3.json" 'wall_s: a number or null, got string'

# The in-process tools' --json.
"$CLI/aero_simulate" --scenario short --plant nonlinear --controller cascade --json > "$TMP/sim.json"
check simulate "$TMP/sim.json"
for c in cascade lqr mpc mrac; do
  "$CLI/aero_design" "$c" --json > "$TMP/design_$c.json" || fail "design $c"
  check design "$TMP/design_$c.json"
  no_nan "$TMP/design_$c.json"
done
[[ $(jq '.lqr.k.rows * .lqr.k.cols == (.lqr.k.row_major | length)' "$TMP/design_lqr.json") == true ]] \
  || fail "lqr's K: $(jq -c .lqr.k "$TMP/design_lqr.json")"
"$CLI/aero_bound" --plant linear --scenario short --anchor cascade --json > "$TMP/bound.json" 2>/dev/null \
  || fail "bound failed"
check bound "$TMP/bound.json"
[[ $(jq '.seed_plant' "$TMP/bound.json") == null ]] || fail "bound without a seed plant names one"

# table.json without bounds: every bound and every ratio to it is null.
"$CLI/aero_table" --controllers cascade,lqr --cases linear_test1 --no-bound --no-plots \
  --out "$TMP/table" > /dev/null 2>"$TMP/table.err" || fail "table failed: $(tail -n 3 "$TMP/table.err")"
check table "$TMP/table/table.json"
no_nan "$TMP/table/table.json"
[[ $(jq '[.bounds[] | .performance_index] | all(. == null)' "$TMP/table/table.json") == true ]] \
  || fail "a bound with --no-bound: $(jq -c .bounds "$TMP/table/table.json")"
[[ $(jq '[.cells[] | .ratio_to_bound == null and (.performance_index | type) == "number"] | all' "$TMP/table/table.json") == true ]] \
  || fail "cells: $(jq -c .cells "$TMP/table/table.json")"

# sysid on the real AERO's records.
DATA="$ROOT/data/real-aero"
"$CLI/aero_sysid" --record "$DATA/pitch_impulse.csv" --record "$DATA/yaw_impulse.csv" \
  --max-steps 1 --no-plots --out "$TMP/sysid" > "$TMP/sysid.txt" 2>&1 \
  || fail "sysid failed: $(tail -n 5 "$TMP/sysid.txt")"
check sysid_report "$TMP/sysid/report.json"
no_nan "$TMP/sysid/report.json"
[[ $(jq '.records | length' "$TMP/sysid/report.json") == 2 ]] || fail "report.json records"

# The bench's core, without its identification part (null then).
"$CLI/aero_bench_core" --no-sysid --out "$TMP/core.json" 2> "$TMP/core.err" \
  || fail "bench core failed: $(tail -n 3 "$TMP/core.err")"
check bench_core "$TMP/core.json"
no_nan "$TMP/core.json"
[[ $(jq '.sysid == null and .sysid_generate_s == null and (.controller_step_us.mpc.samples | type) == "number"' "$TMP/core.json") == true ]] \
  || fail "core.json: $(jq -c '{sysid, sysid_generate_s, mpc: .controller_step_us.mpc}' "$TMP/core.json")"
# The plan the launcher reads: a run's, an identity's grant, a lab's identities. What a role
# does not have (the plant's id, the recorder's command partition) is null.
"$CLI/aero_plan" run --shadow lqr > "$TMP/plan.json" || fail "aero_plan run failed"
check plan "$TMP/plan.json"
[[ $(jq '[.processes[] | select(.role == "plant")][0].id == null and .secure == null' "$TMP/plan.json") == true ]] \
  || fail "plan: $(jq -c '{secure, plant: [.processes[] | select(.role == "plant")]}' "$TMP/plan.json")"
"$CLI/aero_plan" grant recorder > "$TMP/grant.json" || fail "aero_plan grant failed"
check plan_grant "$TMP/grant.json"
"$CLI/aero_plan" lab > "$TMP/lab.json" || fail "aero_plan lab failed"
check plan_lab "$TMP/lab.json"
pass "summary, latency, simulate, design, bound, table, sysid report, bench core and the plan hold to their schemas; what could not be computed is null"
