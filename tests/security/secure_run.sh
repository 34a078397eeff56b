#!/usr/bin/env bash
# Everything works with the right certificates: a secured lockstep run (AERO_SECURE_DIR) is ok,
# loses nothing, says it was secured, and computes exactly what the unsecured run computes
# (same digest). A participant without a certificate, there from the start, matches nothing of
# it; the same participant in the unsecured run reads the loop (so its zeros are not for want
# of trying).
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
pass "secured run ok, 0 lost, digest $digest as unsecured ($(json "$s" .wall_s | cut -c1-5) s wall, unsecured $(json "$TMP/plain/summary.json" .wall_s | cut -c1-5) s); without a certificate nothing matched"
