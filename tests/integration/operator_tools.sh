#!/usr/bin/env bash
# The operator's tools on a running loop tell what the loop says: aero_topic list, echo and hz,
# aero_ctl status --json, a select that keeps the backups and a refused one, ctl watch to the end.
source "$(dirname "$0")/../fault/lib.sh"
# Lockstep runs about 9x real time on an idle machine: 120 s of plant time could end before
# the watch below started (the steps before it take about 20 s of wall time).
hover "$TMP/hover300.pbtxt" 300.0
run="$TMP/run"
start_run "$run" --scenario "$TMP/hover300.pbtxt" --active cascade --shadow lqr
ctl() { in_run "$run" env AERO_DOMAIN_ID="$AERO_DOMAIN_ID" "$AERO_BUILD_DIR/bin/aero_ctl" "$@"; }
topic() { in_run "$run" env AERO_DOMAIN_ID="$AERO_DOMAIN_ID" "$AERO_BUILD_DIR/bin/aero_topic" "$@"; }

# Called again and again, aero_ctl takes none of the shared-memory participant ids a
# restarted process needs (dds/participant.h, Transport): 18 calls used to take all 24.
for _ in $(seq 1 24); do ctl status --json > /dev/null 2>&1 || fail "status failed while called again and again"; done
topic list --wait 1 > "$TMP/list_after" 2>&1 || fail "topic list after 24 ctl calls: $(cat "$TMP/list_after")"
grep -q "every participant id" "$TMP/list_after" && fail "24 ctl calls used up the shared-memory ids: $(cat "$TMP/list_after")"

topic list --wait 2 > "$TMP/list" || fail "topic list: $(cat "$TMP/list")"
grep -qE '^aero/sensors +aero::msg::Sensors +1 writer \(aero_plant\)' "$TMP/list" || fail "list: $(cat "$TMP/list")"
grep -qE '^aero/state +aero::msg::State +1 writer \(aero_estimator\)' "$TMP/list" || fail "list: $(cat "$TMP/list")"
grep -qE '^aero/command +aero::msg::Command +2 writers' "$TMP/list" || fail "list: $(cat "$TMP/list")"

topic echo aero/applied --count 5 > "$TMP/echo" || fail "topic echo: $(cat "$TMP/echo")"
[[ $(wc -l < "$TMP/echo") == 5 ]] || fail "echo --count 5 printed $(wc -l < "$TMP/echo") lines"
grep -vq 'controller_id=cascade' "$TMP/echo" && fail "applied not from cascade: $(cat "$TMP/echo")"
ks=$(sed -n 's/^k=\([0-9]*\) .*/\1/p' "$TMP/echo" | tr '\n' ' ')
sort -n -c <<< "$(tr ' ' '\n' <<< "$ks" | sed '/^$/d')" || fail "echoed periods not in order: $ks"

topic hz sensors --seconds 2 > "$TMP/hz" || fail "topic hz: $(cat "$TMP/hz")"
rate=$(sed -n 's/^average rate: \([0-9.]*\) Hz.*/\1/p' "$TMP/hz" | tail -n1)
awk -v r="$rate" 'BEGIN { exit !(r > 10) }' || fail "hz said '$(cat "$TMP/hz")'"

ctl status --json > "$TMP/status.json" || fail "status --json: $(cat "$TMP/status.json")"
"$AERO_BUILD_DIR/tools/cli/aero_json_check" ctl_status "$TMP/status.json" > /dev/null 2> "$TMP/check" \
  || fail "status --json breaks its schema: $(cat "$TMP/check")"
[[ $(jq -r .in_charge "$TMP/status.json") == cascade ]] || fail "status: $(cat "$TMP/status.json")"
[[ $(jq -c .order "$TMP/status.json") == '["cascade","lqr"]' ]] || fail "status: $(cat "$TMP/status.json")"
[[ $(jq -r .mode "$TMP/status.json") == running ]] || fail "status: $(cat "$TMP/status.json")"

ctl select lqr > "$TMP/select" 2>&1 || fail "select lqr: $(cat "$TMP/select")"
grep -q "in charge lqr" "$TMP/select" || fail "select lqr said: $(cat "$TMP/select")"
ctl status --json > "$TMP/status.json"
[[ $(jq -c .order "$TMP/status.json") == '["lqr","cascade"]' ]] || fail "cascade is not lqr's backup: $(cat "$TMP/status.json")"
rc=0; ctl select nosuch > "$TMP/refused" 2>&1 || rc=$?
[[ $rc == 1 ]] && grep -q "refused" "$TMP/refused" || fail "select nosuch: exit $rc, said $(cat "$TMP/refused")"
ctl status --json > "$TMP/status.json"
[[ $(jq -r .in_charge "$TMP/status.json") == lqr ]] || fail "a refused select changed who is in charge"

rc=0; ctl watch --interval 0.5 --timeout 120 > "$TMP/watch" 2>&1 || rc=$?
((rc == 0)) || fail "watch: exit $rc: $(tail -n 3 "$TMP/watch")"
grep -qE '^mode: +finished' "$TMP/watch" || fail "watch did not follow the run to its end: $(tail -n 8 "$TMP/watch")"
wait_run
((RC == 0)) || fail "the run: exit $RC: $(tail -n 5 "$run.stdout")"
pass "topic list/echo/hz ($rate Hz), status --json, select with backups kept, refusal, 24 status calls leave the shared-memory ids free, watch to the end"
