#!/usr/bin/env bash
# Ctrl-C on a run: the launcher stops every process, the recorder writes and prints what ran,
# marked incomplete, the launcher exits 130, and nothing is left running.
source "$(dirname "$0")/lib.sh"
hover "$TMP/hover60.pbtxt" 60.0
run="$TMP/run"
start_run "$run" --scenario "$TMP/hover60.pbtxt" --active cascade --shadow lqr
wait_for_period "$run" 2000
kill -INT "$RUN_PID"
wait_run
((RC == 130)) || fail "exit $RC after SIGINT, expected 130: $(tail -n 5 "$run.stdout")"
grep -q "interrupted; stopping the run" "$run.stdout" || fail "no word of the interrupt: $(cat "$run.stdout")"
grep -q "INCOMPLETE" "$run.stdout" || fail "the table does not say incomplete: $(cat "$run.stdout")"
s="$run/summary.json"
[[ -f "$s" ]] || fail "no summary.json"
[[ $(json "$s" .ok) == false ]] || fail "an interrupted run says ok"
steps=$(json "$s" .steps)
((steps >= 2000 && steps < 30000)) || fail "steps $steps: not what ran before the interrupt"
has_problem "$s" "the plant did not finish the run" || fail "problems: $(problems "$s" | tr '\n' ';')"
[[ $(json "$s" .controllers.cascade.pi) == null ]] || fail "a PI of a run cut short: $(json "$s" .controllers.cascade.pi)"
[[ $(json "$s" .controllers.lqr.predicted_pi) == null ]] || fail "a shadow PI of a run cut short"
left=$(pgrep -f -- "--out $run" || true)
[[ -z "$left" ]] || fail "left running: $(pgrep -af -- "--out $run")"
pass "SIGINT at period >= 2000: exit 130, $steps periods recorded, marked incomplete, nothing left"
