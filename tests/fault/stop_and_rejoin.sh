#!/usr/bin/env bash
# Real time: SIGSTOP the controller in charge for 500 ms, then SIGCONT. The plant fails over to
# the next; the stopped one rejoins as a shadow and can be selected again.
source "$(dirname "$0")/lib.sh"
hover "$TMP/hover12.pbtxt" 12.0  # stop at 4 s, select at 6 s, 6 s back in charge
run="$TMP/run"
# A 200 ms deadline: the stop (500 ms) is well past it, and every stall this machine has shown
# (cyclictest max 26.6 ms, docs/DESIGN.md) well below it, so only the stopped controller misses.
start_run "$run" --scenario "$TMP/hover12.pbtxt" --realtime --deadline 100 --active cascade --shadow lqr
sleep 4
pid=$(pid_of "$run" 'aero_controller --controller cascade')
kill -STOP "$pid"; sleep 0.5; kill -CONT "$pid"
sleep 2
sel=0
in_run "$run" env AERO_DOMAIN_ID="$AERO_DOMAIN_ID" "$AERO_BUILD_DIR/bin/aero_ctl" \
  select cascade > "$TMP/select.txt" 2>&1 || sel=$?
wait_run
s="$run/summary.json"
((sel == 0)) || fail "select exit $sel: $(cat "$TMP/select.txt"); events: $(events "$s")"
has_event "$s" "failover: cascade missed its deadline" || fail "no failover: $(events "$s")"
has_event "$s" "select (request [0-9]*): in charge cascade" || fail "no select event: $(events "$s")"
[[ $(json "$s" .failovers) == 1 ]] || fail "failovers $(json "$s" .failovers): $(events "$s")"
[[ $(json "$s" .controllers.cascade.role) == active ]] || fail "cascade not in charge at the end: $(events "$s")"
[[ $(json "$s" '.controllers.lqr.periods_in_charge > 0') == true ]] || fail "lqr never took over"
export_applied "$run" "$TMP/applied.csv"
safe=$(awk -F, 'NR > 1 && $6 == 1' "$TMP/applied.csv" | wc -l)
[[ $safe == 0 ]] || fail "$safe periods without a controller"
pass "stopped 500 ms: failover to lqr, cascade rejoined and took charge again ($(head -n1 "$TMP/select.txt"))"
