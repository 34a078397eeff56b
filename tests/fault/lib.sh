# Helpers of the fault tests: start a run in the background, find its processes, act on them.
source "$(dirname "${BASH_SOURCE[0]}")/../integration/lib.sh"

# start_run OUT ARGS...: the launcher in the background; waits until the loop runs.
start_run() {
  local out="$1"; shift
  env --default-signal=INT "$ROOT/tools/lib/launch.sh" --out "$out" "$@" >"$out.stdout" 2>&1 &
  RUN_PID=$!
  for _ in $(seq 1 300); do
    grep -q "running .* steps" "$out/logs/plant.log" 2>/dev/null && return 0
    kill -0 "$RUN_PID" 2>/dev/null || fail "the run ended before it started: $(cat "$out.stdout")"
    sleep 0.1
  done
  fail "the run did not start"
}

# Waits for the run; its exit status in RC (not in a subshell: only the parent can wait).
wait_run() { RC=0; wait "$RUN_PID" || RC=$?; }

# pid_of OUT PATTERN: the process of the run in OUT matching the pattern; only one in the
# run's own network namespace, never one of another run (a leftover would take the kill).
pid_of() {
  local ns p; ns=$(readlink "/proc/$(cat "$1/launcher.pid")/ns/net")
  for p in $(pgrep -f "$AERO_BUILD_DIR/bin/$2"); do
    [[ $(readlink "/proc/$p/ns/net" 2>/dev/null) == "$ns" ]] && { echo "$p"; return 0; }
  done
  echo "pid_of: no '$2' in the run $1; processes: $(pgrep -af "$AERO_BUILD_DIR/bin/aero_" | tr '\n' ';')" >&2
  return 1
}

# in_run OUT CMD...: a command inside the run's network namespace and domain.
in_run() {
  local out="$1"; shift
  nsenter --net="/proc/$(cat "$out/launcher.pid")/ns/net" "$@"
}

# wait_for_period OUT K: until the plant says (its status, once per plant second) it has
# reached period K; the plant's own clock, not the wall's, so a test acts at the same point of
# the scenario however fast the machine runs it.
wait_for_period() {
  local k
  for _ in $(seq 1 600); do
    k=$(in_run "$1" env AERO_DOMAIN_ID="$AERO_DOMAIN_ID" "$AERO_BUILD_DIR/bin/aero_ctl" status \
          --json --timeout 5 2>/dev/null | jq -r .period)
    [[ -n "$k" ]] && ((k >= $2)) && return 0
    sleep 0.1
  done
  fail "the plant did not reach period $2 (last said: ${k:-nothing})"
}

export_applied() { "$AERO_BUILD_DIR/tools/cli/aero_export" --log "$1/run.log" --out "$2" --topic applied 2>/dev/null; }

# hover FILE SECONDS: hover20 held for SECONDS of plant time. Lockstep runs several times
# faster than real time, so a lockstep test whose actions take seconds of wall time needs a
# long one; a real-time test wants a short one (less exposure to the machine's own stalls).
# A step at or after the end is left out: the run would never reach it, and it is refused.
hover() {
  sed -e "s/^duration_s: .*/duration_s: $2/" -e "s/^name: .*/name: \"hover$2\"/" \
    "$AERO_CONFIG_DIR/scenarios/hover20.pbtxt" |
    awk -v end="$2" '/^steps/ { split($0, f, /t_s: */); if (f[2] + 0 >= end + 0) next } { print }' > "$1"
}

# stop_for PID SECONDS: SIGSTOP, SIGCONT SECONDS later, timed at a real-time priority above the
# loop's (when allowed) so that a loaded machine does not stretch the stop: what stops is what
# the test says.
stop_for() {
  local prio=()
  chrt -f 30 true 2>/dev/null && prio=(chrt -f 30)
  "${prio[@]}" bash -c 'kill -STOP "$0"; sleep "$1"; kill -CONT "$0"' "$1" "$2"
}
