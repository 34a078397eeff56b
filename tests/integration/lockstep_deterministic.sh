#!/usr/bin/env bash
# The same lockstep run twice gives the same log contents (equal digests), with every sample.
source "$(dirname "$0")/lib.sh"
# A failed run says why: the launcher's own summary of errors and warnings, and the table.
run_or_fail() { aero_run --scenario short --out "$1" >"$1.txt" 2>&1 || fail "$2 run failed: $(tail -n 12 "$1.txt")"; }
run_or_fail "$TMP/a" first
run_or_fail "$TMP/b" second
da=$(json "$TMP/a/summary.json" .digest); db=$(json "$TMP/b/summary.json" .digest)
[[ -n "$da" && "$da" == "$db" ]] || fail "digests differ: $da vs $db"
steps=$(json "$TMP/a/summary.json" .steps)
[[ "$steps" == 3000 ]] || fail "steps $steps, expected 3000 (6 s at 500 Hz)"
for topic in sensors state command applied; do
  n=$(json "$TMP/a/summary.json" ".samples.$topic")
  [[ "$n" == 3000 ]] || fail "$topic: $n samples, expected 3000"
done
[[ $(json "$TMP/a/summary.json" .lost_samples) == 0 ]] || fail "lost samples"
[[ $(json "$TMP/a/summary.json" .ok) == true ]] || fail "run not ok"
# Counts are JSON numbers, so a script's `.lost_samples == 0` holds (not the string "0").
jq -e '.lost_samples == 0 and .steps == 3000 and .repeats == 0 and .lost_in_transit == 0
       and ([.streams[].missing] | all(. == 0))' "$TMP/a/summary.json" >/dev/null ||
  fail "summary.json's counts are not numbers: $(jq -c '{lost_samples, steps, repeats}' "$TMP/a/summary.json")"
[[ -s "$TMP/a/run.log" ]] || fail "no run log"
pass "two lockstep runs, digest $da, 3000 periods each"
