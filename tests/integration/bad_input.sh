#!/usr/bin/env bash
# Bad input gets a clear error and a non-zero exit; nothing is left running.
source "$(dirname "$0")/lib.sh"
expect() {  # expected-exit pattern command...
  local want="$1" pattern="$2"; shift 2
  local rc=0
  "$@" >"$TMP/out" 2>&1 || rc=$?
  [[ $rc == "$want" ]] || { cat "$TMP/out" >&2; fail "exit $rc, expected $want: $*"; }
  grep -qE -- "$pattern" "$TMP/out" || { cat "$TMP/out" >&2; fail "no '$pattern' from: $*"; }
}
expect 2 "unknown scenarios 'nope'; valid: .*test1" aero_run --scenario nope --out "$TMP/x"
expect 2 "unknown plant 'nope'; valid: .*nonlinear" aero_run --plant nope --out "$TMP/x"
expect 2 "unknown option '--bogus'" aero_run --bogus
expect 0 "usage: tools/aero run" aero_run --help
# A bad --out is refused before anything runs; the file given is untouched.
echo "keep me" > "$TMP/a_file"
expect 2 "--out $TMP/a_file exists and is not a directory" aero_run --scenario short --out "$TMP/a_file"
[[ $(cat "$TMP/a_file") == "keep me" ]] || fail "--out overwrote a file"
mkdir -p "$TMP/ro" && chmod 555 "$TMP/ro"
if [[ $(id -u) != 0 ]]; then  # root writes anywhere: only a user can be refused
  expect 2 "is not writable|cannot create" aero_run --scenario short --out "$TMP/ro/run"
fi
current_before=$(readlink "$ROOT/out/current" 2>/dev/null || true)

cat > "$TMP/bad.pbtxt" <<'PB'
name: "bad"
duration_s: 2.0
steps { t_s: 0 pitch_deg: 75 }
PB
expect 2 "$TMP/bad.pbtxt:3: field 'steps\[0\].pitch_deg'" \
  "$AERO_BUILD_DIR/tools/cli/aero_simulate" --scenario "$TMP/bad.pbtxt"
printf 'name: "bad"\nduration_s: 2.0\nperiod: 0.002\n' > "$TMP/typo.pbtxt"
expect 2 "$TMP/typo.pbtxt:3:.*period" \
  "$AERO_BUILD_DIR/tools/cli/aero_simulate" --scenario "$TMP/typo.pbtxt"
sed 's/pitch_kp_v_s_rad: 60.0/pitch_kp_v_s_rad: -1/' \
  "$AERO_CONFIG_DIR/controllers/cascade.pbtxt" > "$TMP/ctl.pbtxt"
expect 2 "$TMP/ctl.pbtxt:[0-9]+: field 'cascade.pitch_kp_v_s_rad'" \
  "$AERO_BUILD_DIR/tools/cli/aero_simulate" --controller "$TMP/ctl.pbtxt"
expect 2 "nonexistent.pbtxt: cannot open file" "$AERO_BUILD_DIR/tools/cli/aero_simulate" --scenario /nonexistent.pbtxt

# Every config a run names is checked before any process starts: the first bad one is said
# once (file, line, field, the rig's range), exit 2, and no run directory is made.
sed 's/voltage_limit_v: .*/voltage_limit_v: 240/' "$AERO_CONFIG_DIR/controllers/lqr.pbtxt" > "$TMP/lqr240.pbtxt"
expect 2 "controller-lqr: $TMP/lqr240.pbtxt:[0-9]+: field 'lqr.voltage_limit_v' is 240; must be in \(0, 24\] \(the AERO's motors take at most ±24 V\)" \
  aero_run --scenario short --shadow mpc,"$TMP/lqr240.pbtxt" --out "$TMP/run240"
[[ $(grep -c "voltage_limit_v" "$TMP/out") == 1 ]] || { cat "$TMP/out" >&2; fail "the bad config was said more than once"; }
[[ ! -e "$TMP/run240" ]] || fail "a run directory was made for a run that was refused"
expect 2 "recorder: $TMP/bad.pbtxt:3: field 'steps\[0\].pitch_deg'" \
  aero_run --scenario "$TMP/bad.pbtxt" --out "$TMP/run75"
[[ $(grep -c "pitch_deg" "$TMP/out") == 1 ]] || { cat "$TMP/out" >&2; fail "the bad scenario was said more than once"; }
# A value past its rule in the plant's model and in the board's config: the process's own
# message, said by the launcher's check before anything starts.
sed 's/j_p_kg_m2 { value: 0.0219/j_p_kg_m2 { value: -0.0219/' "$AERO_CONFIG_DIR/plant/nonlinear.pbtxt" > "$TMP/jp.pbtxt"
expect 2 "^aero run: plant: $TMP/jp.pbtxt:[0-9]+: field 'nonlinear.j_p_kg_m2.value' is -0.0219; must be in \(0, 1\]" \
  aero_run --scenario short --plant "$TMP/jp.pbtxt" --out "$TMP/runjp"
[[ ! -e "$TMP/runjp" ]] || fail "a run directory was made for a run refused by its check"
sed 's/^watchdog_periods: .*/watchdog_periods: 0/' "$AERO_CONFIG_DIR/hil/aero.pbtxt" > "$TMP/hil0.pbtxt"
expect 2 "^aero run: plant: $TMP/hil0.pbtxt:[0-9]+: field 'watchdog_periods' is 0; must be in \[1, 1000\]" \
  aero_run --scenario short --plant hil --hil-config "$TMP/hil0.pbtxt" --out "$TMP/runhil0"
