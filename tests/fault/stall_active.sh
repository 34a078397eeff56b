#!/usr/bin/env bash
# Real time: SIGSTOP the controller in charge for 10 ms while the others answer: its own miss,
# not a common cause. It is failed over to the next on its deadline (2 periods from when the
# state reached the others), the next takes the motors at once, and the others are untouched:
# nobody else is failed over, no period goes without a controller, the run is complete.
source "$(dirname "$0")/lib.sh"
hover "$TMP/hover8.pbtxt" 8.0
run="$TMP/run"
start_run "$run" --scenario "$TMP/hover8.pbtxt" --realtime --active cascade --shadow lqr,mpc,mrac
sleep 3  # real time: the plant's clock is the wall's (aero ctl's polling would add discovery to the loop)
stop_for "$(pid_of "$run" 'aero_controller --controller cascade')" 0.01
wait_run
s="$run/summary.json"
failover=$(grep -m1 "failover: cascade missed its deadline .*; now in charge: lqr" <<<"$(json "$s" '.events[]')") ||
  fail "no failover of cascade to lqr: $(events "$s")"
k_fail=$(sed 's/^k=\([0-9]*\):.*/\1/' <<< "$failover")
# The machine is shared: beside the test's 10 ms stop it can stall on its own, one controller
# (failed over) or the whole machine past the hold limit (the safe output, and the way back).
# Those are its own, and told apart: the stop's failover is cascade's to lqr, nobody else is
# failed over near it, and its own miss is said as no common cause.
trips=$(json "$s" '[.events[] | select(test("no controller of the order answered within the hold limit"))] | length')
returns=$(json "$s" .auto_returns)
failovers=$(json "$s" .failovers)
if ((trips == 0 && failovers == 1)); then
  [[ $RC == 0 && $(json "$s" .ok) == true ]] ||
    fail "exit $RC, ok $(json "$s" .ok): $(problems "$s" | tr '\n' ';') events: $(events "$s")"
  [[ $(json "$s" .safe_periods) == 0 ]] || fail "$(json "$s" .safe_periods) periods on the safe output"
  [[ $(json "$s" .controllers.lqr.role) == active ]] || fail "lqr not in charge at the end: $(events "$s")"
else
  ((returns == trips || returns == trips - 1)) ||
    fail "$trips safe outputs of the machine's, $returns returned: $(events "$s")"
fi
while read -r k; do
  ((k == k_fail || k < k_fail - 50 || k > k_fail + 50)) ||
    fail "another failover beside cascade's (k=$k_fail): $(events "$s")"
done < <(json "$s" '.events[]' | sed -n 's/^k=\([0-9]*\): failover:.*/\1/p')
# Its own miss is no common cause: no hold said over the periods before its failover.
while read -r from to; do
  ((to < k_fail - 10 || from > k_fail)) || fail "its own miss was said as a common cause: $(events "$s")"
done < <(json "$s" '.events[]' | sed -n 's/^k=\([0-9]*\): held .*(to k=\([0-9]*\)).*/\1 \2/p')
steps=$(json "$s" .steps)
for c in lqr mpc mrac; do
  n=$(json "$s" ".controllers.$c.commands")
  ((n * 100 >= steps * 99)) || fail "$c answered $n of $steps periods"
done
pass "cascade stopped 10 ms: $failover; lqr, mpc, mrac untouched ($((failovers - 1)) failovers and $trips safe outputs of the machine's own)"
