#!/usr/bin/env bash
# docs/DESIGN.md's layer diagram is the build's (tools/aero layers --check): the check fails
# when the diagram names a link the build does not have, and when the build links what the
# diagram does not say; every layer of common/ is in it, and a layer links only layers below.
source "$(dirname "$0")/lib.sh"
layers="$ROOT/tools/lib/layers.sh"

"$layers" >"$TMP/now" 2>"$TMP/now.err" || fail "tools/aero layers failed: $(cat "$TMP/now.err")"
# Each library of a layer links only libraries of lower layers.
awk '
  /^layer [0-9]+ / { level = $2 }
  /^layer / || (/^ / && level != "") {
    line = $0; sub(/^(layer [0-9]+)? +/, "", line)
    split(line, side, " ← "); gsub(/ \([^)]*\)/, "", side[1])
    n = split(side[1], libs, ", "); for (i = 1; i <= n; i++) at[libs[i]] = level
    m = split(side[2], used, ", "); for (i = 1; i <= m; i++) links[level, used[i]] = 1
  }
  END {
    for (k in links) {
      split(k, p, SUBSEP)
      if (!(p[2] in at)) { print "links " p[2] ", which is in no layer"; bad = 1 }
      else if (at[p[2]] + 0 >= p[1] + 0) { print "layer " p[1] " links " p[2] " of layer " at[p[2]]; bad = 1 }
    }
    exit bad
  }' "$TMP/now" >"$TMP/order" || fail "the layers are not in order: $(cat "$TMP/order")"
for d in "$ROOT"/common/*/; do
  name=$(basename "$d")
  grep -qE "^(layer [0-9]+)? +(.*, )?$name( \(|,| ←|$)" "$TMP/now" ||
    fail "common/$name is in no layer of: $(cat "$TMP/now")"
done

# DESIGN.md itself.
"$layers" --check >"$TMP/check.out" 2>&1 ||
  fail "docs/DESIGN.md's layers are not the build's (tools/aero layers --write): $(cat "$TMP/check.out")"

# A diagram that says config links sim, which the build does not.
design="$TMP/design.md"
sed -E 's/^(layer 3 +config ← )/\1sim, /' "$ROOT/docs/DESIGN.md" >"$design"
! cmp -s "$design" "$ROOT/docs/DESIGN.md" || fail "no config line in layer 3 to change"
cp "$design" "$TMP/design.before"
rc=0; "$layers" --check --file "$design" >"$TMP/stale.out" 2>&1 || rc=$?
[[ $rc == 1 ]] || fail "a diagram with a link the build lacks must fail the check (exit $rc)"
grep -q '^-layer 3 *config ← sim, estimation' "$TMP/stale.out" &&
  grep -q '^+layer 3 *config ← estimation' "$TMP/stale.out" ||
  fail "the check does not show the difference: $(cat "$TMP/stale.out")"
cmp -s "$design" "$TMP/design.before" || fail "--check wrote to the file"

# A build that changed under the diagram: a copy of the tree in which scoring no longer links
# proto, its DESIGN.md as it is.
tree="$TMP/tree"
mkdir -p "$tree"
(cd "$ROOT" && tar --exclude=node_modules -cf - CMakeLists.txt README.md idl common services \
  tools deploy tests docs web) | tar -C "$tree" -xf -
sed -i -E 's/^(aero_layer\(scoring .*DEPENDS aero_scenario) aero_proto\)$/\1)/' "$tree/common/CMakeLists.txt"
! cmp -s "$tree/common/CMakeLists.txt" "$ROOT/common/CMakeLists.txt" || fail "no scoring layer to change"
rc=0; "$tree/tools/lib/layers.sh" --check >"$TMP/moved.out" 2>&1 || rc=$?
[[ $rc == 1 ]] || fail "a build that no longer links scoring to proto must fail the check (exit $rc)"
grep -q '^- *scoring ← proto, scenario' "$TMP/moved.out" &&
  grep -q '^+layer 2 *bound, scoring ← scenario' "$TMP/moved.out" ||
  fail "the check does not show the build's change: $(cat "$TMP/moved.out")"
pass "docs/DESIGN.md's layers are the build's, and the check fails when either changes"
