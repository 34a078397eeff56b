#!/usr/bin/env bash
# Real time: SIGSTOP the estimator for 100 ms, past the 20 ms hold limit. The plant holds the
# last applied command 20 ms, then gives the safe output, failing over nobody and keeping the
# order; when the estimator runs again and cascade answers 50 periods in a row, the simulator
# hands it the motors again by itself, and says so. With --no-auto-return the safe output stays.
# cascade alone: what is shown is the way back, not who else could have taken over.
source "$(dirname "$0")/lib.sh"
hover "$TMP/hover8.pbtxt" 8.0

stall() {  # out, launcher options...
  local run="$1"; shift
  start_run "$run" --scenario "$TMP/hover8.pbtxt" --realtime --active cascade "$@"
  sleep 3  # real time: the plant's clock is the wall's (aero ctl's polling would add discovery to the loop)
  stop_for "$(pid_of "$run" aero_estimator)" 0.1
  wait_run
}

stall "$TMP/back"
s="$TMP/back/summary.json"
[[ $RC == 1 ]] || fail "periods on the safe output: the run must exit 1 (got $RC)"
# The machine is shared: a stall of its own past the hold limit gives the safe output too, and
# comes back the same way. What the test asserts holds for each: no hold longer than the limit,
# nobody failed over, every safe output returned (but one that began too near the end to), and
# the estimator's stop among them.
trips=$(json "$s" '[.events[] | select(test("held cascade.s last applied command for 10 periods .*: no controller of the order answered within the hold limit .*: safe output 0 V"))] | length')
((trips >= 1)) || fail "no hold that ran out: $(events "$s")"
has_event "$s" "auto-return: cascade answered in step after the safe output: in charge (the stall: the estimator stalled)" ||
  fail "no auto-return to cascade after the estimator's stall: $(events "$s")"
returns=$(json "$s" .auto_returns)
[[ $(json "$s" .failovers) == 0 ]] && ((returns == trips || returns == trips - 1)) ||
  fail "failovers $(json "$s" .failovers), auto-returns $returns of $trips safe outputs: $(events "$s")"
awk -v ms="$(json "$s" .longest_hold_ms)" 'BEGIN { exit !(ms == 20) }' ||
  fail "longest hold $(json "$s" .longest_hold_ms) ms, the limit is 20"
safe=$(json "$s" .safe_periods)
# 100 ms stopped: 20 held, about 40 periods with nothing to hand over, then 50 answers in a
# row; each other safe output at least the 50 answers.
((safe >= 60 + 50 * (returns - 1) && safe <= 400 * trips)) || fail "$safe periods on the safe output in $trips"
role=active; ((returns == trips)) || role=shadow
[[ $(json "$s" .controllers.cascade.role) == "$role" ]] || fail "cascade not $role at the end: $(events "$s")"
has_problem "$s" "periods on the safe output" || fail "problems: $(problems "$s")"
pass "estimator stopped 100 ms: 20 ms held, $safe periods safe, then cascade back in charge ($trips safe outputs in the run, $((trips - 1)) of the machine's own)"

stall "$TMP/stay" --no-auto-return
s="$TMP/stay/summary.json"
[[ $RC == 1 && $(json "$s" .auto_returns) == 0 && $(json "$s" .failovers) == 0 ]] ||
  fail "exit $RC, auto-returns $(json "$s" .auto_returns): $(events "$s")"
[[ $(json "$s" .controllers.cascade.role) == shadow ]] || fail "cascade in charge again: $(events "$s")"
export_applied "$TMP/stay" "$TMP/stay.csv"
first_safe=$(awk -F, 'NR > 1 && $6 == 1 { print $2; exit }' "$TMP/stay.csv")
[[ -n "$first_safe" ]] || fail "no period on the safe output"
after=$(awk -F, -v s="$first_safe" 'NR > 1 && $2 >= s && $6 != 1' "$TMP/stay.csv" | wc -l)
[[ $after == 0 ]] || fail "$after periods with a controller after the safe output began at k=$first_safe"
pass "with --no-auto-return: the safe output from k=$first_safe to the end ($(json "$s" .safe_periods) periods)"
