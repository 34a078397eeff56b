#!/usr/bin/env bash
# tools/aero export --format mcap, read back by the MCAP reader from npm (@mcap/core, with
# Foxglove's OMG IDL deserializer: web/tests/read_mcap.mjs): a lockstep run of the short
# scenario (cascade in charge, lqr in shadow) has, in the MCAP file, every sample the run log
# has, per topic and per controller, with every CRC right, in period order, decoded as the
# IDL says; and the CSV of the same run opens as PlotJuggler wants it (header, time first).
source "$(dirname "${BASH_SOURCE[0]}")/../integration/lib.sh"

run="$TMP/run"
aero_run --out "$run" --scenario short --controller cascade --shadow lqr >"$TMP/run.txt" 2>&1 ||
  fail "the run failed: $(tail -n 5 "$TMP/run.txt")"
summary="$run/summary.json"
export_tool="$AERO_BUILD_DIR/tools/cli/aero_export"
"$export_tool" --log "$run/run.log" --out "$TMP/run.mcap" --format mcap 2>"$TMP/export.txt" ||
  fail "export: $(cat "$TMP/export.txt")"
node "$ROOT/web/tests/read_mcap.mjs" "$TMP/run.mcap" >"$TMP/read.json" 2>"$TMP/read.err" ||
  fail "reading the MCAP back: $(cat "$TMP/read.err")"
echo "read back: $(jq -c '{records, chunks, messages}' "$TMP/read.json")"

# Per stream, what the recorder received is what the MCAP file has.
steps=$(json "$summary" '.steps')
for pair in "aero/sensors plant aero/sensors" "aero/state estimator aero/state" \
            "aero/applied plant aero/applied" "aero/command cascade aero/command/cascade" \
            "aero/command lqr aero/command/lqr"; do
  read -r topic writer channel <<<"$pair"
  want=$(jq -r --arg t "$topic" --arg w "$writer" '.streams[] | select(.topic == $t and .writer == $w) | .received' "$summary")
  got=$(jq -r --arg c "$channel" '.channels[$c].count' "$TMP/read.json")
  [[ "$got" == "$want" && "$want" == "$steps" ]] || fail "$channel: $got messages, the run received $want of $steps"
done
[[ $(jq -r '.channels["aero/sensors"].schema' "$TMP/read.json") == aero::msg::Sensors ]] || fail "sensors' schema name"
# Plant time: the last sensors sample at (steps - 1) periods.
period_ns=$(jq -r '.period_s * 1e9 | round' "$summary")
[[ $(jq -r '.channels["aero/sensors"].last_ns' "$TMP/read.json") == $(( (steps - 1) * period_ns )) ]] ||
  fail "the last sensors sample is not at plant time $(( (steps - 1) * period_ns )) ns"
# The decoded truth agrees with the recorder's own max |pitch|.
max_pitch=$(jq -r '.max_abs_pitch_deg // empty' "$summary")
if [[ -n "$max_pitch" ]]; then
  jq -e --argjson m "$max_pitch" '((.channels["aero/sensors"].max_abs_true_pitch_rad * 180 / 3.141592653589793) - $m) | fabs < 0.05' "$TMP/read.json" >/dev/null ||
    fail "decoded max |pitch| differs from the summary's $max_pitch deg"
fi

# A damaged file is refused by the npm reader itself: one byte flipped in the middle of the
# largest chunk. Found by walking the records (opcode, 8-byte length, content; 0x06 a Chunk):
# the middle of the file can fall on a message index between chunks, which has no CRC of its
# own (only the data section's, which read_mcap.mjs checks apart).
in_chunk=$(node -e '
  const b = require("fs").readFileSync(process.argv[1]);
  let at = 8, best = null;
  while (at + 9 <= b.length) {
    const op = b[at], len = Number(b.readBigUInt64LE(at + 1));
    if (op === 0x06 && (best === null || len > best.len)) best = { at, len };
    if (op === 0x0f) break;  // DataEnd: the summary follows
    at += 9 + len;
  }
  if (best === null) process.exit(1);
  console.log(best.at + 9 + Math.floor(best.len / 2));' "$TMP/run.mcap") || fail "no chunk in the MCAP file"
cp "$TMP/run.mcap" "$TMP/bad.mcap"
printf '\xff' | dd of="$TMP/bad.mcap" bs=1 seek="$in_chunk" conv=notrunc status=none
if node "$ROOT/web/tests/read_mcap.mjs" "$TMP/bad.mcap" >/dev/null 2>"$TMP/bad.err"; then
  fail "a damaged MCAP file read as good"
fi
grep -q "Incorrect chunk CRC" "$TMP/bad.err" || fail "the damaged file failed otherwise: $(head -c 300 "$TMP/bad.err")"
echo "damaged file refused: $(grep -o 'Incorrect chunk CRC[^[]*' "$TMP/bad.err" | head -n 1)"

# PlotJuggler's CSV loader: a header row, the time in seconds as the first column, numbers.
"$export_tool" --log "$run/run.log" --out "$TMP/run.csv" 2>/dev/null || fail "CSV export"
head -n 1 "$TMP/run.csv" | grep -q '^t,' || fail "the CSV does not start with a time column: $(head -n 1 "$TMP/run.csv")"
awk -F, -v steps="$steps" 'NR > 1 { for (i = 1; i <= NF; i++) if ($i !~ /^-?[0-9.eE+-]+$/ && $i != "nan") bad++; rows++; if (NR > 2 && $1 <= last) back++; last = $1 }
  END { exit !(bad == 0 && back == 0 && rows == steps) }' "$TMP/run.csv" ||
  fail "the CSV has non-numeric cells, a time going back, or not one row per period"
pass "MCAP: every sample of every stream, CRCs right, decoded by the npm reader; a damaged file refused; CSV as PlotJuggler reads it"
