#!/usr/bin/env bash
# On one host, in real time, the loop's readers that do not acknowledge read by data sharing:
# the estimator the plant's sensors, each controller the estimator's state, from the writers'
# histories in shared memory (dds/data_sharing.h); the commands (keyed) and every reliable
# reader (the recorder, lockstep's loop) go over the transport, and the recorder still gets
# every sample. Secured, or with AERO_DDS_DELIVERY=transport, nothing is read by data sharing. (Across network
# namespaces and in compose it falls back by itself: tests/deploy/compose_run.sh.)
source "$(dirname "$0")/lib.sh"
controllers=(--active cascade --shadow lqr)
# What a process last said it reads by data sharing; 0 when it never said (never did).
reads() {
  local n; n=$(sed -n 's/.*data sharing: reads \([0-9]*\) writers.*/\1/p' "$1" | tail -n1)
  echo "${n:-0}"
}
reads_none() {  # run dir, what
  local f
  for f in "$1"/logs/*.log; do
    [[ $(reads "$f") == 0 ]] || fail "$2: $(basename "$f" .log) reads by data sharing"
  done
}
# A 50-period deadline, as the bench's: this shared machine's stalls must not fail the
# controllers over here; what is checked is how the samples go.
rt_args=(--scenario short --realtime --rate 500 --deadline 50 "${controllers[@]}")
check_realtime() {  # run dir, what
  local s="$1/summary.json" steps
  steps=$(json "$s" .steps)
  [[ $(json "$s" .lost_in_transit) == 0 ]] || fail "$2: the recorder lost samples: $(problems "$s" | tr '\n' ';')"
  [[ $(json "$s" .samples.sensors) == "$steps" && $(json "$s" .samples.state) == "$steps" &&
     $(json "$s" .samples.applied) == "$steps" ]] ||
    fail "$2: sample counts $(jq -c .samples "$s") for $steps periods"
}
aero_run "${rt_args[@]}" --out "$TMP/ds" > /dev/null || true
[[ -f "$TMP/ds/summary.json" ]] || { cat "$TMP/ds/logs/"*.log >&2; fail "data-sharing run failed"; }
check_realtime "$TMP/ds" "data sharing"
logs="$TMP/ds/logs"
[[ $(reads "$logs/estimator.log") == 1 ]] || fail "estimator: $(grep 'data sharing' "$logs/estimator.log")"
for c in cascade lqr; do
  [[ $(reads "$logs/controller-$c.log") == 1 ]] ||
    fail "$c does not read its state by data sharing: $(grep 'data sharing' "$logs/controller-$c.log")"
done
[[ $(reads "$logs/recorder.log") == 0 ]] || fail "recorder: $(grep 'data sharing' "$logs/recorder.log")"
[[ $(reads "$logs/plant.log") == 0 ]] || fail "plant reads commands by data sharing? $(grep 'data sharing' "$logs/plant.log")"

AERO_DDS_DELIVERY=transport aero_run "${rt_args[@]}" --out "$TMP/tr" > /dev/null || true
[[ -f "$TMP/tr/summary.json" ]] || { cat "$TMP/tr/logs/"*.log >&2; fail "transport run failed"; }
check_realtime "$TMP/tr" "transport"
reads_none "$TMP/tr" "AERO_DDS_DELIVERY=transport"

# Secured: every submessage is signed, and a reader of a writer's memory has none to check,
# so Fast DDS turns data sharing off for every endpoint: the transport throughout.
"$ROOT/tools/lib/secure.sh" init --out "$TMP/lab" > "$TMP/init.log" 2>&1 || fail "secure init: $(cat "$TMP/init.log")"
aero_run --secure "$TMP/lab" "${rt_args[@]}" --out "$TMP/sec" > /dev/null || true
[[ -f "$TMP/sec/summary.json" ]] || { cat "$TMP/sec/logs/"*.log >&2; fail "secured run failed"; }
[[ $(json "$TMP/sec/summary.json" .secured) == true ]] || fail "the secured run says it was not"
check_realtime "$TMP/sec" "secured"
reads_none "$TMP/sec" "secured"

# Lockstep: every reader of the loop is reliable, so none reads by data sharing.
aero_run --scenario short "${controllers[@]}" --out "$TMP/ls" > /dev/null ||
  { cat "$TMP/ls/logs/"*.log >&2; fail "lockstep run failed"; }
reads_none "$TMP/ls" "lockstep"
[[ $(json "$TMP/ls/summary.json" .lost_samples) == 0 ]] || fail "lockstep lost samples"

# A bad value is refused before anything starts.
rc=0; AERO_DDS_DELIVERY=shm "$AERO_BUILD_DIR/bin/aero_estimator" > "$TMP/bad.log" 2>&1 || rc=$?
[[ $rc == 2 ]] || fail "AERO_DDS_DELIVERY=shm: exit $rc, $(cat "$TMP/bad.log")"
grep -q "AERO_DDS_DELIVERY" "$TMP/bad.log" || fail "the refusal does not name the variable: $(cat "$TMP/bad.log")"
pass "real time: estimator and controllers read by data sharing, the recorder every sample; secured, lockstep and AERO_DDS_DELIVERY=transport over the transport"
