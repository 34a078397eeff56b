#!/usr/bin/env bash
# The bound and the tuner from the command line, as a user runs them: on nonlinear Test 2 (where
# the earlier bound was above the controllers) no row of the table is below the bound; a plant
# with a motor lag and an input delay is bounded below its anchor and refused without one; the
# tuner never writes over a tuning or an existing file, refuses bad options with exit 2, and the
# same seed gives the same tuning, which flies.
source "$(dirname "$0")/lib.sh"
CLI="$AERO_BUILD_DIR/tools/cli"

"$CLI/aero_table" --out "$TMP/table" --cases nonlinear_test2 --no-plots --cache none \
  >"$TMP/table.txt" 2>&1 || fail "table failed: $(tail -n 5 "$TMP/table.txt")"
bound=$(json "$TMP/table/table.json" '.bounds.nonlinear_test2.performance_index')
below=$(json "$TMP/table/table.json" '[.cells[] | select(.ratio_to_bound < 1)] | length')
rows=$(json "$TMP/table/table.json" '.cells | length')
[[ "$below" == 0 && "$rows" -ge 9 ]] || fail "$below of $rows rows below the bound $bound"
grep -q "| \*\*bound\*\* | n/a | [0-9.]*\*" "$TMP/table/table.md" \
  || fail "the nonlinear bound is not marked an upper estimate: $(grep bound "$TMP/table/table.md" | head -3)"
pass "nonlinear Test 2: bound $bound, none of $rows rows below it, marked an upper estimate"

plant="$TMP/lagged.pbtxt"
{ cat "$AERO_CONFIG_DIR/plant/nonlinear.pbtxt"
  echo 'effects { name: "motor_lag" axis: "v0" params { key: "time_constant_s" value: 0.05 } }'
  echo 'effects { name: "input_delay" axis: "v1" params { key: "delay_s" value: 0.01 } }'
} > "$plant"
"$CLI/aero_bound" --plant "$plant" --scenario short --anchor cascade,lqr --json \
  >"$TMP/b.json" 2>"$TMP/b.err" || fail "bound on a lagged plant failed: $(tail -n 3 "$TMP/b.err")"
b=$(json "$TMP/b.json" .performance_index) a=$(json "$TMP/b.json" .anchor_performance_index)
awk -v b="$b" -v a="$a" 'BEGIN { exit !(b < a) }' || fail "bound $b not below its anchor $a"
[[ $(json "$TMP/b.json" .exact) == false ]] || fail "a nonlinear bound said exact"
set +e
"$CLI/aero_bound" --plant "$plant" --scenario short --anchor none >/dev/null 2>"$TMP/none.err"
rc=$?
set -e
[[ $rc == 2 ]] && grep -q "needs an anchor" "$TMP/none.err" || fail "no anchor on a delayed plant: exit $rc, $(cat "$TMP/none.err")"
pass "a motor lag and an input delay: bound $b below the anchor's $a; without an anchor exit 2"

expect_2() {  # WHAT SAYS ARGS...: the tuner refuses with exit 2, saying SAYS
  local what="$1" says="$2"; shift 2
  set +e
  "$CLI/aero_tune" "$@" >/dev/null 2>"$TMP/refused.err"
  local rc=$?
  set -e
  [[ $rc == 2 ]] && grep -q -- "$says" "$TMP/refused.err" \
    || fail "$what: exit $rc, not 2 saying '$says' ($(cat "$TMP/refused.err"))"
}
cp "$AERO_CONFIG_DIR/controllers/lqr.pbtxt" "$TMP/lqr.pbtxt"
echo "# mine" > "$TMP/mine.pbtxt"
expect_2 "an existing --out" "exists" "$TMP/lqr.pbtxt" --cases linear:short --out "$TMP/mine.pbtxt"
[[ $(cat "$TMP/mine.pbtxt") == "# mine" ]] || fail "an existing file was written over"
expect_2 "the tuning itself as --out" "never written over" "$TMP/lqr.pbtxt" --cases linear:short --out "$TMP/lqr.pbtxt" --overwrite
cmp -s "$TMP/lqr.pbtxt" "$AERO_CONFIG_DIR/controllers/lqr.pbtxt" || fail "the tuning was written over"
expect_2 "an unknown objective" "max-ratio or sum" lqr --objective best
expect_2 "a count not an integer" "option --evaluations must be an integer in \[1, 1000000\], got '1.5'" lqr --evaluations 1.5
expect_2 "a seed out of range" "option --seed must be an integer >= 0, got '-3'" lqr --seed -3
expect_2 "an unknown case" "linear_test9" lqr --cases linear_test9
expect_2 "a family it does not tune" "not 'self_tuning'" lqr_self_tuning

tune() {  # OUT
  "$CLI/aero_tune" "$TMP/lqr.pbtxt" --cases linear:short,linear_damaged:short --evaluations 12 \
    --report none --cache none --sensors ideal --estimator passthrough --jobs 2 --out "$1" \
    >"$1.txt" 2>"$1.err" || fail "tune failed: $(tail -n 5 "$1.err")"
}
tune "$TMP/t1.pbtxt"
tune "$TMP/t2.pbtxt"
[[ -s "$TMP/lqr_tuned.pbtxt" ]] && fail "wrote beside the input without being asked"
diff <(grep -v '^#' "$TMP/t1.pbtxt") <(grep -v '^#' "$TMP/t2.pbtxt") >/dev/null \
  || fail "the same seed gave two tunings"
grep -q 'id: "lqr_tuned"' "$TMP/t1.pbtxt" || fail "the tuned id is not lqr_tuned"
grep -q "generation" "$TMP/t1.pbtxt.err" || fail "no progress line"
grep -q "linear_damaged_short" "$TMP/t1.pbtxt.txt" || fail "the report lacks a case"
"$CLI/aero_simulate" --plant linear --scenario short --controller "$TMP/t1.pbtxt" --json \
  >"$TMP/sim.json" || fail "the tuned file does not fly"
pass "tune: refusals exit 2 and write nothing, the same seed the same tuning, it flies (PI $(json "$TMP/sim.json" .pi))"
