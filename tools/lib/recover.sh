#!/usr/bin/env bash
# tools/aero recover: closing the loop after Test 2. Per controller and damaged
# plant: record Test 1 on the damaged plant with the controller as tuned (= Test 2), identify
# the damaged plant from that record (aero_sysid, declared linear), re-design the controller
# on the identified model (same Q, R, tunings; only the design model changes), run Test 2
# again, and report how much of the Test 2 loss the re-design recovers.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="${AERO_BUILD_DIR:-$ROOT/build}"
export AERO_CONFIG_DIR="${AERO_CONFIG_DIR:-$ROOT/deploy/config}"

usage() {
  cat <<'USAGE'
usage: tools/aero recover --out DIR [--controllers lqr,mpc] [--plants linear_damaged,...]
                          [--scenario test1] [--sensors aero] [--estimator kalman]

For each controller and damaged plant NAME_damaged:
  1. Test 1 on the healthy plant NAME (reference), controller as tuned
  2. Test 2: Test 1 on NAME_damaged, controller as tuned; its run is recorded as CSV
     (t,v0,v1,pitch,yaw,pitch_rate,yaw_rate: encoder angles, estimated rates)
  3. aero_sysid on that record, declaring the controller's design model (Eq. 158)
  4. Test 2 again with the controller re-designed on DIR/.../sysid/design_model.pbtxt
  5. when NAME_damaged is itself a linear plant: Test 2 with the controller re-designed
     on that true model, the most a change of the design model alone can recover
recovered = (PI_test2 - PI_test2_redesigned) / (PI_test2 - PI_test1).

Writes DIR/recovery.md (table and interpretation), DIR/recovery.json and per case
DIR/CONTROLLER-PLANT/{test2.csv,sysid/}. Uses the executables of $AERO_BUILD_DIR (default
build/); `tools/aero recover` builds them first.

  --out DIR          output directory (required; created)
  --controllers L    comma-separated lqr/mpc controller names or files (default lqr,mpc)
  --plants L         comma-separated damaged plants, each NAME_damaged with a healthy
                     NAME next to it (default linear_damaged,nonlinear_damaged)
  --scenario NAME    the test (default test1)
  --sensors NAME     sensor model (default aero: quantised encoders, gyro with bias)
  --estimator NAME   estimator (default kalman)
USAGE
}

die() { echo "aero recover: $*" >&2; exit 2; }

