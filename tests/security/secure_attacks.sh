#!/usr/bin/env bash
# The attacks DDS-Security is there to stop (docs/SECURITY.md), by participants that are not
# ours, against a secured lockstep run; and the same without security, to show each would have
# worked.
#
# Secured, each of these fails, and the voltages applied are bit for bit those of a run with
# no attacker at all:
#   no certificate, commanding as cascade and saying the run is finished: matches nothing;
#   a revoked certificate (it does not check its own revocation; we do): matches nothing;
#   the setpoint's certificate (no command permission), skipping its own permission check
#     (a forged governance), commanding as cascade: its commands never reach the plant;
#   controller mpc's certificate commanding as cascade: refused, said, counted;
#   controller lqr's certificate (a second participant with it: a stolen key) with
#     k = 2^62: rejected as a future period, said;
#   the recorder's certificate (no select permission), skipping its check, selecting lqr: not
#     obeyed, not answered; the operator's select is.
# They join once the loop runs (a dozen handshakes at once on a loaded 2-core machine can take
# Fast DDS's exponential handshake retry past the start timeout) and stay until it ends.
# The two whose commands must reach the plant and the recorder to be refused there join again,
# as a new participant, when they have not reached both 4 s after joining (aero_rogue
# --expect-matches): Fast DDS 2.9.1 sometimes leaves a handshake stuck for good (CI once had
# the impostor never authenticated by the plant in 9000 periods), and an attacker would retry.
# Unsecured, there from period 0: the hijack is a second writer of cascade, one of the two is
# ignored and named and the run is not ok (if it came first it drives the motors); the fake
# "finished", the empty select and the k = 2^62 command still fail (the hardening that holds
# without DDS-Security).
source "$(dirname "$0")/lib.sh"
lab="$TMP/lab"
make_lab "$lab" --controller spare
"$SECURE" revoke --dir "$lab" controller.spare 2>/dev/null
forge_governance "$lab" "$TMP/forged.p7s"
run=(--scenario hover20 --active cascade --shadow lqr)
steps=10000

# No attacker: the voltages every attack below must leave as they are.
aero_run "${run[@]}" --out "$TMP/clean" >"$TMP/clean.stdout" 2>&1 || fail "the clean run failed: $(cat "$TMP/clean.stdout")"
export_applied "$TMP/clean" "$TMP/clean.csv"

# ---- secured ----
out="$TMP/secured"
launch_bg "$out" "${run[@]}" --secure "$lab"
wait_running "$out"
joined=$(date +%s.%N)
rogue_bg "$out" nocert --command cascade --finished
rogue_bg "$out" revoked --lab "$lab" --as controller.spare --command cascade --partition aero.controller.spare
rogue_bg "$out" nopermission --lab "$lab" --as setpoint --governance "$TMP/forged.p7s" --command cascade
rogue_bg "$out" impostor --lab "$lab" --as controller.mpc --command cascade --partition aero.controller.mpc \
  --expect-matches 2
rogue_bg "$out" future --lab "$lab" --as controller.lqr --command lqr --k "$TWO62" --expect-matches 2
rogue_bg "$out" noselect --lab "$lab" --as recorder --governance "$TMP/forged.p7s" --select lqr
# The operator: the same order, answered and applied.
ctl_rc=0
in_run "$out" env AERO_DOMAIN_ID="$AERO_DOMAIN_ID" "$BIN/aero_ctl" select cascade,lqr --secure "$lab" \
  --timeout 20 >"$TMP/ctl.out" 2>&1 || ctl_rc=$?
wait_run; ended=$(date +%s.%N); stop_rogues
s="$out/summary.json"
[[ $RC == 0 && $(json "$s" .ok) == true && $(json "$s" .lost_samples) == 0 ]] ||
  fail "the attacked secured run is not ok (exit $RC): $(problems "$s" | tr '\n' ';') $(events "$s")"
[[ $(json "$s" .secured) == true && $(json "$s" .failovers) == 0 ]] || fail "secured $(json "$s" .secured), failovers $(json "$s" .failovers)"
[[ $(json "$s" .controllers.cascade.periods_in_charge) == $steps ]] || fail "cascade lost the motors: $(events "$s")"
export_applied "$out" "$TMP/secured.csv"
cmp -s "$TMP/clean.csv" "$TMP/secured.csv" ||
  fail "the attacks changed the voltages applied: $(diff "$TMP/clean.csv" "$TMP/secured.csv" | head -n 4 | tr '\n' ';')"
# Without a certificate, or with a revoked one: nothing of ours matched (the only other
# participant without one is the other rogue).
for r in nocert revoked; do
  [[ $(rogue "$out" $r '.written["aero/command"] // 0') -gt 100 ]] || fail "$r did not attack: $(tail -n1 "$out/$r.json")"
  [[ $(rogue "$out" $r '.read | del(.["aero/command"]) | length') == 0 ]] || fail "$r read the loop: $(tail -n1 "$out/$r.json")"
done
[[ $(rogue "$out" revoked '[.matched[]] | add') == 0 ]] || fail "a revoked certificate matched: $(tail -n1 "$out/revoked.json")"
[[ $(json "$s" '.ignored_samples | length') == 0 ]] || fail "a fake status reached a process: $(json "$s" .ignored_samples)"
# No command permission, its own check skipped: its writer exists, and no reader of ours took it.
[[ $(rogue "$out" nopermission '.created["writer aero/command"]') == true &&
   $(rogue "$out" nopermission '.written["aero/command"] // 0') -gt 100 ]] || fail "nopermission did not attack"
