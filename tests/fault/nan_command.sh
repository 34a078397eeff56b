#!/usr/bin/env bash
# The controller in charge starts sending NaN: it is failed over at that period and no
# non-finite value ever reaches the motors.
source "$(dirname "$0")/lib.sh"
AERO_FAULT_NAN=cascade:1000 aero_run --scenario short --active cascade --shadow lqr \
  --out "$TMP/run" >/dev/null 2>&1 || true
s="$TMP/run/summary.json"
has_event "$s" "k=1000: failover: cascade sent a non-finite command" \
  || fail "no failover at period 1000: $(json "$s" '.events')"
[[ $(json "$s" .controllers.lqr.role) == active ]] || fail "lqr not in charge"
export_applied "$TMP/run" "$TMP/applied.csv"
bad=$(awk -F, 'NR > 1 && ($3 != $3 + 0 || $4 != $4 + 0 || $3 ~ /nan|inf/ || $4 ~ /nan|inf/)' "$TMP/applied.csv" | wc -l)
[[ $bad == 0 ]] || fail "$bad applied samples are not finite"
rows=$(($(wc -l < "$TMP/applied.csv") - 1))
[[ $rows == 3000 ]] || fail "applied rows $rows"
safe=$(awk -F, 'NR > 1 && $6 == 1' "$TMP/applied.csv" | wc -l)
[[ $safe == 0 ]] || fail "$safe periods without a controller"
[[ $(json "$s" .ok) == true ]] || fail "the run must be complete: $(problems "$s" | tr '\n' ';')"
pass "NaN from cascade at period 1000: lqr took over, every applied voltage finite"