out="" controllers="lqr,mpc" plants="linear_damaged,nonlinear_damaged"
scenario="test1" sensors="aero" estimator="kalman"
while [[ $# -gt 0 ]]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --out|--controllers|--plants|--scenario|--sensors|--estimator)
      [[ $# -ge 2 ]] || die "$1 needs a value"
      declare "${1#--}=$2"; shift 2 ;;
    *) echo "aero recover: unknown option '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
[[ -n "$out" ]] || { echo "aero recover: --out DIR is required" >&2; usage >&2; exit 2; }
simulate="$BUILD/tools/cli/aero_simulate" sysid="$BUILD/tools/cli/aero_sysid"
for exe in "$simulate" "$sysid"; do
  [[ -x "$exe" ]] || die "$exe is missing; build it (tools/aero build) or set AERO_BUILD_DIR"
done
command -v jq >/dev/null || die "jq is missing (tools/aero setup installs it)"
IFS=, read -ra controller_list <<<"$controllers"
IFS=, read -ra plant_list <<<"$plants"
for p in "${plant_list[@]}"; do
  [[ "$p" == *_damaged ]] || die "plant '$p' is not NAME_damaged (the healthy NAME is the reference)"
done
mkdir -p "$out"

plant_file() { [[ "$1" == */* || "$1" == *.pbtxt ]] && echo "$1" || echo "$AERO_CONFIG_DIR/plant/$1.pbtxt"; }
controller_file() {
  [[ "$1" == */* || "$1" == *.pbtxt ]] && echo "$1" || echo "$AERO_CONFIG_DIR/controllers/$1.pbtxt"
}
# The B of a linear plant file as a JSON array of its rows 3 and 4 [b_pp, b_py, b_yp, b_yy].
b_of() {
  awk '/^[[:space:]]*b[[:space:]]*\{/ { inb = 1 } inb { s = s " " $0 } inb && /\]/ { exit }
       END { sub(/.*data:[[:space:]]*\[/, "", s); sub(/\].*/, "", s); gsub(/,/, " ", s);
             n = split(s, v, " "); if (n != 8) exit 1;
             printf "[%s,%s,%s,%s]\n", v[5], v[6], v[7], v[8] }' "$1"
}
is_linear() { grep -qE '^[[:space:]]*linear[[:space:]]*\{' "$1" && ! grep -qE '^[[:space:]]*effects' "$1"; }
pi() {  # pi ARGS...: the PI of one in-process run
  "$simulate" --scenario "$scenario" --sensors "$sensors" --estimator "$estimator" --json "$@" |
    jq -r .pi
}

cases=()
for c in "${controller_list[@]}"; do
  cfile="$(controller_file "$c")"
  [[ -f "$cfile" ]] || die "no controller file $cfile"
  design="$(sed -nE 's/^[[:space:]]*design_model:[[:space:]]*"([^"]*)".*/\1/p' "$cfile" | head -1)"
  [[ -n "$design" ]] || die "$cfile names no design_model (recovery is for lqr and mpc)"
  cname="$(basename "$cfile" .pbtxt)"
  for p in "${plant_list[@]}"; do
    pfile="$(plant_file "$p")" pname="$(basename "$(plant_file "$p")" .pbtxt)"
    healthy="${pfile%_damaged.pbtxt}.pbtxt"
    [[ -f "$pfile" ]] || die "no plant file $pfile"
    [[ -f "$healthy" ]] || die "no healthy plant $healthy for $pfile"
    dir="$out/$cname-$pname"
    mkdir -p "$dir"
    echo "aero recover: $cname on $pname: Test 1, Test 2 (recorded), identify, re-design" >&2
    t1="$(pi --controller "$cfile" --plant "$healthy")"
    t2="$(pi --controller "$cfile" --plant "$pfile" --trace-csv "$dir/test2.csv")"
    # Declared: the model the controller was designed on, so that what identification does not
    # beat stays that model (model.pbtxt is then it, and so is its design).
    "$sysid" --input "$dir/test2.csv" --out "$dir/sysid" --model "$AERO_CONFIG_DIR/$design" >"$dir/sysid.log" 2>&1 ||
      { cat "$dir/sysid.log" >&2; echo "aero recover: aero_sysid failed on $dir/test2.csv" >&2; exit 1; }
    t2r="$(pi --controller "$cfile" --plant "$pfile" --design-model "$dir/sysid/design_model.pbtxt")"
    t2true=null b_true=null
    if is_linear "$pfile"; then
      t2true="$(pi --controller "$cfile" --plant "$pfile" --design-model "$pfile")"
      b_true="$(b_of "$pfile")"
    fi
    jq -n --arg c "$cname" --arg p "$pname" --arg h "$(basename "$healthy" .pbtxt)" \
      --argjson t1 "$t1" --argjson t2 "$t2" --argjson t2r "$t2r" --argjson t2true "$t2true" \
      --argjson b_design "$(b_of "$AERO_CONFIG_DIR/$design")" \
      --argjson b_id "$(b_of "$dir/sysid/design_model.pbtxt")" --argjson b_true "$b_true" \
      --arg design "$design" --arg sysid_dir "$cname-$pname/sysid" \
      '{controller: $c, plant: $p, healthy_plant: $h, original_design_model: $design,
        pi_test1: $t1, pi_test2: $t2, pi_test2_redesigned: $t2r,
        pi_test2_true_model: $t2true,
        test2_loss: ($t2 - $t1),
        recovered: (($t2 - $t2r) / ($t2 - $t1)),
        recovered_true_model: (if $t2true == null then null else ($t2 - $t2true) / ($t2 - $t1) end),
        b_original: $b_design, b_identified: $b_id, b_true: $b_true,
        sysid: $sysid_dir}' >"$dir/case.json"
    cases+=("$dir/case.json")
  done
done

jq -s --arg scenario "$scenario" --arg sensors "$sensors" --arg estimator "$estimator" \
  '{scenario: $scenario, sensors: $sensors, estimator: $estimator,
    b_layout: "[b_pp, b_py, b_yp, b_yy]: rows pitch, yaw; columns V0, V1 (Eq. 156)",
    recovered_definition: "(pi_test2 - pi_test2_redesigned) / (pi_test2 - pi_test1)",
    cases: .}' "${cases[@]}" >"$out/recovery.json"

{
  echo "# Closing the loop after Test 2"
  echo
  echo "$scenario, in-process, sensors \`$sensors\`, estimator \`$estimator\`. Test 2 = the damaged"
  echo "plant with the controller as tuned. The re-design changes only the design model (same Q, R,"
  echo "tunings) to \`design_model.pbtxt\` of \`aero_sysid --model linear\` on the recorded Test 2 run."
  echo "recovered = (PI t2 − PI t2 re-designed) / (PI t2 − PI t1), the fraction of the Test 2 loss."
  echo "PI: Eq. 159 [rad² s], lower is better. B: [b_pp b_py; b_yp b_yy]."
  echo
  echo "| controller | plant | PI t1 (healthy) | PI t2 (original design) | PI t2 (re-designed, identified) | recovered | PI t2 (re-designed, true model) | recovered (true model) | identified B |"
  echo "|---|---|---|---|---|---|---|---|---|"
  jq -r '.cases[] | "| \(.controller) | \(.plant) | \(.pi_test1*1000|round/1000) | \(.pi_test2*1000|round/1000) | \(.pi_test2_redesigned*1000|round/1000) | \(.recovered*1000|round/10)% | \(if .pi_test2_true_model == null then "–" else (.pi_test2_true_model*1000|round/1000|tostring) end) | \(if .recovered_true_model == null then "–" else ((.recovered_true_model*1000|round/10|tostring) + "%") end) | [\(.b_identified[0:2]|map(.*10000|round/10000)|join(" ")); \(.b_identified[2:4]|map(.*10000|round/10000)|join(" "))] |"' \
    "$out/recovery.json"
  echo
  echo "## Reading it"
  echo
  jq -r '.cases[] |
    "- \(.controller) on \(.plant): Test 2 costs \(.test2_loss*1000|round/1000) over Test 1; the re-design on the identified model " +
    (if .recovered >= 0 then "recovers \(.recovered*1000|round/10)% of it" else "makes it worse by \(-.recovered*1000|round/10)% of it" end) +
    (if .recovered_true_model == null then
       " (no linear truth to compare with: the plant is nonlinear and its linear fit over Test 1 absorbs dead zones, friction and the asymmetric thrust)."
     else
       "; the exact damaged model recovers \(.recovered_true_model*1000|round/10)%, so the identified model gives " +
       "\(if .recovered_true_model > 0 then (.recovered/.recovered_true_model*1000|round/10|tostring) + "%" else "–" end) of what a new design model can give. " +
       "The remaining \((1-.recovered_true_model)*1000|round/10)% of the loss is not model error: it stays with the exact model and the same Q, R; it is the price of the damaged actuators under this tuning."
     end)' "$out/recovery.json"
  echo
  echo "Per case: \`CONTROLLER-PLANT/test2.csv\` (the recorded run), \`CONTROLLER-PLANT/sysid/\` (report.md,"
  echo "plots, corrected_model.pbtxt, design_model.pbtxt), \`CONTROLLER-PLANT/case.json\`."
} >"$out/recovery.md"
echo "aero recover: wrote $out/recovery.md and $out/recovery.json" >&2
