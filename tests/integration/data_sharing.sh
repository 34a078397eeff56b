#!/usr/bin/env bash
# On one host the loop's keyless streams go by data sharing: the estimator reads the plant's
# sensors, each controller the estimator's state, the recorder sensors, state and applied from
# their writers' histories (dds/data_sharing.h); the commands, keyed, go over the transport.
# The same run with AERO_DDS_DELIVERY=transport reads nothing so and gives the same digest,
# every sample of both in the recorder. (Across network namespaces and in compose it falls
# back by itself: tests/deploy/multihost.sh.)
source "$(dirname "$0")/lib.sh"
controllers=(--active cascade --shadow lqr)
reads() { sed -n 's/.*data sharing: reads \([0-9]*\) writers.*/\1/p' "$1" | tail -n1; }
check_run() {  # dir what
  local s="$1/summary.json"
  [[ $(json "$s" .lost_samples) == 0 ]] || fail "$2: lost samples: $(problems "$s" | tr '\n' ';')"
  [[ $(json "$s" .ok) == true ]] || fail "$2: not ok: $(problems "$s" | tr '\n' ';')"
  local steps; steps=$(json "$s" .steps)
  [[ $(json "$s" .samples.sensors) == "$steps" && $(json "$s" .samples.state) == "$steps" &&
     $(json "$s" .samples.applied) == "$steps" ]] ||
    fail "$2: sample counts $(jq -c .samples "$s") for $steps periods"
}
aero_run --scenario short "${controllers[@]}" --out "$TMP/ds" > /dev/null ||
  { cat "$TMP/ds/logs/"*.log >&2; fail "data-sharing run failed"; }
check_run "$TMP/ds" "data sharing"
logs="$TMP/ds/logs"
[[ $(reads "$logs/estimator.log") == 1 ]] || fail "estimator: $(grep 'data sharing' "$logs/estimator.log")"
for c in cascade lqr; do
  f=$(ls "$logs"/*"$c"*.log | head -n1)
  [[ $(reads "$f") == 1 ]] || fail "$c reads its state so: $(grep 'data sharing' "$f")"
done
[[ $(reads "$logs/recorder.log") == 3 ]] || fail "recorder: $(grep 'data sharing' "$logs/recorder.log")"
[[ $(reads "$logs/plant.log") == 0 ]] || fail "plant reads commands by data sharing? $(grep 'data sharing' "$logs/plant.log")"

AERO_DDS_DELIVERY=transport aero_run --scenario short "${controllers[@]}" --out "$TMP/tr" > /dev/null ||
  { cat "$TMP/tr/logs/"*.log >&2; fail "transport run failed"; }
check_run "$TMP/tr" "transport"
for f in "$TMP/tr/logs/"*.log; do
  [[ -z $(reads "$f") || $(reads "$f") == 0 ]] || fail "$(basename "$f") reads by data sharing with AERO_DDS_DELIVERY=transport"
done
da=$(json "$TMP/ds/summary.json" .digest); dt=$(json "$TMP/tr/summary.json" .digest)
[[ -n "$da" && "$da" == "$dt" ]] || fail "digests differ: data sharing $da, transport $dt"

# A bad value is refused before anything starts.
rc=0; AERO_DDS_DELIVERY=shm "$AERO_BUILD_DIR/bin/aero_estimator" > "$TMP/bad.log" 2>&1 || rc=$?
[[ $rc == 2 ]] || fail "AERO_DDS_DELIVERY=shm: exit $rc, $(cat "$TMP/bad.log")"
grep -q "AERO_DDS_DELIVERY" "$TMP/bad.log" || fail "the refusal does not name the variable: $(cat "$TMP/bad.log")"
pass "data sharing: estimator, controllers and recorder read by it; digest $da equals the transport's"
