#!/usr/bin/env bash
# Unsecured: a second process writes commands under cascade's id, in cascade's partition (a
# second lab machine running "cascade" on the same domain; here lqr's tuning, so that its
# commands differ). The plant takes cascade's commands from its first writer only: the second
# is ignored, counted and named in summary.json, the run is not ok, and the voltages applied
# are those of a run without it, bit for bit (lockstep).
source "$(dirname "$0")/lib.sh"
hover "$TMP/hover60.pbtxt" 60.0  # the second writer must be up (DDS discovery) well before the end
aero_run --scenario "$TMP/hover60.pbtxt" --active cascade --out "$TMP/clean" >"$TMP/clean.stdout" 2>&1 ||
  fail "the clean run failed: $(tail -n 5 "$TMP/clean.stdout")"
export_applied "$TMP/clean" "$TMP/clean.csv"

start_run "$TMP/run" --scenario "$TMP/hover60.pbtxt" --active cascade
in_run "$TMP/run" env AERO_DOMAIN_ID="$AERO_DOMAIN_ID" "$AERO_BUILD_DIR/bin/aero_controller" \
  --controller lqr --id cascade >"$TMP/second.log" 2>&1 &
second=$!
CLEANUP_PIDS+=($second)
wait_run
kill "$second" 2>/dev/null || true
wait "$second" 2>/dev/null || true
s="$TMP/run/summary.json"
grep -q "answering from" "$TMP/second.log" || fail "the second cascade never answered: $(tail -n 3 "$TMP/second.log")"
[[ $RC == 1 && $(json "$s" .ok) == false ]] || fail "a second writer must make the run not ok (exit $RC)"
has_event "$s" "commands for 'cascade' from a second writer ([0-9a-f]\{32\}) ignored" ||
  fail "the second writer was not said: $(events "$s")"
n=$(json "$s" '[.second_writers | to_entries[] | select(.key | test("^cascade <- [0-9a-f]{32} \\(aero_controller_cascade\\)$")) | .value] | add // 0')
((n > 0)) || fail "the second writer was not counted and named: $(json "$s" .second_writers)"
has_problem "$s" "ignored $n commands for cascade <- " || fail "problems: $(problems "$s" | tr '\n' ';')"
[[ $(problems "$s" | wc -l) == 1 ]] || fail "more than the second writer is wrong: $(problems "$s" | tr '\n' ';')"
[[ $(json "$s" .controllers.cascade.periods_in_charge) == 30000 ]] || fail "cascade lost the motors: $(events "$s")"
export_applied "$TMP/run" "$TMP/run.csv"
cmp -s "$TMP/clean.csv" "$TMP/run.csv" ||
  fail "the second writer changed the voltages: $(diff "$TMP/clean.csv" "$TMP/run.csv" | head -n 4 | tr '\n' ';')"
pass "a second cascade: $n commands ignored, named ($(json "$s" '.second_writers | keys[0]')), the run not ok, the voltages of a run without it"
