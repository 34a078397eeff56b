#!/usr/bin/env bash
# The identified rig flies: a model tools/aero sysid writes from the real AERO's records runs
# over DDS with the same digest twice and a digest of its own (its parts fly), LQR re-designed
# on it runs, its parts change what the plant does, and a part the model cannot take is
# refused before anything starts, naming it.
source "$(dirname "$0")/lib.sh"
DATA="$ROOT/data/real-aero"
SYSID="$AERO_BUILD_DIR/tools/cli/aero_sysid"
"$SYSID" --record "$DATA/model_verification.csv" --record "$DATA/model_verification_rotor_speeds.csv" \
  --parts "rotor_reaction v0,rotor_reaction v1" --max-steps 2 --no-plots \
  --out "$TMP/sysid" >"$TMP/sysid.txt" 2>&1 || fail "sysid failed: $(tail -n 5 "$TMP/sysid.txt")"
# identified.pbtxt: what the fit found, whichever model.pbtxt keeps (from one record the model
# as given can be the final one).
model="$TMP/sysid/identified.pbtxt"
[[ -s "$TMP/sysid/model.pbtxt" ]] || fail "no model.pbtxt written"
grep -q 'name: "rotor_reaction"' "$model" || fail "the identified model has no rotor reaction: $(cat "$TMP/sysid.txt")"

run_or_fail() {  # OUT WHAT ARGS...
  local out="$1" what="$2"; shift 2
  aero_run --scenario short --out "$out" "$@" >"$out.txt" 2>&1 || fail "$what run failed: $(tail -n 12 "$out.txt")"
  [[ $(json "$out/summary.json" .ok) == true ]] || fail "$what run not ok: $(problems "$out/summary.json")"
}
run_or_fail "$TMP/a" "identified" --plant "$model"
run_or_fail "$TMP/b" "identified again" --plant "$model"
da=$(json "$TMP/a/summary.json" .digest) db=$(json "$TMP/b/summary.json" .digest)
[[ "$da" == "$db" ]] || fail "the identified plant's digests differ: $da vs $db"
run_or_fail "$TMP/n" "nonlinear" --plant nonlinear
dn=$(json "$TMP/n/summary.json" .digest)
[[ "$da" != "$dn" ]] || fail "the identified plant flew as the thesis model (digest $dn)"
pass "identified model flies in lockstep, digest $da twice (thesis model $dn)"

run_or_fail "$TMP/r" "re-designed lqr" --plant "$model" --controller lqr --shadow mpc --design-model "$model"
grep -q "design-model" "$TMP/r/watch.args" || fail "watch.args does not carry the design model"
pass "lqr and mpc re-designed on it run ok"

# Parts fly: the thesis model with a slow lag and a delay is another plant.
base="$AERO_CONFIG_DIR/plant/nonlinear.pbtxt"
{ cat "$base"
  echo 'effects { name: "motor_lag" axis: "v0" params { key: "time_constant_s" value: 0.5 } }'
  echo 'effects { name: "input_delay" axis: "v1" params { key: "delay_s" value: 0.2 } }'
} > "$TMP/lagged.pbtxt"
run_or_fail "$TMP/l" "lag and delay" --plant "$TMP/lagged.pbtxt"
dl=$(json "$TMP/l/summary.json" .digest)
[[ "$dl" != "$dn" ]] || fail "a motor lag of 0.5 s and a delay of 0.2 s flew as the model without them"
pass "a lag and a delay change the run (digest $dl)"

# What the model cannot take is refused, exit 2, naming the part; nothing starts.
refused() {  # FILE EXPECTED [ARGS...]
  local rc=0 file="$1" expected="$2"; shift 2
  aero_run --scenario short --plant "$file" --out "$TMP/refused" "$@" >"$TMP/refused.txt" 2>&1 || rc=$?
  set -- "$file" "$expected"
  [[ $rc == 2 ]] || fail "$(basename "$1"): exit $rc, expected 2: $(cat "$TMP/refused.txt")"
  grep -q -- "$2" "$TMP/refused.txt" || fail "$(basename "$1"): the refusal does not say '$2': $(cat "$TMP/refused.txt")"
  [[ ! -e "$TMP/refused/summary.json" ]] || fail "$(basename "$1") started a run"
}
{ cat "$base"; echo 'effects { name: "input_delay" axis: "v1" params { key: "seconds" value: 0.2 } }'; } > "$TMP/seconds.pbtxt"
refused "$TMP/seconds.pbtxt" "input_delay has no parameter 'seconds'"
{ cat "$base"; echo 'effects { name: "warp_drive" axis: "v1" }'; } > "$TMP/warp.pbtxt"
refused "$TMP/warp.pbtxt" "'warp_drive' is not a part of the model"
# 0.25 s is 125 periods at 500 Hz, in the model's line; at 1 kHz it is 250, past it.
{ cat "$base"; echo 'effects { name: "input_delay" axis: "v0" params { key: "delay_s" value: 0.25 } }'; } > "$TMP/far.pbtxt"
refused "$TMP/far.pbtxt" "input_delay v0" --realtime --rate 1000
pass "unknown parts, unknown values and a delay past the model's line refused with exit 2"
