#!/usr/bin/env bash
# A controller started by hand with no loop to find says every 10 s what it waits for and
# where, and gives up at --start-timeout (exit 1, naming them); a bad timeout is refused.
source "$(dirname "$0")/lib.sh"
ctl=("$AERO_BUILD_DIR/bin/aero_controller" --controller cascade --id cascade)
rc=0
"${ctl[@]}" --start-timeout -1 >/dev/null 2>"$TMP/bad" || rc=$?
[[ $rc == 2 ]] || fail "--start-timeout -1 must exit 2 (got $rc)"
grep -q -- "--start-timeout must be >= 0" "$TMP/bad" || fail "the refusal does not name the option: $(cat "$TMP/bad")"
# Alone in a network namespace of its own: nobody to find.
rc=0
unshare -n bash -c 'ip link set lo up && exec "$@"' _ "${ctl[@]}" --start-timeout 12 \
  >"$TMP/alone.log" 2>&1 || rc=$?
[[ $rc == 1 ]] || fail "a controller with no peers must give up with exit 1 (got $rc): $(tail -n 3 "$TMP/alone.log")"
who="the estimator, the setpoint, the plant and the recorder"
where="on domain $AERO_DOMAIN_ID (profile loopback)"
n=$(grep -c "waiting for $who $where" "$TMP/alone.log" || true)
[[ $n == 1 ]] || fail "expected one 'waiting for' line in 12 s, got $n: $(cat "$TMP/alone.log")"
grep -q "found no peers within 12 s (--start-timeout): no sign of $who $where" "$TMP/alone.log" ||
  fail "the give-up does not say what it waited for: $(tail -n 3 "$TMP/alone.log")"
pass "a controller alone says what it waits for and gives up at --start-timeout"