# More steps than the setpoint topic keeps: the setpoint's check names the first one too many.
{ printf 'name: "many"\nduration_s: 20\n'; for i in $(seq 0 1024); do echo "steps { t_s: $((i / 100)).$((i % 100 / 10))$((i % 10)) }"; done; } > "$TMP/many.pbtxt"
expect 2 "^aero run: setpoint: $TMP/many.pbtxt:1027: field 'steps\[1024\]' is one step more than the 1024 the setpoint topic keeps" \
  aero_run --scenario "$TMP/many.pbtxt" --out "$TMP/runmany"
# A run whose log cannot fit on the disk of --out is refused before anything starts, naming the
# scenario's duration (a 256 KiB disk of its own; 6 s at 500 Hz takes at least 1.5 MB).
if [[ $(id -u) == 0 ]]; then
  mkdir -p "$TMP/small"
  expect 2 "^aero run: recorder: .*/short.pbtxt:[0-9]+: field 'duration_s' is 6 s at 500 Hz: its log takes at least 1.5 MB, and $TMP/small has 0.3 MB free" \
    unshare -m --propagation private bash -c \
    "mount -t tmpfs -o size=256k tmpfs '$TMP/small' && '$ROOT/tools/lib/launch.sh' --scenario short --out '$TMP/small/run'"
fi
printf 'algorithm: "kalman"\nbogus_field: 1\n' > "$TMP/est.pbtxt"
expect 2 "estimator: $TMP/est.pbtxt:2:.*bogus_field" \
  aero_run --scenario short --estimator "$TMP/est.pbtxt" --out "$TMP/runest"

# Offline tools: data no rig produces is refused naming the row; no tool writes over its input.
cli="$AERO_BUILD_DIR/tools/cli"
real="$ROOT/data/real-aero/model_verification.csv"
head -n 400 "$real" > "$TMP/real.csv"
awk -F, -v OFS=, 'NR == 1 { print; next } { $1 = $1 * 1000; print }' "$TMP/real.csv" > "$TMP/ms.csv"
expect 1 "$TMP/ms.csv:3: the time step is 2 \(median\).*milliseconds" "$cli/aero_sysid" --input "$TMP/ms.csv" --out "$TMP/sysid_ms"
awk -F, -v OFS=, 'NR == 51 { $2 = 30 } { print }' "$TMP/real.csv" > "$TMP/v30.csv"
expect 1 "$TMP/v30.csv:51: column 'v0' is 30 V" "$cli/aero_predict" --model "$AERO_CONFIG_DIR/plant/nonlinear.pbtxt" --input "$TMP/v30.csv" --out "$TMP/p.csv"
# Every number on a command line is checked before anything runs: the option and its range said.
expect 2 "aero_bound: option --limit-v must be in \[0.001, 24\], got '30'" \
  "$cli/aero_bound" --plant linear --scenario short --limit-v 30
expect 2 "aero_sysid: option --max-steps must be an integer in \[0, 20\], got '2.5'" \
  "$cli/aero_sysid" --input "$TMP/real.csv" --out "$TMP/sysid_x" --max-steps 2.5
expect 2 "aero_ctl status: option --timeout must be a number in \[0.001, 86400\], got '5s'" \
  "$AERO_BUILD_DIR/bin/aero_ctl" status --timeout 5s
expect 2 "aero_topic hz: option --window must be an integer in \[2, 1000000\], got 'x'" \
  "$AERO_BUILD_DIR/bin/aero_topic" hz state --window x
expect 2 "aero_controller: option --period must be in \[0.0001, 0.1\], got '1'" \
  "$AERO_BUILD_DIR/bin/aero_controller" --period 1 --check
expect 2 "aero_plant: option --rate must be in \[10, 2000\], got '5'" \
  "$AERO_BUILD_DIR/bin/aero_plant" --rate 5 --check
expect 0 "usage: aero_tune CONTROLLER \[options\]" "$cli/aero_tune" --help
cp "$TMP/real.csv" "$TMP/keep.csv"
sum_before=$(md5sum < "$TMP/keep.csv")
rc=0; "$cli/aero_estimate" --input "$TMP/keep.csv" --out "$TMP/keep.csv" >"$TMP/out" 2>&1 || rc=$?
((rc != 0)) && grep -q "is an input of this command" "$TMP/out" || { cat "$TMP/out" >&2; fail "estimate onto its input: exit $rc"; }
[[ $(md5sum < "$TMP/keep.csv") == "$sum_before" ]] || fail "aero_estimate wrote over its input"

# A domain out of range is a configuration error, said before any participant: exit 2, as a
# bad file (systemd does not restart it: deploy/systemd).
expect 2 "AERO_DOMAIN_ID must be an integer in \[0, 232\]" \
  env AERO_DOMAIN_ID=999 "$AERO_BUILD_DIR/bin/aero_estimator"
[[ "$(readlink "$ROOT/out/current" 2>/dev/null || true)" == "$current_before" ]] ||
  fail "a test run repointed out/current"
pass "bad input rejected with file, line and field"
