#!/usr/bin/env bash
# Real time: SIGSTOP the estimator for 10 ms. Every controller misses at once: a common cause,
# not a failure of the one in charge. The plant holds the last applied command (within the
# 20 ms hold limit), says the cause, fails over nobody; the run is complete.
source "$(dirname "$0")/lib.sh"
hover "$TMP/hover8.pbtxt" 8.0
run="$TMP/run"
start_run "$run" --scenario "$TMP/hover8.pbtxt" --realtime --active cascade --shadow lqr,mpc,mrac
sleep 3  # real time: the plant's clock is the wall's (aero ctl's polling would add discovery to the loop)
stop_for "$(pid_of "$run" aero_estimator)" 0.01
wait_run
s="$run/summary.json"
[[ $RC == 0 && $(json "$s" .ok) == true ]] ||
  fail "exit $RC, ok $(json "$s" .ok): $(problems "$s" | tr '\n' ';') events: $(events "$s")"
[[ $(json "$s" .failovers) == 0 ]] || fail "failovers: $(events "$s")"
held=$(json "$s" '.events[]' | grep "a common cause, the estimator stalled; nobody failed over") ||
  fail "no hold for the stopped estimator: $(events "$s")"
[[ $(json "$s" '.hold_causes["the estimator stalled"] // 0') -ge 1 ]] || fail "hold causes: $(json "$s" .hold_causes)"
awk -v ms="$(json "$s" .longest_hold_ms)" 'BEGIN { exit !(ms > 0 && ms <= 20) }' ||
  fail "longest hold $(json "$s" .longest_hold_ms) ms, the limit is 20"
[[ $(json "$s" .safe_periods) == 0 ]] || fail "$(json "$s" .safe_periods) periods on the safe output"
[[ $(json "$s" .controllers.cascade.periods_in_charge) == $(json "$s" .steps) ]] ||
  fail "cascade lost the motors: $(events "$s")"
pass "estimator stopped 10 ms: $(head -n1 <<< "$held"); longest hold $(json "$s" .longest_hold_ms) ms, 0 failovers"
