#!/usr/bin/env bash
# Foxglove, live: tools/aero watch --foxglove on a running lockstep hover (cascade in charge, lqr
# in shadow), read by the protocol's own client library (web/tests/foxglove_client.mjs):
# every channel subscribed and every message decoded (the IDL with Foxglove's OMG IDL
# deserializer, the 3D channels against @foxglove/schemas); per stream over 5 s, 95 % or more
# of the periods the recorder got, in period order, at their plant time; unsubscribe stops the
# flow; a client that never reads is dropped for, counted and said, while the run stays ok and
# the other client gets its 95 %; publish refused by a read-only watch, and a select answered
# through a second watch with --operator (a refused one too); the controller in charge killed
# takes its channel away and its failover comes as a status, restarted it brings a new one. The watches and the clients live in a network
# namespace of this test's own, the run in its own inside it, as always.
if [[ "${AERO_TEST_NETNS:-}" != 1 ]]; then exec env AERO_TEST_NETNS=1 unshare -n bash "$0" "$@"; fi
ip link set lo up
source "$(dirname "${BASH_SOURCE[0]}")/../fault/lib.sh"

artefacts="$AERO_BUILD_DIR/Testing/foxglove"
mkdir -p "$artefacts"
run="$TMP/run"
mkdir -p "$run"
hover "$TMP/hover240.pbtxt" 240.0
start_run "$run" --scenario "$TMP/hover240.pbtxt" --controller cascade --shadow lqr
period_s=$(grep -o '^period_s: [0-9.e-]*' "$TMP/hover240.pbtxt" | awk '{print $2}')
period_s=${period_s:-0.002}

# A read-only watch and an operator's, both with the Foxglove server.
watch() {  # log page_port foxglove_port args...
  local log="$1" page="$2" fox="$3"; shift 3
  "$ROOT/tools/lib/watch.sh" --run "$run" --port "$page" --foxglove --foxglove-port "$fox" "$@" >"$log" 2>&1 &
  CLEANUP_PIDS+=($!)
  for _ in $(seq 1 100); do grep -q "aero_watch: foxglove ws://" "$log" && return 0; sleep 0.1; done
  fail "the watch did not start: $(cat "$log")"
}
watch "$TMP/watch_ro.log" 8471 8765
watch "$TMP/watch_op.log" 8472 8766 --operator
grep -q "foxglove ws://127.0.0.1:8765 (read-only)" "$TMP/watch_ro.log" || fail "read-only watch: $(cat "$TMP/watch_ro.log")"
grep -q "foxglove ws://127.0.0.1:8766 (operator" "$TMP/watch_op.log" || fail "operator watch: $(cat "$TMP/watch_op.log")"

# A client that never reads, on the read-only watch, for the whole test.
node "$ROOT/web/tests/foxglove_stall.mjs" ws://127.0.0.1:8765 >"$TMP/stall.log" 2>&1 &
CLEANUP_PIDS+=($!)
for _ in $(seq 1 300); do grep -q "stalled" "$TMP/stall.log" && break; sleep 0.1; done
grep -q "stalled" "$TMP/stall.log" || fail "the stalled client did not subscribe: $(cat "$TMP/stall.log")"

layout="$ROOT/deploy/foxglove/aero.json"
node "$ROOT/web/tests/foxglove_client.mjs" ws://127.0.0.1:8765 "$period_s" 5 "$layout" refused \
  >"$TMP/ro.json" 2>"$TMP/ro.err" || fail "read-only watch's client: $(cat "$TMP/ro.err") (watch: $(tail -n 5 "$TMP/watch_ro.log"))"
echo "read-only: $(cat "$TMP/ro.json")"
node "$ROOT/web/tests/foxglove_client.mjs" ws://127.0.0.1:8766 "$period_s" 5 "$layout" lqr \
  >"$TMP/op.json" 2>"$TMP/op.err" || fail "operator watch's client: $(cat "$TMP/op.err") (watch: $(tail -n 5 "$TMP/watch_op.log"))"
echo "operator: $(cat "$TMP/op.json")"
cp "$TMP/ro.json" "$artefacts/read_only.json"
cp "$TMP/op.json" "$artefacts/operator.json"

# The client that never read was dropped for, and the watch said so.
grep -q "foxglove client 127.0.0.1:[0-9]*: [0-9]* messages dropped" "$TMP/watch_ro.log" ||
  fail "no drop said for the client that never reads: $(grep foxglove "$TMP/watch_ro.log" | tail -n 5)"
