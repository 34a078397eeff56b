#!/usr/bin/env bash
# Real time: a shadow controller starts 3 s after the rest (a slow start on a lab PC). Period 0
# waits until it has matched every peer (the start barrier), so it misses nothing.
source "$(dirname "$0")/lib.sh"
rc=0
AERO_FAULT_LATE=lqr:3 aero_run --out "$TMP/run" --scenario short --realtime --deadline 25 \
  --active cascade --shadow lqr > "$TMP/out.txt" 2>&1 || rc=$?
s="$TMP/run/summary.json"
[[ -f "$s" ]] || fail "no summary: $(tail -n 5 "$TMP/out.txt")"
matched_ms=$(sed -n 's/.*every process matched in \([0-9]*\) ms.*/\1/p' "$TMP/run/logs/plant.log")
[[ -n "$matched_ms" ]] || fail "the plant never started: $(tail -n 3 "$TMP/run/logs/plant.log")"
((matched_ms >= 2500)) || fail "period 0 began after $matched_ms ms, before the late controller was there"
steps=$(json "$s" .steps)
# Both answered from period 0 on. (Later, real time answers the newest state only: a period
# whose state came late is skipped, not lost by the start.)
for c in cascade lqr; do
  n=$(json "$s" ".controllers.$c.commands")
  ((n * 10 >= steps * 9)) || fail "$c sent $n commands in $steps periods"
  first_gap=$(jq -r --arg c "$c" '.streams[] | select(.writer == $c) | .gaps[0] // "none"' "$s")
  [[ $first_gap != 0 && $first_gap != 0-* ]] || fail "$c did not answer period 0 (gaps from $first_gap)"
done
[[ $(json "$s" .controllers.cascade.periods_in_charge) -gt 0 ]] || fail "cascade never in charge"
# The late one reads its state by data sharing too (a writer's history serves a reader that
# comes later as one that was there).
grep -q "data sharing: reads 1 writers" "$TMP/run/logs/controller-lqr.log" ||
  fail "the late lqr does not read its state by data sharing: $(grep 'data sharing' "$TMP/run/logs/controller-lqr.log")"
pass "lqr started 3 s late: period 0 waited $matched_ms ms for it; cascade $(json "$s" .controllers.cascade.commands) and lqr $(json "$s" .controllers.lqr.commands) commands in $steps periods (run exit $rc)"
