#!/usr/bin/env bash
# The live view in a real browser, during a real run: tools/aero watch --operator on a
# lockstep 240 s hover (cascade in charge, lqr in shadow), Debian's headless Chromium driven by
# playwright-core (web/tests/watch_page.mjs): the controllers are listed, their numbers move,
# the select button puts lqr in charge as the plant answers, and the run stays ok. The page,
# the watch and Chromium live in a network namespace of this test's own (the run in its own
# inside it, as always); the screenshot is kept in build/Testing/watch/.
if [[ "${AERO_TEST_NETNS:-}" != 1 ]]; then exec env AERO_TEST_NETNS=1 unshare -n bash "$0" "$@"; fi
ip link set lo up
source "$(dirname "${BASH_SOURCE[0]}")/../fault/lib.sh"

artefacts="$AERO_BUILD_DIR/Testing/watch"
mkdir -p "$artefacts"
run="$TMP/run"
mkdir -p "$run"
# Long enough that the page sees the run going on any machine: under CI's load the page's
# first numbers came at period 39389 of lockstep Test 1's 40000, and the counts it watched
# stopped with the run.
hover "$TMP/hover240.pbtxt" 240.0
start_run "$run" --scenario "$TMP/hover240.pbtxt" --controller cascade --shadow lqr
"$ROOT/tools/lib/watch.sh" --run "$run" --port 8470 --operator >"$TMP/watch.log" 2>&1 &
CLEANUP_PIDS+=($!)
for _ in $(seq 1 100); do grep -q "aero_watch: http://" "$TMP/watch.log" && break; sleep 0.1; done
grep -q "aero_watch: http://127.0.0.1:8470/ (operator" "$TMP/watch.log" || fail "the watch did not start: $(cat "$TMP/watch.log")"

# The frames the page reads hold to their schema (WatchFrame, common/config/tool_output.proto).
node "$ROOT/web/tests/watch_frames.mjs" ws://127.0.0.1:8470/ws "$TMP" 2>"$TMP/frames.err" \
  || fail "frames: $(cat "$TMP/frames.err")"
"$AERO_BUILD_DIR/tools/cli/aero_json_check" watch_frame "$TMP/hello.json" "$TMP/frame.json" \
  >/dev/null 2>"$TMP/frames.err" || fail "a frame breaks its schema: $(cat "$TMP/frames.err")"

node "$ROOT/web/tests/watch_page.mjs" http://127.0.0.1:8470/ "$artefacts/watch_page.png" lqr \
  >"$TMP/page.json" 2>"$TMP/page.err" || fail "the page: $(cat "$TMP/page.err") (watch log: $(tail -n 5 "$TMP/watch.log"))"
cp "$TMP/page.json" "$artefacts/watch_page.json"
echo "page: $(cat "$TMP/page.json")"
[[ -s "$artefacts/watch_page.png" ]] || fail "no screenshot"

wait_run
summary="$run/summary.json"
((RC == 0)) || fail "the run was not ok (exit $RC): $(problems "$summary" | head -n 3)"
# The plant's own record: the select came, and lqr ended in charge.
has_event "$summary" "select (request [0-9]*): in charge lqr" || fail "no applied select in the plant's events: $(events "$summary")"
[[ $(json "$summary" '.controllers.lqr.role') == active ]] || fail "lqr is not in charge at the end"
grep -q "select lqr: exit 0" "$TMP/watch.log" || fail "the watch did not log aero_ctl's answer"
pass "the page listed cascade and lqr, their numbers moved, its select put lqr in charge (the plant's answer); screenshot $artefacts/watch_page.png"
