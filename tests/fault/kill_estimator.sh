#!/usr/bin/env bash
# Real time: kill -9 the estimator. The controllers lose their state, say so, and the plant
# goes to the safe output within two periods of the last command.
source "$(dirname "$0")/lib.sh"
start_run "$TMP/run" --scenario hover20 --realtime --active cascade --shadow lqr
sleep 3
kill -9 "$(pid_of "$TMP/run" aero_estimator)"
wait_run; rc=$RC
[[ $rc != 0 ]] || fail "a run that went safe must not exit 0"
s="$TMP/run/summary.json"
json "$s" '.events[]' | grep -q "no controller left, safe output" || fail "no safe output event"
export_applied "$TMP/run" "$TMP/applied.csv"
"$AERO_BUILD_DIR/tools/cli/aero_export" --log "$TMP/run/run.log" --out "$TMP/cmd.csv" --topic command
last_cmd=$(awk -F, 'NR > 1 { if ($2 > m) m = $2 } END { print m }' "$TMP/cmd.csv")  # column 2: k
first_safe=$(awk -F, -v c="$last_cmd" 'NR > 1 && $6 == 1 && $2 > c { print $2; exit }' "$TMP/applied.csv")
[[ -n "$first_safe" ]] || fail "no safe period after the last command ($last_cmd)"
gap=$((first_safe - last_cmd))
((gap <= 2)) || fail "safe output $gap periods after the last command (>2)"
grep -q "no state from the estimator" "$TMP/run/logs/controller-cascade.log" \
  || fail "the controller did not say the state stopped"
pass "estimator killed: safe output $gap period(s) after the last command (k=$last_cmd)"
