#!/usr/bin/env bash
# A process publishing commands under an unknown controller id is ignored, counted and
# reported; the run is untouched.
source "$(dirname "$0")/lib.sh"
hover "$TMP/hover60.pbtxt" 60.0  # the rogue must be up (DDS discovery) well before the end
start_run "$TMP/run" --scenario "$TMP/hover60.pbtxt" --active cascade
in_run "$TMP/run" env AERO_DOMAIN_ID="$AERO_DOMAIN_ID" "$AERO_BUILD_DIR/bin/aero_controller" \
  --controller lqr --id rogue >"$TMP/rogue.log" 2>&1 &
rogue=$!
wait_run
kill "$rogue" 2>/dev/null || true
wait "$rogue" 2>/dev/null || true
s="$TMP/run/summary.json"
has_event "$s" "commands of 'rogue' rejected: is not a controller of this run" \
  || fail "rogue not reported: $(events "$s")"
[[ $(json "$s" '.unknown_writers.rogue > 0') == true ]] || fail "rogue commands not counted"
[[ $(json "$s" .controllers.cascade.periods_in_charge) == 30000 ]] ||
  fail "cascade lost charge: $(events "$s")"
[[ $(json "$s" .ok) == true && $RC == 0 ]] || fail "the run must be ok: $(problems "$s" | tr '\n' ';')"
pass "rogue: $(json "$s" .unknown_writers.rogue) commands ignored and reported; the run is complete"
