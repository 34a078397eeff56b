#!/usr/bin/env bash
# One run description: a controller added to one RunConfig (common/config/run.proto) is
# started by the launcher, waited for by the plant's start barrier and answers every period
# over DDS, and the lab's grants follow (its identity may command in its own partition only).
# Nothing else is edited: the launcher, the barrier and the grants all come from the planner.
source "$(dirname "$0")/lib.sh"
SECURE="$ROOT/tools/lib/secure.sh"
PLAN="$AERO_BUILD_DIR/tools/cli/aero_plan"
cat > "$TMP/two.pbtxt" <<'PB'
scenario: "short"
controller { config: "cascade" }
controller { config: "lqr" }
PB
{ cat "$TMP/two.pbtxt"; echo 'controller { config: "mrac" id: "extra" }'; } > "$TMP/three.pbtxt"

# The plan follows: one more process, in the plant's and the recorder's order, awaited.
"$PLAN" run --run "$TMP/two.pbtxt" > "$TMP/two.json" || fail "no plan of two.pbtxt"
"$PLAN" run --run "$TMP/three.pbtxt" > "$TMP/three.json" || fail "no plan of three.pbtxt"
n2=$(jq '.processes | length' "$TMP/two.json") n3=$(jq '.processes | length' "$TMP/three.json")
((n3 == n2 + 1)) || fail "processes: $n2 with two controllers, $n3 with three"
[[ $(jq -r '[.processes[].name] | join(" ")' "$TMP/three.json") == \
   "recorder setpoint estimator controller-cascade controller-lqr controller-extra plant" ]] ||
  fail "start order: $(jq -c '[.processes[].name]' "$TMP/three.json")"
peers() {  # plan process topic writes
  jq --arg p "$2" --arg t "$3" --argjson w "$4" \
    '[.barrier[] | select(.process == $p and .topic == $t and .writes == $w) | .peers] | add // 0' "$1"
}
[[ $(peers "$TMP/three.json" plant aero/command false) == 3 &&
   $(peers "$TMP/two.json" plant aero/command false) == 2 &&
   $(peers "$TMP/three.json" controller/extra aero/command true) == 2 &&
   $(peers "$TMP/three.json" estimator aero/state true) == 4 ]] ||
  fail "barrier: $(jq -c '[.barrier[] | select(.topic == "aero/command")]' "$TMP/three.json")"
pass "the plan of three.pbtxt has controller-extra, awaited by the plant's barrier"

# The launcher starts what the plan says: the added controller answers every period.
aero_run --run "$TMP/three.pbtxt" --out "$TMP/run" > "$TMP/table.txt" ||
  { cat "$TMP/run/logs/"*.log >&2; fail "the run of three.pbtxt failed"; }
s="$TMP/run/summary.json"
[[ $(json "$s" .ok) == true ]] || fail "run not ok: $(problems "$s")"
periods=$(json "$s" .steps)
[[ $(json "$s" '.controllers | keys | join(",")') == "cascade,extra,lqr" ]] ||
  fail "summary's controllers: $(jq -c '.controllers | keys' "$s")"
[[ $(json "$s" '.controllers.extra.commands') == "$periods" ]] ||
  fail "extra answered $(json "$s" '.controllers.extra.commands') of $periods periods"
grep -q -- '--controllers cascade,lqr,extra' <(tr '\n' ' ' < "$TMP/run/watch.args") ||
  fail "watch.args: $(cat "$TMP/run/watch.args")"
[[ -f "$TMP/run/logs/controller-extra.log" ]] || fail "no log of controller-extra"
pass "the launcher ran controller-extra: $periods of $periods periods answered, the run ok"

# An option over the file: --shadow replaces the file's list.
"$PLAN" run --run "$TMP/three.pbtxt" --shadow mpc | jq -e '.wire_ids == ["cascade", "mpc"]' \
  > /dev/null || fail "--shadow over the file: $("$PLAN" run --run "$TMP/three.pbtxt" --shadow mpc | jq -c .wire_ids)"

# Under systemd: the environment file's order and the units to enable follow.
{ cat "$TMP/two.pbtxt"; echo 'controller { config: "mrac" }'; } > "$TMP/three_units.pbtxt"
"$PLAN" systemd --run "$TMP/three_units.pbtxt" > "$TMP/aero.env" || fail "no aero.env of three_units.pbtxt"
grep -qx 'AERO_CONTROLLERS=cascade,lqr,mrac' "$TMP/aero.env" || fail "aero.env: $(cat "$TMP/aero.env")"
grep -q '^#.* aero-controller@mrac.service' "$TMP/aero.env" || fail "no unit for mrac: $(head -2 "$TMP/aero.env")"
# An id the units cannot give (they pass no --id) is refused, not dropped.
rc=0; "$PLAN" systemd --run "$TMP/three.pbtxt" > /dev/null 2>&1 || rc=$?
[[ $rc == 2 ]] || fail "systemd of a controller with an id of its own: exit $rc"
pass "under systemd the added controller is in AERO_CONTROLLERS and a unit of its own"

# The grants follow: the lab's identity for it, its permissions in its own partition only.
"$SECURE" init --out "$TMP/lab" --controller extra > "$TMP/init.log" 2>&1 ||
  fail "secure init: $(cat "$TMP/init.log")"
for who in $(jq -r '.processes[].identity' "$TMP/three.json"); do
  [[ -f "$TMP/lab/identities/$who/permissions.p7s" ]] || fail "the lab has no identity $who"
done
perm="$TMP/lab/identities/controller.extra/permissions.xml"
grep -q '<publish><topics><topic>aero/command</topic></topics><partitions><partition>aero.controller.extra</partition>' "$perm" ||
  fail "controller.extra may not command in aero.controller.extra: $(cat "$perm")"
[[ $(grep -c 'aero.controller' "$perm") == 1 ]] || fail "controller.extra has other partitions: $(cat "$perm")"
pass "the lab's grants follow the run: controller.extra commands in aero.controller.extra only"
