#!/usr/bin/env bash
# Lockstep: the recorder is stopped (SIGSTOP) for 1 s mid-run. The plant, which opens each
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
# 1 s: the plant meets the window within some ms at any speed this machine runs, and the
# recorder is back well inside its 3 s lease, so nobody takes it for gone.
kill -STOP "$recorder"
sleep 1
kill -CONT "$recorder"
wait_run
((RC == 0)) || fail "exit $RC: $(tail -n 8 "$run.stdout")"
s="$run/summary.json"
[[ $(json "$s" .ok) == true && $(json "$s" .lost_samples) == 0 ]] ||
  fail "lost $(json "$s" .lost_samples): $(problems "$s" | tr '\n' ';')"
[[ $(json "$s" .digest) == "$ref" ]] || fail "digest $(json "$s" .digest), unstopped run $ref"
held=$(grep -o "the recorder held the run [0-9.]* s at period [0-9]*" "$run/logs/plant.log" | tail -n 1)
[[ -n "$held" ]] || fail "the plant did not say the recorder held it: it ran on past what the recorder had"
pass "recorder stopped 1 s at period >= 2000: $held, then the run went on; 0 lost, digest $ref"
