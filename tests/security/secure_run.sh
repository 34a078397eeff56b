#!/usr/bin/env bash
# Everything works with the right certificates: a secured lockstep run (AERO_SECURE_DIR) is ok,
# loses nothing, says it was secured, and computes exactly what the unsecured run computes
# (same digest). A participant without a certificate, there from the start, matches nothing of
# it; the same participant in the unsecured run reads the loop (so its zeros are not for want
# of trying). A handshake with no verdict in time starts its process again as a new
# participant (Fast DDS 2.9.1 can leave one stuck): a plant to which every handshake looks stuck
# after 1 ms (AERO_FAULT_HANDSHAKE; the plant checks before its start barrier, which no
# handshake can meet that soon) starts again 3 times, then waits on, and the run is still
# ok with the same digest.
source "$(dirname "$0")/lib.sh"
lab="$TMP/lab"
make_lab "$lab"

launch_bg "$TMP/plain" --scenario short --shadow lqr
rogue_bg "$TMP/plain" listener --listen
wait_run; stop_rogues
[[ $RC == 0 ]] || fail "the unsecured run failed: $(problems "$TMP/plain/summary.json" | tr '\n' ';')"
[[ $(json "$TMP/plain/summary.json" .secured) == false ]] || fail "an unsecured run says it was secured"
[[ $(rogue "$TMP/plain" listener '.read["aero/sensors"] // 0') -gt 0 ]] ||
  fail "the listener read nothing of an unsecured run: $(tail -n1 "$TMP/plain/listener.json")"

AERO_SECURE_DIR="$lab" launch_bg "$TMP/secured" --scenario short --shadow lqr
rogue_bg "$TMP/secured" listener --listen
wait_run; stop_rogues
s="$TMP/secured/summary.json"
[[ $RC == 0 && $(json "$s" .ok) == true ]] || fail "the secured run is not ok (exit $RC): $(problems "$s" | tr '\n' ';')"
[[ $(json "$s" .lost_samples) == 0 && $(json "$s" .steps) == 3000 ]] || fail "lost $(json "$s" .lost_samples)"
[[ $(json "$s" .secured) == true ]] || fail "summary.json does not say secured"
grep -q "lockstep, secured," "$TMP/secured.stdout" || fail "the table does not say secured"
for p in plant estimator setpoint recorder controller-cascade controller-lqr; do
  grep -q "DDS-Security on: identity" "$TMP/secured/logs/$p.log" || fail "$p was not secured"
done
digest=$(json "$s" .digest)
[[ "$digest" == "$(json "$TMP/plain/summary.json" .digest)" ]] ||
  fail "the secured run computed something else: digest $digest, unsecured $(json "$TMP/plain/summary.json" .digest)"
# Without a certificate: not one of our endpoints matched, not one sample read.
report=$(tail -n1 "$TMP/secured/listener.json")
[[ $(jq '[.matched[]] | add' <<< "$report") == 0 ]] || fail "a participant without a certificate matched: $report"
[[ $(jq '.read | length' <<< "$report") == 0 ]] || fail "a participant without a certificate read: $report"
[[ $(jq '.created | length' <<< "$report") == 7 ]] || fail "the listener did not listen: $report"
AERO_FAULT_HANDSHAKE=plant:0.001 AERO_SECURE_DIR="$lab" launch_bg "$TMP/restarted" --scenario short --shadow lqr
wait_run
r="$TMP/restarted/summary.json"
[[ $RC == 0 && $(json "$r" .ok) == true ]] ||
  fail "the run whose plant started again is not ok (exit $RC): $(problems "$r" | tr '\n' ';')"
[[ $(json "$r" .lost_samples) == 0 && $(json "$r" .digest) == "$digest" ]] ||
  fail "the run whose plant started again lost $(json "$r" .lost_samples) or computed another digest: $(json "$r" .digest)"
plant_log="$TMP/restarted/logs/plant.log"
restarts=$(grep -c "starting again as a new participant" "$plant_log" || true)
((restarts == 3)) || fail "the plant started again $restarts times, not 3, when every handshake looked stuck"
grep -q "3 restarts did not help: waiting on" "$plant_log" || fail "the plant did not say it stopped starting again"
pass "secured run ok, 0 lost, digest $digest as unsecured ($(json "$s" .wall_s | cut -c1-5) s wall, unsecured $(json "$TMP/plain/summary.json" .wall_s | cut -c1-5) s); without a certificate nothing matched; a plant that started again 3 times, digest the same"
