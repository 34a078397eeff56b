#!/usr/bin/env bash
# The self-tuning LQR over DDS on linear Test 2 (the damaged B of Eq. 160), in
# lockstep with the AERO's sensors and the Kalman filter: it answers as two ids from one
# process, identifies B, hands the motors from its first slot to its re-designed second one
# exactly once through the plant's select path (an event in the summary), and the run is the
# in-process run to 1e-9: the background design does not make lockstep depend on timing.
source "$(dirname "$0")/lib.sh"
args=(--plant linear_damaged --sensors aero --estimator kalman)
aero_run "${args[@]}" --controller lqr_self_tuning --out "$TMP/run" > "$TMP/table.txt" \
  || { cat "$TMP/run/logs/"*.log >&2; fail "DDS run failed"; }
s="$TMP/run/summary.json"
[[ $(json "$s" .ok) == true ]] || fail "run not ok: $(problems "$s")"
[[ $(json "$s" '.controllers["stlqr-a"].commands') == 40000 &&
   $(json "$s" '.controllers["stlqr-b"].commands') == 40000 ]] ||
  fail "both slots answer every period: $(jq -c .controllers "$s")"
hand_overs=$(json "$s" '[.events[] | select(test("stlqr-a handed the motors to stlqr-b"))] | length')
[[ $hand_overs == 1 && $(json "$s" '.events | length') == 1 ]] ||
  fail "one hand-over and nothing else: $(events "$s")"
[[ $(json "$s" '.controllers["stlqr-b"].role') == active ]] || fail "stlqr-b not in charge at the end"
grep -q "self-tuning: promoted: predicted PI" "$TMP/run/logs/controller-stlqr.log" ||
  fail "the controller's log does not say why it promoted"
dds_pi=$(json "$s" '.controllers["stlqr-b"].pi')
ref_pi=$("$AERO_BUILD_DIR/tools/cli/aero_simulate" "${args[@]}" --controller lqr_self_tuning \
         --json | jq -r .pi)
awk -v a="$dds_pi" -v b="$ref_pi" 'BEGIN { d = a - b; if (d < 0) d = -d;
  exit !(b > 0 && d / b <= 1e-9) }' || fail "PI over DDS $dds_pi vs in-process $ref_pi"
# The fixed LQR on the same case, for the note: the self-tuning one must beat it.
fixed_pi=$("$AERO_BUILD_DIR/tools/cli/aero_simulate" "${args[@]}" --controller lqr --json | jq -r .pi)
awk -v a="$dds_pi" -v b="$fixed_pi" 'BEGIN { exit !(a < 0.97 * b) }' ||
  fail "self-tuning $dds_pi is not 3 % below the fixed LQR's $fixed_pi"
pass "linear Test 2: one hand-over ($(events "$s")), PI $dds_pi over DDS = in-process $ref_pi (fixed LQR $fixed_pi)"