[[ $(rogue "$out" nopermission '.matched["writer aero/command"]') == 0 ]] ||
  fail "commands without the permission matched a reader: $(tail -n1 "$out/nopermission.json")"
# mpc's certificate commanding as cascade: refused by the plant and the recorder, said.
[[ $(rogue "$out" impostor '.matched["writer aero/command"]') == 2 ]] ||
  fail "the impostor did not reach the plant and recorder: $(tail -n1 "$out/impostor.json")"
has_event "$s" "commands claiming 'cascade' rejected: sent by a writer bound to 'mpc'" ||
  fail "the impostor was not said: $(events "$s")"
[[ $(json "$s" '.refused_commands["cascade <- mpc"] // 0') -gt 0 ]] || fail "the impostor's commands were not counted"
# k = 2^62 from lqr's own certificate: a future period, rejected and said.
has_event "$s" "commands of 'lqr' rejected: answers a period the plant has not reached" ||
  fail "the 2^62 command was not said: $(events "$s")"
# A select without the permission: not matched, never answered; the operator's is.
[[ $(rogue "$out" noselect '.matched["writer aero/select"]') == 0 &&
   $(rogue "$out" noselect '.answers | length') == 0 ]] || fail "a select without permission: $(tail -n1 "$out/noselect.json")"
has_event "$s" "request 32343" && fail "the plant answered the select without permission"
[[ $ctl_rc == 0 ]] && grep -q "in charge cascade" "$TMP/ctl.out" || fail "the operator's select: exit $ctl_rc, $(cat "$TMP/ctl.out")"

rejoins="impostor $(rogue "$out" impostor .rejoined), future $(rogue "$out" future .rejoined)"

# ---- unsecured: the same participant without a certificate ----
out="$TMP/plain"
launch_bg "$out" "${run[@]}"
rogue_bg "$out" hijack --command cascade --finished --select ""
rogue_bg "$out" future --command cascade --k "$TWO62"
wait_run; stop_rogues
s="$out/summary.json"
export_applied "$out" "$TMP/plain.csv"
hijacked=$(awk -F, 'NR > 1 && $3 == 24 { n++ } END { print n + 0 }' "$TMP/plain.csv")
# Without security the partition is anyone's say: the hijack is a second writer of cascade. The
# plant takes cascade's commands from the first of the two only (the hijack, answering the
# sensors and writing from k = 0 before it sees any, is usually first), names the other and
# the run is not ok; the motors never get a mix of the two.
[[ $RC == 1 && $(json "$s" .ok) == false ]] || fail "two writers of cascade and the run exits $RC"
second=$(json "$s" '.second_writers | keys | join(";")')
[[ $(json "$s" '.second_writers | length') == 1 && $second == "cascade <- "* ]] ||
  fail "the second writer of cascade was not named: '$second'"
has_problem "$s" "a second writer under that controller's id" || fail "problems: $(problems "$s" | tr '\n' ';')"
if [[ $second == *"(rogue)" ]]; then
  cmp -s "$TMP/clean.csv" "$TMP/plain.csv" ||
    fail "the ignored hijack changed the voltages: $(diff "$TMP/clean.csv" "$TMP/plain.csv" | head -n 4 | tr '\n' ';')"
  took="cascade first: the hijack ignored, the voltages of a clean run"
  theirs=none
else
  [[ $second == *"(aero_controller_cascade)" ]] || fail "a second writer that is neither: '$second'"
  ((hijacked > 0)) || fail "the hijack, first, did not reach the motors"
  took="the hijack first: it drove $hijacked of $steps periods at 24 V, cascade ignored"
  # cascade's id's stream is then the hijack's, and it answers only the newest period it
  # has read: it misses periods, its own affair.
  theirs=cascade
fi
# What holds without security: the fake finish is ignored, the empty select refused and
# answered, the 2^62 command rejected without hiding the real ones.
ours_lost=$(jq --arg theirs "$theirs" '[.streams[] | select(.topic != "aero/command" or .writer != $theirs) | .missing] | add' "$s")
[[ $(json "$s" .steps) == $steps && $ours_lost == 0 ]] ||
  fail "the fake finish stopped the unsecured run (our streams lost $ours_lost): $(problems "$s" | tr '\n' ';')"
[[ $(json "$s" '.ignored_samples["aero/status from the plant"] // 0') -gt 0 ]] || fail "the fake status was not counted"
[[ $(rogue "$out" hijack '.answers | join(",")') == "refused: empty order" ]] ||
  fail "the empty select was not refused to its sender: $(tail -n1 "$out/hijack.json")"
has_event "$s" "select refused (request 32343): names no controller" || fail "the empty select was not said"
has_event "$s" "commands of 'cascade' rejected: answers a period the plant has not reached" ||
  fail "the 2^62 command was not rejected: $(events "$s")"
[[ $(json "$s" .failovers) == 0 ]] || fail "the 2^62 command failed cascade over: $(events "$s")"
pass "secured: 6 attackers (joined $(awk -v a="$joined" -v b="$ended" 'BEGIN { printf "%.0f", b - a }') s before the end; rejoined: $rejoins), the voltages of a clean run bit for bit; unsecured: two writers of cascade, $took, the run not ok; the fake finish, the empty select and k = 2^62 failed"
