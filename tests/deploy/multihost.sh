# Three hosts (network namespaces of the test's, on one bridge; their addresses exist only
# inside them), discovery without multicast from deploy/dds/lab.xml (static peers), secured
# with a lab of tools/aero secure: the plant and the last fallback controller (cascade) on
# "rig", lqr and mpc on "lab-pc", estimator, setpoint and recorder on "server". Test 1
# (short) in lockstep, then in real time with the link of lab-pc cut for 300 ms: the plant
# fails over to cascade on rig, and lab-pc's controllers come back as shadows.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
install_prefix
PROFILE="$PREFIX/etc/aero/dds/lab.xml"
# The hosts' addresses are the profile's peers, in the order its comment gives.
mapfile -t addr < <(sed -n 's|.*<locator><udpv4><address>\(.*\)</address></udpv4></locator>.*|\1|p' "$PROFILE")
((${#addr[@]} == 3)) || fail "lab.xml lists ${#addr[@]} peers, not 3"
make_bridge
add_host rig "${addr[0]}/24"
add_host lab-pc "${addr[1]}/24"
add_host server "${addr[2]}/24"
[[ -z $(on rig ip route show default) ]] || fail "rig has a default route"

AERO_CONFIG_DIR="$PREFIX/etc/aero" "$ROOT/tools/lib/secure.sh" init --out "$TMP/lab" >"$TMP/secure.log" 2>&1 ||
  fail "secure init: $(tail -3 "$TMP/secure.log")"

# run NAME MODE [RATE DEADLINE]: the loop across the three hosts; every process has only the
# prefix, the profile and the lab; in real time the loop's processes at the units' priority.
# Secured processes start a second apart: across these hosts, over UDP, 0.4 s apart (the
# launcher's gap, README "Security") left a handshake stuck in 2 of about 20 starts at load 10.
run() {
  local name="$1" mode="$2" out="$TMP/$1" rate=() period=() deadline=()
  if [[ -n "${3:-}" ]]; then
    rate=(--rate "$3") deadline=(--deadline "$4")
    period=(--period "$(awk -v r="$3" 'BEGIN { print 1 / r }')")
  fi
  local base=(env -i PATH="$PREFIX/bin:/usr/bin:/bin" AERO_DOMAIN_ID=9 AERO_DDS_PROFILE="$PROFILE"
              AERO_SECURE_DIR="$TMP/lab")
  local rt=() order=lqr,mpc,cascade gap=1
  [[ $mode == realtime ]] && rt=(chrt -f 20)  # as the launcher: real-time priority in real time
  start "$name-recorder" on server "${base[@]}" aero_recorder --out "$out" --scenario short \
    --controllers "$order" --controller-configs "$order" --mode "$mode" "${rate[@]}"
  sleep "$gap"
  start "$name-setpoint" on server "${base[@]}" aero_setpoint --scenario short; sleep "$gap"
  start "$name-estimator" on server "${rt[@]}" "${base[@]}" aero_estimator --mode "$mode" "${period[@]}"
  sleep "$gap"
  local c h
  for c in lqr:lab-pc mpc:lab-pc cascade:rig; do
    h=${c#*:} c=${c%:*}
    start "$name-$c" on "$h" "${rt[@]}" "${base[@]}" aero_controller --controller "$c" --mode "$mode" \
      "${period[@]}"
    sleep "$gap"
  done
  start "$name-plant" on rig "${rt[@]}" "${base[@]}" aero_plant --scenario short --controllers "$order" \
    --mode "$mode" "${rate[@]}" "${deadline[@]}" --start-timeout 60
}
finish() {  # NAME: waits for every process of the run; the plant's and recorder's status
  wait_exit "$1-plant" 180
  PLANT_RC=$RC
  # A plant that failed ends no run (the launcher's rule): say why, not that the rest waits.
  ((PLANT_RC == 0)) || fail "$1: the plant exited $PLANT_RC: $(grep -E 'error' "$TMP/logs/$1-plant.log" | head -8)"
  wait_exit "$1-recorder" 60
  RECORDER_RC=$RC
  local p
  for p in setpoint estimator lqr mpc cascade; do wait_exit "$1-$p" 30; done
}
summary_line() { jq -r '"ok \(.ok), lost \(.lost_samples) (on the way \(.lost_in_transit)), failovers \(.failovers), secured \(.secured), in charge \([.controllers | to_entries[] | select(.value.role == "active") | .key] | join(",")), wall \(.wall_s) s"' "$1"; }

run lockstep lockstep
finish lockstep
s="$TMP/lockstep/summary.json"
[[ -f "$s" ]] || fail "lockstep: no summary: $(tail -3 "$TMP/logs/lockstep-plant.log")"
((PLANT_RC == 0)) || fail "lockstep: the plant exited $PLANT_RC: $(grep error "$TMP/logs/lockstep-plant.log" | head -5)"
[[ $(json "$s" .ok) == true && $(json "$s" .secured) == true ]] ||
  fail "lockstep across hosts: $(summary_line "$s"); $(json "$s" '.problems | join("; ")')"
[[ $(json "$s" .controllers.lqr.role) == active && $(json "$s" .failovers) == 0 ]] || fail "lockstep: $(summary_line "$s")"
pass "lockstep across rig, lab-pc, server: $(summary_line "$s")"

# Real time at 100 Hz with a 20-period (200 ms) deadline: across these "hosts", secured, on
# the shared 2-core machine, a lockstep period took p50 1.9 ms, p99 5.5 ms, max 99 ms, so
# 500 Hz with the default 2-period deadline failed every controller over in period 2. The
# 300 ms cut is longer than the deadline: it must fail lab-pc's controllers over.
run realtime realtime 100 20
wait_for "$TMP/logs/realtime-plant.log" "every process matched" 90
sleep 2  # into the run (6 s): lqr is in charge
ip link set "${HOST_LINK[lab-pc]}" down
sleep 0.3
ip link set "${HOST_LINK[lab-pc]}" up
finish realtime
s="$TMP/realtime/summary.json"
[[ -f "$s" ]] || fail "real time: no summary: $(tail -3 "$TMP/logs/realtime-plant.log")"
((PLANT_RC == 0)) || fail "real time: the plant exited $PLANT_RC: $(grep error "$TMP/logs/realtime-plant.log" | head -5)"
echo "real time, lab-pc cut for 300 ms: $(summary_line "$s")"
echo "  events: $(json "$s" '.events | join("; ")')"
echo "  problems: $(json "$s" '.problems | join("; ")')"
echo "  notes: $(json "$s" '.notes | join("; ")')"
has_event "$s" "failover: lqr missed" || fail "lqr did not fail over"
[[ $(json "$s" .controllers.cascade.role) == active ]] || fail "cascade on rig is not in charge: $(summary_line "$s")"
steps=$(json "$s" '.streams[] | select(.topic == "aero/applied") | .expected')
for c in lqr mpc; do
  [[ $(json "$s" .controllers.$c.role) == shadow ]] || fail "$c is not a shadow after the cut"
  # It answered after the cut: more commands than the periods before it (2 s of 6 s, plus start).
  n=$(json "$s" .controllers.$c.commands)
  ((n > steps / 2)) || fail "$c sent $n commands of $steps periods: it did not come back after the cut"
  [[ $(json "$s" ".controllers.$c.cmd_rms_diff") != null ]] || fail "$c was not scored as a shadow"
done
pass "lab-pc cut for 300 ms: failed over to cascade on rig; lqr and mpc rejoined as shadows ($(json "$s" .controllers.lqr.commands), $(json "$s" .controllers.mpc.commands) of $steps commands)"
