#!/usr/bin/env bash
# Lockstep: the recorder is stopped (SIGSTOP) for 2 s mid-run. The plant, which opens each
# period on DDS's receive thread as the last command lands, must hand the wait to its main
# thread and hold at the recorder's window, not run on past what the recorder has; once the
# recorder goes on, so does the run: 0 lost and the digest of a run nobody stopped.
source "$(dirname "$0")/lib.sh"
hover "$TMP/hover60.pbtxt" 60.0
args=(--scenario "$TMP/hover60.pbtxt" --active cascade --shadow lqr)
aero_run "${args[@]}" --out "$TMP/ref" >"$TMP/ref.txt" 2>&1 || fail "reference run: $(tail -n 5 "$TMP/ref.txt")"
ref=$(json "$TMP/ref/summary.json" .digest)

run="$TMP/run"
start_run "$run" "${args[@]}"
wait_for_period "$run" 2000
recorder=$(pid_of "$run" aero_recorder)
kill -STOP "$recorder"
sleep 1
status() {
  in_run "$run" env AERO_DOMAIN_ID="$AERO_DOMAIN_ID" "$AERO_BUILD_DIR/bin/aero_ctl" status --json \
    --timeout 5 | jq -r .period
}
held=$(status)
sleep 1
still=$(status)
kill -CONT "$recorder"
# The plant says its period once per 500 (a heartbeat): running, 1 s would be several more.
[[ "$held" == "$still" ]] || fail "the plant ran on with the recorder stopped: period $held, 1 s later $still"
wait_run
((RC == 0)) || fail "exit $RC: $(tail -n 8 "$run.stdout")"
s="$run/summary.json"
[[ $(json "$s" .ok) == true && $(json "$s" .lost_samples) == 0 ]] ||
  fail "lost $(json "$s" .lost_samples): $(problems "$s" | tr '\n' ';')"
[[ $(json "$s" .digest) == "$ref" ]] || fail "digest $(json "$s" .digest), unstopped run $ref"
pass "recorder stopped 2 s at period >= 2000: the plant held at period $held, then ran on; 0 lost, digest $ref"
