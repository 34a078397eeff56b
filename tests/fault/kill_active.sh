#!/usr/bin/env bash
# kill -9 the controller in charge mid-run (lockstep): the next in the order takes over at
# that very period; no period goes without a controller's command; the run is not ok, and the
# summary says exactly what was lost and whose: the killed controller's commands, nothing else.
source "$(dirname "$0")/lib.sh"
hover "$TMP/hover60.pbtxt" 60.0  # long enough that the kill falls inside the run on any machine
# A 2 s step timeout: far past any stall of the machine (docs/DESIGN.md), so only the killed
# controller can miss.
start_run "$TMP/run" --scenario "$TMP/hover60.pbtxt" --active cascade --shadow lqr --step-timeout 2
sleep 1.5
kill -9 "$(pid_of "$TMP/run" 'aero_controller --controller cascade')"
wait_run
s="$TMP/run/summary.json"
[[ $RC == 1 ]] || fail "a run that lost a controller must exit 1 (got $RC)"
[[ $(json "$s" .ok) == false ]] || fail "ok must be false: a controller died"
[[ $(json "$s" .failovers) == 1 ]] || fail "failovers: $(json "$s" .failovers): $(events "$s")"
has_event "$s" "failover: cascade missed period" || fail "no failover: $(events "$s")"
[[ $(json "$s" .controllers.lqr.role) == active ]] || fail "lqr is not in charge"
steps=$(json "$s" .steps)
[[ $steps == 30000 ]] || fail "the run stopped at $steps of 30000 periods"
for stream in "aero/sensors plant" "aero/state estimator" "aero/applied plant" "aero/command lqr"; do
  set -- $stream
  [[ $(stream_missing "$s" "$1" "$2") == 0 ]] ||
    fail "$1 from $2 lost $(stream_missing "$s" "$1" "$2"): $(problems "$s" | tr '\n' ';') events: $(events "$s"); $(grep -h 'warn\|error' "$TMP/run/logs/"*.log | tail -n 8)"
done
# The killed controller's commands end at one period and never come back: one gap, to the end.
gaps=$(jq -r '.streams[] | select(.writer == "cascade") | .gaps | join(",")' "$s")
[[ $gaps =~ ^([0-9]+)-29999$ ]] || fail "cascade's commands: gaps '$gaps', expected one gap to the end"
k_gap=${BASH_REMATCH[1]}
[[ $(problems "$s" | wc -l) == 1 ]] && has_problem "$s" "aero/command samples from cascade" ||
  fail "the problems must name cascade's commands only: $(problems "$s" | tr '\n' ';')"
export_applied "$TMP/run" "$TMP/applied.csv"
safe=$(awk -F, 'NR > 1 && $6 == 1' "$TMP/applied.csv" | wc -l)
[[ $safe == 0 ]] || fail "$safe periods ran on the safe output"
pass "cascade killed: its commands stop at k=$k_gap, lqr took over ($(json "$s" '.events[0]')), nothing else lost"
