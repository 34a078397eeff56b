#!/usr/bin/env bash
# Closing the loop after Test 2 (tools/lib/recover.sh): LQR on the linear damaged
# plant, realistic sensors and Kalman. The damaged plant identified from the recorded Test 2
# run must be Eq. 160's replacement B (not Eq. 158's), and the LQR re-designed on it must do
# better on Test 2 than the original design, about as well as on the true damaged model.
source "$(dirname "$0")/lib.sh"
out="$TMP/recover"
"$ROOT/tools/lib/recover.sh" --out "$out" --controllers lqr --plants linear_damaged \
  >"$TMP/log" 2>&1 || { cat "$TMP/log" >&2; fail "recover.sh failed"; }
case_json="$out/lqr-linear_damaged/case.json"
[[ -s "$out/recovery.md" && -s "$out/recovery.json" && -s "$case_json" ]] ||
  fail "recovery.md, recovery.json or the case are missing"
grep -q '^| lqr | linear_damaged |' "$out/recovery.md" || fail "no lqr/linear_damaged row in recovery.md"
# The CSV is one row per period of Test 1 (80 s at 2 ms) with the columns aero_sysid reads.
[[ "$(head -1 "$out/lqr-linear_damaged/test2.csv")" == "t,v0,v1,pitch,yaw,pitch_rate,yaw_rate" ]] ||
  fail "trace CSV header"
[[ "$(wc -l <"$out/lqr-linear_damaged/test2.csv")" == 40001 ]] || fail "trace CSV rows"

check() {  # check JQ_EXPR MESSAGE: the expression must be true on the case
  [[ "$(jq -r "$1" "$case_json")" == true ]] || { jq . "$case_json" >&2; fail "$2"; }
}
# B rows (pitch, yaw) x columns (V0, V1). Eq. 158: [0.05 0.05; -0.05 0.05];
# Eq. 160 replacement: [0.05 0.06; -0.04 0.01] (plant/linear_damaged.pbtxt).
dist='def d(a; b): [range(4) as $i | (a[$i] - b[$i]) * (a[$i] - b[$i])] | add | sqrt;'
check "$dist d(.b_identified; [0.05,0.06,-0.04,0.01]) < d(.b_identified; [0.05,0.05,-0.05,0.05])" \
  "identified B is not closer to Eq. 160's replacement than to Eq. 158"
# Measured: largest entry error 4e-4 (quantised encoders, closed loop, no dither).
check "[range(4) as \$i | (.b_identified[\$i] - [0.05,0.06,-0.04,0.01][\$i]) | fabs] | max < 0.003" \
  "identified B entry more than 0.003 from Eq. 160's replacement"
# Test 1 healthy 5.47, Test 2 8.03, re-designed 7.64, true damaged model 7.64.
check '.pi_test1 < .pi_test2' "Test 2 is not worse than Test 1"
check '.pi_test2_redesigned < .pi_test2 - 0.2' "re-design did not lower the Test 2 PI by 0.2"
check '.pi_test2_redesigned > .pi_test1' "re-design beat the healthy Test 1 (impossible here)"
check '(.pi_test2_redesigned - .pi_test2_true_model | fabs) < 0.05 * (.pi_test2 - .pi_test1)' \
  "identified-model re-design is not within 5% of the Test 2 loss of the true-model re-design"
check '.recovered > 0.05 and .recovered < 1' "recovered fraction outside (0.05, 1)"
check '(.recovered - (.pi_test2 - .pi_test2_redesigned) / (.pi_test2 - .pi_test1) | fabs) < 1e-12' \
  "recovered is not (PI_t2 - PI_t2_redesigned) / (PI_t2 - PI_t1)"
pass "lqr on linear_damaged: recovered $(jq -r '.recovered' "$case_json") of the Test 2 loss"
