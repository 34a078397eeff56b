#!/usr/bin/env bash
# Ctrl-C on a run stops every process it started; a failing run does too.
source "$(dirname "$0")/lib.sh"
[[ -z "$(aero_processes)" ]] || fail "processes of another run are alive"
# A background job starts with SIGINT ignored; restore it, as a terminal has it.
env --default-signal=INT "$ROOT/tools/lib/launch.sh" --scenario test1 --out "$TMP/int" \
  >/dev/null 2>&1 &
launcher=$!
sleep 4
kill -INT "$launcher"
rc=0; wait "$launcher" || rc=$?
[[ $rc != 0 ]] || fail "an interrupted run must not exit 0"
sleep 1
left=$(aero_processes)
[[ -z "$left" ]] || { ps -fp $left >&2; fail "processes left behind after Ctrl-C"; }
# A bad tuning is refused before anything starts: exit 2, the file and field said, nothing run.
sed 's/mixing_factor: 0.9/mixing_factor: -2/' "$AERO_CONFIG_DIR/controllers/cascade.pbtxt" > "$TMP/broken.pbtxt"
rc=0
aero_run --scenario short --controller "$TMP/broken.pbtxt" --out "$TMP/bad" >/dev/null 2>"$TMP/err" || rc=$?
[[ $rc == 2 ]] || { cat "$TMP/err" >&2; fail "a run with a bad tuning must exit 2 (got $rc)"; }
grep -q "broken.pbtxt:[0-9]*: field 'cascade.mixing_factor'" "$TMP/err" || { cat "$TMP/err" >&2; fail "the refusal does not name file and field"; }
[[ ! -e "$TMP/bad" ]] || fail "a refused run made its run directory"
left=$(aero_processes)
[[ -z "$left" ]] || { ps -fp $left >&2; fail "processes left behind after a refused run"; }
# The only controller dies once the run has begun: the run fails (exit 1) and nothing is left.
env --default-signal=INT "$ROOT/tools/lib/launch.sh" --scenario short --step-timeout 0.2 --start-timeout 5 \
  --out "$TMP/dead" >/dev/null 2>"$TMP/err2" &
run_pid=$!
for _ in $(seq 1 300); do
  # The controller that runs, not the one the launcher's --check starts first.
  pid=$(pgrep -af "$AERO_BUILD_DIR/bin/aero_controller --controller cascade" | grep -v -- '--check' |
          awk 'NR == 1 { print $1 }' || true)
  [[ -n "$pid" ]] && break
  sleep 0.05
done
[[ -n "$pid" ]] || fail "the controller never started"
kill -9 "$pid"
rc=0; wait "$run_pid" || rc=$?
[[ $rc == 1 ]] || { cat "$TMP/err2" >&2; fail "a run whose controller died must exit 1 (got $rc)"; }
left=$(aero_processes)
[[ -z "$left" ]] || { ps -fp $left >&2; fail "processes left behind after a failed run"; }
pass "no process left behind after Ctrl-C or failure"
