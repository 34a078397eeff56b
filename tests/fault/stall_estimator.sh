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
# The machine is shared: a stall of its own past the hold limit (this VM's wake-up latency has
# reached 26 ms idle) gives the safe output, and the way back, beside what the test does. The
# test's 10 ms stop is held; every safe output is the machine's, and returned.
safe=$(json "$s" .safe_periods)
returns=$(json "$s" .auto_returns)
trips=$(json "$s" '[.events[] | select(test("no controller of the order answered within the hold limit"))] | length')
if ((trips == 0)); then
  [[ $RC == 0 && $(json "$s" .ok) == true && $safe == 0 ]] ||
    fail "exit $RC, ok $(json "$s" .ok): $(problems "$s" | tr '\n' ';') events: $(events "$s")"
else
  ((returns == trips || returns == trips - 1)) && [[ $RC == 1 ]] ||
    fail "$trips safe outputs of the machine's, $returns returned, exit $RC: $(events "$s")"
fi
[[ $(json "$s" .failovers) == 0 ]] || fail "failovers: $(events "$s")"
has_event "$s" "a common cause, the estimator stalled; nobody failed over" ||
  fail "no hold for the stopped estimator: $(events "$s")"
held=$(grep -m1 "a common cause, the estimator stalled; nobody failed over" <<<"$(json "$s" '.events[]')")
[[ $(json "$s" '.hold_causes["the estimator stalled"] // 0') -ge 1 ]] || fail "hold causes: $(json "$s" .hold_causes)"
awk -v ms="$(json "$s" .longest_hold_ms)" 'BEGIN { exit !(ms > 0 && ms <= 20) }' ||
  fail "longest hold $(json "$s" .longest_hold_ms) ms, the limit is 20"
[[ $(json "$s" .controllers.cascade.periods_in_charge) == $(($(json "$s" .steps) - safe)) ]] ||
  fail "cascade lost the motors: $(events "$s")"
pass "estimator stopped 10 ms: $held; longest hold $(json "$s" .longest_hold_ms) ms, 0 failovers ($trips safe outputs of the machine's own)"
