#!/usr/bin/env bash
# The whole loop on the HIL backend: `aero run --plant hil` against the emulated board (the
# library the backend dlopens, as it would the SDK's libhil.so), paced by the board's clock.
# Without the SDK the same command fails at once, names the library and leaves nothing behind.
source "$(dirname "$0")/lib.sh"
emulator="$AERO_BUILD_DIR/tests/hil/libaero_hil_emulator.so"
[[ -f "$emulator" ]] || fail "emulator not built: $emulator"
# What this test checks is the loop on the HIL backend, not the machine's timing (the bench
# measures that): this VM stalls for up to ~100 ms (cyclictest, `tools/aero bench` machine),
# which with an 80 ms step timeout failed both controllers over once under a CPU hog.
# So 0.5 s for the controllers, and a board buffer (500 periods, 1 s) and watchdog (250
# periods) that let a stall that long pass; the loop still runs at real-time priority.
sed -e "s|^library: .*|library: \"$emulator\"|" -e 's|^error_library: .*||' \
  -e 's|^watchdog_periods: .*|watchdog_periods: 250|' -e 's|^task_buffer_samples: .*|task_buffer_samples: 500|' \
  "$AERO_CONFIG_DIR/hil/aero.pbtxt" > "$TMP/emulated.pbtxt"
grep -q "^watchdog_periods: 250" "$TMP/emulated.pbtxt" && grep -q "^task_buffer_samples: 500" "$TMP/emulated.pbtxt" ||
  fail "the emulated board's config was not edited: $(grep -E 'watchdog|task_buffer' "$TMP/emulated.pbtxt")"

rc=0
aero_run --plant hil --hil-config "$TMP/emulated.pbtxt" --scenario short --estimator kalman \
  --shadow lqr --step-timeout 0.5 --out "$TMP/run" >"$TMP/run.txt" 2>&1 || rc=$?
[[ $rc == 0 ]] || { cat "$TMP/run.txt" "$TMP/run/logs/plant.log" >&2; fail "hil run exit $rc"; }
RUN="$TMP/run"
s="$RUN/summary.json"
[[ $(json "$s" .ok) == true ]] || fail "summary not ok: $(problems "$s" | tr '\n' ';') events: $(events "$s")"
[[ $(json "$s" .failovers) == 0 ]] || fail "failovers: $(events "$s")"
[[ $(json "$s" .plant) == hil ]] || fail "summary does not say the plant is hil"
periods=$(json "$s" .steps)
[[ $periods == 3000 ]] || fail "expected 3000 periods of the short scenario, got $periods"
# No truth on a rig: what the estimator saw must follow the command (pitch 20° from 0.5 s).
"$AERO_BUILD_DIR/tools/cli/aero_export" --log "$RUN/run.log" --out "$TMP/run.csv" >/dev/null
pitch_end=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "pitch") c = i; next }
                     { p = $c } END { printf "%.1f", p * 57.29578 }' "$TMP/run.csv")
awk -v p="$pitch_end" 'BEGIN { exit !(p > 15 && p < 25) }' ||
  fail "pitch at the end $pitch_end deg, expected about 20"
[[ $(json "$s" .controllers.lqr.role) == shadow ]] ||
  fail "lqr is not a shadow in the summary: $(json "$s" '.events | join("; ")')"
[[ $(json "$s" .controllers.lqr.predicted_pi) != null ]] || fail "no shadow prediction on the hil run"
pass "aero run --plant hil on the emulated board: $periods periods, pitch at the end $pitch_end deg"

rc=0
aero_run --plant hil --scenario short --out "$TMP/nosdk" >"$TMP/out2" 2>&1 || rc=$?
[[ $rc == 2 ]] || { cat "$TMP/out2" >&2; fail "without the SDK the hil run must exit 2 (got $rc)"; }
# The check before any process starts says the plant's own message: the config's line.
grep -qE "^aero run: plant: .*/hil/aero.pbtxt:[0-9]+: field 'library' cannot load the Quanser HIL library 'libhil.so'" "$TMP/out2" ||
  { cat "$TMP/out2" >&2; fail "the refusal is not the plant's message naming the config's library line"; }
[[ ! -e "$TMP/nosdk" ]] || fail "a run directory was made for a run refused by its check"
[[ -z "$(aero_processes)" ]] || fail "processes left behind after a failed hil run"
pass "without the SDK: exit 2 at the check, the plant's message names the config's library line"
