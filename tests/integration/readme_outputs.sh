#!/usr/bin/env bash
# README shows what its commands print today (tools/aero readme --check); the check itself
# fails on a changed digest and passes a different wall time.
source "$(dirname "$0")/lib.sh"
readme="$ROOT/tools/lib/readme.sh"
fence='```'
printf '%s\n' '<!-- output: echo "digest 551e47439b3b9a47 wall 9.50 s (8.4x real time)" -->' \
  "$fence" 'digest 551e47439b3b9a47 wall 117.01 s (0.7x real time)' "$fence" '<!-- /output -->' \
  >"$TMP/same.md"
"$readme" --check --file "$TMP/same.md" >"$TMP/same.out" 2>&1 ||
  fail "another machine's wall time must not count as a difference: $(cat "$TMP/same.out")"
sed 's/^digest 551e47439b3b9a47/digest d6ce0fcd7f85ee8a/' "$TMP/same.md" >"$TMP/stale.md"
cp "$TMP/stale.md" "$TMP/stale.before"
rc=0; "$readme" --check --file "$TMP/stale.md" >"$TMP/stale.out" 2>&1 || rc=$?
[[ $rc == 1 ]] || fail "a stale digest must fail the check (exit $rc)"
grep -q '^-digest d6ce0fcd7f85ee8a' "$TMP/stale.out" && grep -q '^+digest 551e47439b3b9a47' "$TMP/stale.out" ||
  fail "the check does not show the difference: $(cat "$TMP/stale.out")"
cmp -s "$TMP/stale.md" "$TMP/stale.before" || fail "--check wrote to the file"
"$readme" --file "$TMP/stale.md" >/dev/null 2>&1 || fail "regenerating failed"
grep -q '^digest 551e47439b3b9a47 wall 9.50 s' "$TMP/stale.md" || fail "regenerating did not write the output: $(cat "$TMP/stale.md")"
printf '%s\n' '<!-- output: false -->' "$fence" 'x' "$fence" '<!-- /output -->' >"$TMP/fails.md"
cp "$TMP/fails.md" "$TMP/fails.before"
rc=0; "$readme" --file "$TMP/fails.md" >/dev/null 2>&1 || rc=$?
[[ $rc == 1 ]] && cmp -s "$TMP/fails.md" "$TMP/fails.before" || fail "a failing command must exit 1 and leave the file as it was (exit $rc)"
# README itself.
"$readme" --check || fail "README shows output its commands no longer print (tools/aero readme regenerates it)"
pass "README's shown outputs are what their commands print"