echo "drops: $(grep -m 1 "messages dropped" "$TMP/watch_ro.log")"
# Every stream of the windows above: the channels of both controllers.
for f in "$TMP/ro.json" "$TMP/op.json"; do
  for topic in aero/sensors aero/state aero/applied aero/command/cascade aero/command/lqr aero/status; do
    jq -e --arg t "$topic" '.streams[$t].count > 0' "$f" >/dev/null || fail "$topic missing from $(basename "$f")"
  done
done

# A controller that leaves takes its channel with it, one that joins brings one (a new id); the
# plant's failover comes as a status.
node "$ROOT/web/tests/foxglove_channels.mjs" ws://127.0.0.1:8765 >"$TMP/channels.log" 2>&1 &
CLEANUP_PIDS+=($!)
for _ in $(seq 1 100); do grep -q "advertise aero/command/lqr" "$TMP/channels.log" && break; sleep 0.1; done
grep -q "^advertise aero/command/lqr" "$TMP/channels.log" || fail "no lqr channel: $(cat "$TMP/channels.log")"
old_id=$(awk '$1 == "advertise" && $2 == "aero/command/lqr" { print $3 }' "$TMP/channels.log" | tail -n1)
kill -9 "$(pid_of "$run" 'aero_controller --controller lqr')"
for _ in $(seq 1 300); do grep -q "^unadvertise aero/command/lqr $old_id" "$TMP/channels.log" && break; sleep 0.1; done
grep -q "^unadvertise aero/command/lqr $old_id" "$TMP/channels.log" || fail "lqr's channel stayed after it was killed: $(cat "$TMP/channels.log")"
# lqr was in charge (the select above): its death is a failover, said as a warning.
for _ in $(seq 1 100); do grep -q "^status 1 .*failover: lqr" "$TMP/channels.log" && break; sleep 0.1; done
grep -q "^status 1 .*failover: lqr .*now in charge: cascade" "$TMP/channels.log" || fail "no failover status for lqr: $(grep status "$TMP/channels.log")"
in_run "$run" env AERO_DOMAIN_ID="$AERO_DOMAIN_ID" "$AERO_BUILD_DIR/bin/aero_controller" \
  --controller lqr --id lqr > "$TMP/restarted.log" 2>&1 &
CLEANUP_PIDS+=($!)
for _ in $(seq 1 300); do
  new_id=$(awk -v old="$old_id" '$1 == "advertise" && $2 == "aero/command/lqr" && $3 != old { print $3 }' "$TMP/channels.log" | tail -n1)
  [[ -n "$new_id" ]] && break; sleep 0.1
done
[[ -n "$new_id" ]] || fail "the restarted lqr got no channel: $(tail -n 5 "$TMP/channels.log"); lqr: $(tail -n 3 "$TMP/restarted.log")"
echo "channels: lqr's $old_id went when it was killed, $new_id came when it rejoined"

kill -INT "$RUN_PID" 2>/dev/null || true  # the hover's end is not what is tested
wait_run
summary="$run/summary.json"
# What the recorder got: every period of every stream up to where the run was stopped, so the
# windows' 95 % is of what the recorder has (lqr's commands aside: it was killed).
[[ $(jq '[.streams[] | select((.lost_in_transit | tonumber) > 0)] | length' "$summary") == 0 ]] ||
  fail "the recorder lost samples on the way: $(jq -c '[.streams[] | select((.lost_in_transit | tonumber) > 0)]' "$summary")"
for topic in sensors state applied; do
  got=$(jq -r --arg t "aero/$topic" '.streams[] | select(.topic == $t) | .received | tonumber' "$summary")
  k_last=$(jq -r --arg t "aero/$topic" '.streams[$t].k_last' "$TMP/op.json")
  ((got > k_last)) || fail "the recorder got $got aero/$topic samples, the client saw period $k_last"
done
# The plant's own record: the select from the Foxglove client was applied.
has_event "$summary" "select (request [0-9]*): in charge lqr" || fail "no applied select in the plant's events: $(events "$summary")"
grep -q "select lqr from a Foxglove client" "$TMP/watch_op.log" || fail "the operator watch did not log the select"
pass "Foxglove: every channel decoded, >= 95 % of each stream in order at plant time, unsubscribe stops it, a stalled client dropped for and said, publish refused read-only and a select answered with --operator"
