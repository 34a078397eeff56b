#!/usr/bin/env bash
# Starts one simulated run: recorder, setpoint, estimator, controller(s), plant, each its own
# process over Fast DDS, inside a private network namespace when one can be made (root), so
# nothing can leave the machine even if a DDS profile were wrong. Stops every process it
# started, also on Ctrl-C and on failure.
set -uo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="${AERO_BUILD_DIR:-$ROOT/build}"
BIN="$BUILD/bin"
CONFIG="${AERO_CONFIG_DIR:-$ROOT/deploy/config}"

usage() {
  cat <<'USAGE'
usage: tools/aero run [options]

A full simulated run over DDS: the plant (simulated AERO), the estimator, the controller(s),
the setpoint generator and the recorder, each its own process, in lockstep by default.
Prints a short table; writes OUT/summary.json, OUT/run.log and OUT/logs/*.log.

options:
  --run NAME          the run's description, deploy/config/runs/NAME.pbtxt or a path
                      (aero.config.RunConfig, common/config/run.proto); every option below
                      is an override of its field (default: none, the defaults below)
  --scenario NAME     command signal, deploy/config/scenarios/NAME.pbtxt (default: test1)
  --plant NAME        plant model, deploy/config/plant/NAME.pbtxt or a path (an identified
                      model: tools/aero sysid's DIR/model.pbtxt) (default: nonlinear);
                      hil: the real AERO through the Quanser HIL SDK (README, "Running on
                      a real AERO"), configured by --hil-config
  --design-model FILE LQR and MPC designed against this plant file instead of their tunings'
                      design model (an identified model.pbtxt: its linear design); the
                      shadows' predictions use the same designs
  --hil-config NAME   deploy/config/hil/NAME.pbtxt or a path (default: aero; aero2 for an AERO 2)
  --controller NAME   the controller in charge, deploy/config/controllers/NAME.pbtxt
                      (default: cascade); --active is the same
  --shadow A,B,...    more controllers, each its own process, computing every period in
                      shadow; they are also the failover order after the one in charge
                      (at most 8 controllers in all). A self-tuning controller
                      (lqr_self_tuning, mpc_self_tuning) is two ids on the loop, ID-a in
                      charge at the start and ID-b its shadow, from one process; a
                      promotion shows as "ID-a handed the motors to ID-b"
  --realtime          run on the wall clock instead of lockstep
  --rate HZ           real-time loop rate (default 500; 1000 supported)
  --deadline N        real time: a controller answers within N periods of taking its state,
                      or fails over when another answered (default 2)
  --hold-limit MS     real time: when nobody is to blame (every controller late at once: the
                      plant, the sensors, the estimator or the state late), the last applied
                      command is held at most this long, then the safe output (default 20)
  --no-auto-return    real time: the safe output stays until a select (default: the first
                      controller of the order that answers --auto-return-periods periods in a
                      row gets the motors back, on the simulator; on the rig only if its HIL
                      config allows, inside its envelope)
  --auto-return-periods N   (default 50)
  --estimator NAME    state estimator, deploy/config/estimators/NAME.pbtxt (default: passthrough)
  --sensors NAME      simulated sensors, deploy/config/sensors/NAME.pbtxt (default: ideal;
                      aero = quantised encoders and a noisy, drifting gyro)
  --out DIR           output directory (default: out/<scenario>-<plant>-<controller>)
  --step-timeout S    lockstep: wall time the controller in charge gets per period (default 1)
  --start-timeout S   wall time to wait for every process at start (default 30)
  --secure DIR        DDS-Security: every process authenticates with its role's
                      certificate of the lab in DIR (tools/aero secure init) and is held
                      to its permissions (default: $AERO_SECURE_DIR; none: unsecured)
  --no-netns          do not make a private network namespace (the DDS profile stays
                      loopback-only); needed to reach the run from another shell
  --help              this text

Exit status: 0 for a complete run; 1 when samples were lost, a period went without a
controller, or a process failed; 2 for bad options or configuration.
USAGE
}

# The options, each passed on to the planner only when given: what is not given is the run
# file's (--run), else the RunConfig's default (common/config/run.proto).
run_file="" scenario="" plant="" controller="" estimator="" sensors="" hil_config="" out="" netns=1
design_model="" shadow="" realtime=0 rate="" deadline="" hold_limit="" auto_return=1
auto_return_periods="" step_timeout="" start_timeout="" secure="${AERO_SECURE_DIR:-}"
given=("$@")
while [[ $# -gt 0 ]]; do
  case "$1" in
    --run) run_file="$2"; shift 2 ;;
    --scenario) scenario="$2"; shift 2 ;;
    --plant) plant="$2"; shift 2 ;;
    --design-model) design_model="$2"; shift 2 ;;
    --controller|--active) controller="$2"; shift 2 ;;
    --shadow) shadow="$2"; shift 2 ;;
    --realtime) realtime=1; shift ;;
    --rate) rate="$2"; shift 2 ;;
    --deadline) deadline="$2"; shift 2 ;;
    --hold-limit) hold_limit="$2"; shift 2 ;;
    --no-auto-return) auto_return=0; shift ;;
    --auto-return-periods) auto_return_periods="$2"; shift 2 ;;
    --estimator) estimator="$2"; shift 2 ;;
    --sensors) sensors="$2"; shift 2 ;;
    --hil-config) hil_config="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --step-timeout) step_timeout="$2"; shift 2 ;;
    --start-timeout) start_timeout="$2"; shift 2 ;;
    --secure) secure="$2"; shift 2 ;;
    --no-netns) netns=0; shift ;;
    --inside-netns) netns=2; shift ;;
    --help|-h) usage; exit 0 ;;
    *) echo "aero run: unknown option '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
[[ -n "$secure" && -d "$secure" ]] && secure="$(cd "$secure" && pwd)"

plan_opts=(--bin "$BIN" --config-dir "$CONFIG")
opt() { [[ -z "$2" ]] || plan_opts+=("$1" "$2"); }
opt --run "$run_file"; opt --scenario "$scenario"; opt --plant "$plant"
opt --design-model "$design_model"; opt --controller "$controller"; opt --shadow "$shadow"
opt --rate "$rate"; opt --deadline "$deadline"; opt --hold-limit "$hold_limit"
opt --auto-return-periods "$auto_return_periods"; opt --estimator "$estimator"
opt --sensors "$sensors"; opt --hil-config "$hil_config"; opt --step-timeout "$step_timeout"
opt --start-timeout "$start_timeout"; opt --secure "$secure"
opt --domain "${AERO_DOMAIN_ID:-}"; opt --profile "${AERO_DDS_PROFILE:-}"
((realtime)) && plan_opts+=(--realtime)
((auto_return)) || plan_opts+=(--no-auto-return)

# The run's plan (tools/cli/aero_plan.cc, common/plan/run_plan.h): its processes with their
# command lines, its controllers' ids; a bad run is refused here naming file, line and field.
PLAN_TOOL="$BUILD/tools/cli/aero_plan"
plan=""
make_plan() {  # out
  local err; err=$(mktemp)
  plan=$("$PLAN_TOOL" run "${plan_opts[@]}" --out "$1" 2>"$err") || {
    echo "aero run: $(sed 's/^aero_plan[a-z ]*: //' "$err")" >&2
    rm -f "$err"
    exit 2
  }
  rm -f "$err"
  mapfile -t proc_names < <(jq -r '.processes[].name' <<< "$plan")
}
make_plan "$out"
field() { jq -r "$1" <<< "$plan"; }
scenario=$(field .scenario) plant=$(field .plant) mode=$(field .mode)
secure=$(field '.secure // empty')
first=$(field '.controllers[0].config')
order=$(field '.wire_ids | join(",")')
configs=$(field '.wire_configs | join(",")')
# Secured: every process's identity must be in the lab, or it would stop at start.
if [[ -n "$secure" ]]; then
  for who in $(field '.processes[].identity'); do
    [[ -d "$secure/identities/$who" ]] || {
      echo "aero run: the lab $secure has no identity '$who' (tools/aero secure add --dir $secure --controller ${who#controller.})" >&2
      exit 2
    }
  done
fi
# What every process's environment holds (the domain, the DDS profile).
while IFS='=' read -r k v; do export "$k=$v"; done < <(field '.env | to_entries[] | "\(.key)=\(.value)"')

# Every process of the run, in start order: CALLBACK NAME COMMAND... for each, as the plan
# says them. The same commands are checked (--check) before anything starts and then started.
procs() {
  local each="$1" i name fault late argv
  for i in "${!proc_names[@]}"; do
    name=${proc_names[$i]}
    mapfile -d '' -t argv < <(jq -j --argjson i "$i" '.processes[$i].argv[] | . + "\u0000"' <<< "$plan")
    # Fault injection for the tests: AERO_FAULT_NAN=ID:K makes controller ID send NaN from K
    # on; AERO_FAULT_LATE=ID:S starts controller ID S seconds after the others.
    fault=() late=()
    [[ -n "${AERO_FAULT_NAN:-}" && $name == "controller-${AERO_FAULT_NAN%%:*}" ]] &&
      fault=(--inject-nan-from "${AERO_FAULT_NAN#*:}")
    [[ $each == start && -n "${AERO_FAULT_LATE:-}" && $name == "controller-${AERO_FAULT_LATE%%:*}" ]] &&
      late=(bash -c 'sleep "$0"; exec "$@"' "${AERO_FAULT_LATE#*:}")
    "$each" "$name" "${late[@]}" "${argv[@]}" "${fault[@]}"
  done
}

# Fail fast, once: each process loads and validates what it would use (--check, no DDS), all
# at once, before any starts; the first that refuses, in start order, is said.
checks=() check_dir=""
check_one() {  # name command...
  local name="$1"; shift
  "$@" --check >"$check_dir/$name" 2>&1 &
  checks+=("$name:$!")
}
check_all() {
  check_dir=$(mktemp -d)
  procs check_one
  local c rc
  for c in "${checks[@]}"; do
    rc=0; wait "${c##*:}" || rc=$?
    ((rc == 0)) && continue
    # What it refused: its error lines (not its info lines), without the log prefix.
    local said; said=$(grep -E '\[(error|critical)\]' "$check_dir/${c%:*}" || cat "$check_dir/${c%:*}")
    echo "aero run: ${c%:*}: $(sed 's/^\[[^]]*\] \[[^]]*\] \[[^]]*\] //' <<< "$said")" >&2
    rm -rf "$check_dir"
    exit 2
  done
  rm -rf "$check_dir"
}
[[ $netns == 2 ]] || check_all

default_out=0
[[ -n "$out" ]] || { out="$ROOT/out/$(basename "$scenario" .pbtxt)-$(basename "$plant" .pbtxt)-$(basename "$first" .pbtxt)"; default_out=1; }
# A bad --out is an error, never a run written somewhere else.
[[ ! -e "$out" || -d "$out" ]] || { echo "aero run: --out $out exists and is not a directory" >&2; exit 2; }
mkdir -p "$out/logs" 2>/dev/null || { echo "aero run: cannot create $out/logs" >&2; exit 2; }
[[ -w "$out" && -w "$out/logs" ]] || { echo "aero run: --out $out is not writable" >&2; exit 2; }
out="$(cd "$out" && pwd)"
make_plan "$out"  # the recorder's and the plant's files are in the run's directory

if [[ $netns == 1 ]]; then
  if unshare -n true 2>/dev/null; then
    # The same options, the run's directory made: a later --out is the one taken.
    args=(--inside-netns "${given[@]}" --out "$out")
    exec unshare -n "$0" "${args[@]}"
  fi
  echo "aero run: cannot make a private network namespace (not root?); running on the host" \
       "with the loopback-only DDS profile" >&2
fi
[[ $netns == 2 ]] && ip link set lo up
if [[ -z "$secure" && "$plant" == hil ]]; then
  # The real rig without DDS-Security: said where nobody can miss it, once (here, by the
  # launcher that runs the processes; the plant says it too).
  cat >&2 <<'WARN'
aero run: ************************************************************************
aero run: UNSECURED: the real AERO runs without DDS-Security. Anyone who can reach
aero run: this DDS domain can command its motors, select who is in charge or stop
aero run: the run. Make a lab (tools/aero secure init --out DIR) and run with
aero run: --secure DIR (README, "Security").
aero run: ************************************************************************
WARN
fi

# For `tools/aero ctl`: where this run lives (its network namespace and DDS domain).
echo $$ > "$out/launcher.pid"
echo "$AERO_DOMAIN_ID" > "$out/domain"
if [[ -n "$secure" ]]; then echo "$secure" > "$out/secure"; else rm -f "$out/secure"; fi
# For `tools/aero watch`: what the run is, as aero_watch's options, one a line.
model="$plant"; [[ "$plant" == hil ]] && model=nonlinear
redesign=()
[[ -n "$(field '.design_model // empty')" ]] && redesign=(--design-model "$(field .design_model)")
printf '%s\n' --controllers "$order" --controller-configs "$configs" \
  --model "$model" --mode "$mode" --period "$(field .period_s)" "${redesign[@]}" > "$out/watch.args"
# out/current: the newest run in the project's own out/ (what `aero ctl` talks to by default);
# a run written elsewhere (a test's temporary directory) never repoints it.
if [[ $default_out == 1 || "$out" == "$ROOT/out/"* ]]; then
  mkdir -p "$ROOT/out" && ln -sfn "$out" "$ROOT/out/current"
fi

pids=()
cleanup() {
  local p
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done
  for _ in 1 2 3 4 5 6 7 8 9 10; do
    local alive=0
    for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
    ((alive)) || return 0
    sleep 0.3
  done
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null; done
}
# Ctrl-C: the run stops, the recorder writes and prints what it has, marked incomplete.
interrupted() {
  trap '' INT
  echo "aero run: interrupted; stopping the run" >&2
  local name
  for name in "${!pid_of[@]}"; do
    [[ $name == recorder ]] || kill -TERM "${pid_of[$name]}" 2>/dev/null
  done
  if [[ -n "${pid_of[recorder]:-}" ]]; then
    kill -TERM "${pid_of[recorder]}" 2>/dev/null
    wait "${pid_of[recorder]}" 2>/dev/null
    grep -v '^\[' "$out/logs/recorder.log" || true
    [[ -f "$out/summary.json" ]] && echo "summary: $out/summary.json (incomplete: interrupted)"
  fi
  cleanup
  exit 130
}
declare -A pid_of
trap interrupted INT
trap 'cleanup; exit 143' TERM
trap cleanup EXIT

# Real time, and always on the real rig (its board keeps its own clock): the loop's processes
# get a real-time scheduling priority when allowed (root or CAP_SYS_NICE), so a busy machine
# does not make them miss their deadlines.
rt=()
if [[ $mode == realtime || $plant == hil ]] && chrt -f 20 true 2>/dev/null; then rt=(chrt -f 20); fi

# Secured, the processes start a moment apart: Fast DDS 2.9.1 sometimes never completes the
# DDS-Security handshake of two participants that discover each other at the same instant
# (measured: 5 of 30 secured starts left a pair unauthenticated for good, once after 90 s;
# 1 of 38 with 0.4 s between starts, at a load average of 20). AERO_SECURE_STAGGER_S sets the
# gap (docs/DESIGN.md, "DDS-Security").
stagger() { if [[ -n "$secure" ]]; then sleep "${AERO_SECURE_STAGGER_S:-0.4}"; fi; }

start() {  # name command...
  local name="$1"; shift
  local pre=("${rt[@]}")
  [[ $name == recorder ]] && pre=()  # the recorder keeps up in batches; the loop comes first
  # Fault injection for the tests: AERO_FAULT_HANDSHAKE=NAME:S makes process NAME take every
  # DDS-Security handshake of its for stuck after S seconds (it disregards their verdicts), as
  # if Fast DDS had left them all stuck: it starts again as a new participant.
  [[ "${AERO_FAULT_HANDSHAKE:-}" == "$name:"* ]] &&
    pre+=(env AERO_FAULT_NO_VERDICTS=1 "AERO_SECURE_HANDSHAKE_S=${AERO_FAULT_HANDSHAKE#*:}")
  "${pre[@]}" "$@" >"$out/logs/$name.log" 2>&1 &
  pids+=($!)
  pid_of[$name]=$!
  [[ $name == plant ]] || stagger
}

procs start
recorder=${pid_of[recorder]}
plant_pid=${pid_of[plant]}

security="unsecured"; [[ -n "$secure" ]] && security="secured ($secure)"
shadows=$(field '[.controllers[1:][].config] | join(",")')
echo "aero run: $scenario on the $plant plant, $(field '.controllers[0].id') in charge${shadows:+, shadows $shadows}, $mode, $security; logs in $out/logs" >&2
# On a terminal, a progress line from the plant's log (it says each tenth of the run).
if [[ -t 2 ]]; then
  while kill -0 "$plant_pid" 2>/dev/null; do
    progress=$(sed -n 's/.*progress: \(.*\)$/\1/p' "$out/logs/plant.log" | tail -n1)
    [[ -n "$progress" ]] && printf '\raero run: %s ' "$progress" >&2
    sleep 1
  done
  printf '\r\033[K' >&2
fi
wait "$plant_pid"; plant_rc=$?
# A plant that failed ends no run: the recorder would wait for a finish that never comes.
((plant_rc != 0)) && kill -TERM "$recorder" 2>/dev/null
# The plant is gone, so nothing more can come: a recorder that has not finished 20 s later
# (it never heard the end: seen once at 1 kHz with 4 controllers in real time) is told to
# stop, and writes what it has, marked incomplete.
for _ in $(seq 1 200); do kill -0 "$recorder" 2>/dev/null || break; sleep 0.1; done
if kill -0 "$recorder" 2>/dev/null; then
  echo "aero run: the recorder did not finish 20 s after the plant; stopping it" >&2
  kill -TERM "$recorder" 2>/dev/null
fi
wait "$recorder"; recorder_rc=$?
grep -v '^\[' "$out/logs/recorder.log" || true
for f in "$out"/logs/*.log; do
  grep -E '\[(error|warning)\]' "$f" | sed "s|^|$(basename "$f" .log): |" | head -n 5 >&2 || true
done
if ((plant_rc != 0)); then
  echo "aero run: the plant failed (exit $plant_rc); see $out/logs/plant.log" >&2
  exit 1
fi
((recorder_rc == 0)) || { echo "aero run: incomplete run (see summary.json)" >&2; exit 1; }
echo "summary: $out/summary.json"
