#!/usr/bin/env bash
# Lockstep: kill -9 the controller in charge, restart it: it rejoins as a shadow, and a select
# hands it the motors only once it answers the current period (deferred until then, never a
# handover into a miss); it takes charge again without a bump. Both swaps happen with the rig
# settled (by the plant's clock): a controller can track another's input only within its own
# limits, and while the yaw still swings lqr's input is outside cascade's.
source "$(dirname "$0")/lib.sh"
hover "$TMP/hover120.pbtxt" 120.0
run="$TMP/run"
start_run "$run" --scenario "$TMP/hover120.pbtxt" --active cascade --shadow lqr --step-timeout 2
wait_for_period "$run" 15000  # 30 s: settled
kill -9 "$(pid_of "$run" 'aero_controller --controller cascade')"
sleep 3  # past the 2 s step timeout: lqr is in charge
in_run "$run" env AERO_DOMAIN_ID="$AERO_DOMAIN_ID" "$AERO_BUILD_DIR/bin/aero_controller" \
  --controller cascade --id cascade > "$TMP/restarted.log" 2>&1 &
CLEANUP_PIDS+=($!)
# Discovery of a restarted process takes a while; the select is for one that answers.
for _ in $(seq 1 150); do grep -q "answering from" "$TMP/restarted.log" && break; sleep 0.1; done
grep -q "answering from" "$TMP/restarted.log" || fail "the restarted cascade never answered: $(cat "$TMP/restarted.log")"
wait_for_period "$run" 45000  # 90 s: settled again under lqr
sel=0
in_run "$run" env AERO_DOMAIN_ID="$AERO_DOMAIN_ID" "$AERO_BUILD_DIR/bin/aero_ctl" \
  select cascade --timeout 20 > "$TMP/select.txt" 2>&1 || sel=$?
wait_run
s="$run/summary.json"
((sel == 0)) || fail "select exit $sel: $(cat "$TMP/select.txt"); events: $(events "$s")"
grep -q "select (request [0-9]*): in charge cascade" "$TMP/select.txt" ||
  fail "aero ctl did not print the plant's answer: $(cat "$TMP/select.txt")"
json "$s" '.events[]' | grep -q "failover: cascade missed period" || fail "no failover: $(events "$s")"
[[ $(json "$s" .failovers) == 1 ]] || fail "a failover after the select: $(events "$s")"
[[ $(json "$s" .controllers.cascade.role) == active ]] || fail "cascade not back in charge: $(events "$s")"
[[ $(json "$s" .ok) == false ]] || fail "ok must be false: cascade's commands are missing while it was dead"
problems "$s" | grep -q "aero/command samples from cascade" || fail "problems: $(problems "$s")"
[[ $(problems "$s" | wc -l) == 1 ]] || fail "more lost than cascade's commands: $(problems "$s" | tr '\n' ';')"
# Only while it was dead: one gap, and the restarted one answered through the end.
gaps=$(jq -r '.streams[] | select(.writer == "cascade") | .gaps | length' "$s")
[[ $gaps == 1 ]] || fail "cascade's commands have $gaps gaps"
export_applied "$run" "$TMP/applied.csv"
# The bump at the swap back: |Δu| between the two periods around it.
k_select=$(json "$s" '.events[] | select(test("select .*: in charge cascade"))' | sed 's/k=\([0-9]*\).*/\1/')
[[ -n "$k_select" ]] || fail "no select event: $(events "$s")"
bump=$(awk -F, -v k="$k_select" 'NR > 1 { v0[$2] = $3; v1[$2] = $4 }
  END { d0 = v0[k] - v0[k - 1]; d1 = v1[k] - v1[k - 1]; if (d0 < 0) d0 = -d0; if (d1 < 0) d1 = -d1;
        print (d0 > d1 ? d0 : d1) }' "$TMP/applied.csv")
awk -v b="$bump" 'BEGIN { exit !(b < 0.5) }' || fail "bump $bump V at the swap back (k=$k_select)"
safe=$(awk -F, 'NR > 1 && $6 == 1' "$TMP/applied.csv" | wc -l)
[[ $safe == 0 ]] || fail "$safe periods ran on the safe output"
pass "restarted cascade rejoined and took charge at k=$k_select ($(head -n1 "$TMP/select.txt")), bump $bump V"
