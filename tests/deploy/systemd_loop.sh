# The loop started from the installed units' own ExecStart lines, with their environment file,
# each process given a NOTIFY_SOCKET (a unix datagram socket of the test's, as systemd gives)
# and the WATCHDOG_USEC of WatchdogSec=: every process says READY=1 once it has matched what
# it needs, WATCHDOG=1 from its loop and STOPPING=1 at the end. Then what Restart=on-failure
# does to the controller in charge: killed (-9), the plant fails over; restarted after
# RestartSec= from the same ExecStart, it rejoins the running loop as a shadow. What systemd
# itself adds (user, hardening, real-time priority) needs systemd as PID 1, not here.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
install_prefix
U="$PREFIX/lib/systemd/system"
ENV="$PREFIX/etc/aero/aero.env"
# What a lab edits: the run (a hover long enough to see a restart) and where it goes.
sed -e 's/^duration_s: .*/duration_s: 60/' -e 's/^name: .*/name: "hover60"/' \
  "$PREFIX/etc/aero/scenarios/hover20.pbtxt" >"$TMP/hover60.pbtxt"
set_env "$ENV" AERO_DOMAIN_ID 8
set_env "$ENV" AERO_SCENARIO "$TMP/hover60.pbtxt"
set_env "$ENV" AERO_CONTROLLERS cascade,lqr
set_env "$ENV" AERO_OUT "$TMP/out"
grep -q "^EnvironmentFile=$ENV$" "$U/aero-.service.d/10-aero.conf" || fail "the units do not read $ENV"
watchdog_s=$(sed -n 's/^WatchdogSec=\([0-9]*\)s$/\1/p' "$U/aero-.service.d/10-aero.conf")
restart_s=$(sed -n 's/^RestartSec=\([0-9]*\)s$/\1/p' "$U/aero-controller@.service")
[[ -n "$watchdog_s" && -n "$restart_s" ]] || fail "no WatchdogSec= / RestartSec= in the units"
grep -q '^Restart=on-failure$' "$U/aero-controller@.service" || fail "controllers are not restarted"
mkdir -p "$TMP/notify"

# unit NAME UNIT [INSTANCE]: the process of that unit, as systemd would start it.
unit() {
  local name="$1" sock="$TMP/notify/$1.sock" cmd
  start "notify-$name" socat -u "UNIX-RECV:$sock" "OPEN:$TMP/notify/$name.txt,creat,append"
  for _ in $(seq 1 50); do [[ -S "$sock" ]] && break; sleep 0.1; done
  mapfile -t cmd < <(set -a; source "$ENV"; set +a; unit_command "$U/$2" "${3:-}")
  start "$name" env -i $(env_file "$ENV") NOTIFY_SOCKET="$sock" \
    WATCHDOG_USEC=$((watchdog_s * 1000000)) "${cmd[@]}"
}
said() { grep -c -- "$2" "$TMP/notify/$1.txt" 2>/dev/null || true; }

unit recorder aero-recorder.service
unit cascade aero-controller@.service cascade
unit lqr aero-controller@.service lqr
unit estimator aero-estimator.service
unit setpoint aero-setpoint.service
unit plant aero-plant.service
wait_for "$TMP/notify/plant.txt" "READY=1" 60
for n in recorder cascade lqr estimator setpoint; do wait_for "$TMP/notify/$n.txt" "READY=1" 30; done
pass "READY=1 from every process once the loop runs"

sleep 1
kill -9 "${PIDS[cascade]}"
wait "${PIDS[cascade]}" 2>/dev/null || true
sleep "$restart_s"
unit cascade-restarted aero-controller@.service cascade
wait_for "$TMP/notify/cascade-restarted.txt" "READY=1" 60
wait_for "$TMP/logs/cascade-restarted.log" "answering from this period on" 30
wait_exit plant 240
((RC == 0)) || fail "the plant exited $RC: $(tail -3 "$TMP/logs/plant.log")"
wait_exit recorder 60
for n in recorder cascade-restarted lqr estimator setpoint; do wait_exit "$n" 30; done

for n in plant recorder cascade lqr estimator setpoint cascade-restarted; do
  [[ $(said "$n" 'READY=1') == 1 ]] || fail "$n said READY=1 $(said "$n" 'READY=1') times"
  (($(grep -o 'WATCHDOG=1' "$TMP/notify/$n.txt" | wc -l) >= 1)) || fail "$n never said WATCHDOG=1"
done
for n in plant recorder lqr estimator setpoint cascade-restarted; do
  grep -q 'STOPPING=1' "$TMP/notify/$n.txt" || fail "$n did not say STOPPING=1"
done
pass "WATCHDOG=1 from every loop (plant: $(grep -o 'WATCHDOG=1' "$TMP/notify/plant.txt" | wc -l) times), STOPPING=1 from every process that ended by itself"

s="$TMP/out/summary.json"
[[ -f "$s" ]] || fail "no summary: $(tail -3 "$TMP/logs/recorder.log")"
has_event "$s" "failover: cascade missed period" || fail "no failover: $(jq -r '.events | join("; ")' "$s")"
[[ $(json "$s" .controllers.lqr.role) == active ]] || fail "lqr did not take over"
[[ $(json "$s" .controllers.cascade.role) == shadow ]] || fail "the restarted cascade is not a shadow"
[[ $(json "$s" .problems[]) == *"aero/command samples from cascade"* && $(json "$s" '.problems | length') == 1 ]] ||
  fail "problems other than cascade's commands while it was dead: $(json "$s" '.problems | join("; ")')"
gaps=$(jq -r '.streams[] | select(.writer == "cascade") | .gaps | length' "$s")
[[ $gaps == 1 ]] || fail "cascade's commands have $gaps gaps: it did not answer through the end"
pass "killed in charge, the plant failed over to lqr; restarted from its unit, cascade answered as a shadow to the end ($(json "$s" .controllers.cascade.commands) commands)"
