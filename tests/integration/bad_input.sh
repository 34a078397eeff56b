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

# A domain out of range is a configuration error, said before any participant: exit 2, as a
# bad file (systemd does not restart it: deploy/systemd).
expect 2 "AERO_DOMAIN_ID must be an integer in \[0, 232\]" \
  env AERO_DOMAIN_ID=999 "$AERO_BUILD_DIR/bin/aero_estimator"
[[ "$(readlink "$ROOT/out/current" 2>/dev/null || true)" == "$current_before" ]] ||
  fail "a test run repointed out/current"
pass "bad input rejected with file, line and field"
