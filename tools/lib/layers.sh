#!/usr/bin/env bash
# The layers of our own libraries and what the programs link, from the CMake graph
# (tools/aero layers). docs/DESIGN.md shows what it prints as a generated block, checked and
# rewritten by tools/lib/readme.sh like README's shown output.
#
# A fresh configure in a scratch directory gives the link graph (cmake --graphviz) and where each
# target is defined (the CMake file API's codemodel). Kept: the libraries and programs defined
# outside tests/, and the links between them (not Eigen, Protobuf, ...). A library's layer is 0
# when it links none of ours, else one above the highest it links. Each line names what its
# libraries link directly, less what one of those already brings (the transitive reduction).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"

usage() {
  cat <<'USAGE'
usage: tools/aero layers [--check | --write] [--file docs/DESIGN.md]

Prints what each program in services/ and tools/cli/ links, then the layers of the project's
libraries, highest first, from the build's own graph (a configure in a scratch directory; the
build tree is not touched). Each line: libraries ← what they link directly,
less what one of those already links.
  --check   DESIGN.md's block under <!-- output: tools/aero layers --> is what this prints
            now; exits 1 and shows the difference when not (tools/aero readme --check --file)
  --write   writes it in (tools/aero readme --file)
USAGE
}

mode=print design="$ROOT/docs/DESIGN.md"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --help|-h) usage; exit 0 ;;
    --check) mode=check; shift ;;
    --write) mode=write; shift ;;
    --file) [[ $# -ge 2 ]] || { echo "aero layers: --file needs a path" >&2; exit 2; }
            design="$2"; shift 2 ;;
    *) echo "aero layers: unknown option '$1' (tools/aero layers --help)" >&2; exit 2 ;;
  esac
done
# The block in DESIGN.md is one of readme.sh's: it runs the marker's command and compares.
case "$mode" in
  check) exec "$ROOT/tools/lib/readme.sh" --check --file "$design" ;;
  write) exec "$ROOT/tools/lib/readme.sh" --file "$design" ;;
esac

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/build/.cmake/api/v1/query"
touch "$tmp/build/.cmake/api/v1/query/codemodel-v2"
# The per-target files would be thousands; only the whole graph is read.
printf 'set(GRAPHVIZ_GENERATE_PER_TARGET FALSE)\nset(GRAPHVIZ_GENERATE_DEPENDERS FALSE)\n' \
  >"$tmp/build/CMakeGraphVizOptions.cmake"
cmake -S "$ROOT" -B "$tmp/build" -G Ninja --graphviz="$tmp/graph.dot" >"$tmp/cmake.log" 2>&1 ||
  { cat "$tmp/cmake.log" >&2; echo "aero layers: configure failed" >&2; exit 1; }

# Where each of our targets is defined: "name folder", one a line.
jq -r '.configurations[0] as $c | $c.targets[] | "\(.name) \($c.directories[.directoryIndex].source)"' \
  "$tmp/build/.cmake/api/v1/reply"/codemodel-v2-*.json >"$tmp/dirs"

awk -v dirs="$tmp/dirs" '
  function short(t) { sub(/^(aero|tool)_/, "", t); return t }
  # reaches(a, b): b is linked by a, directly or through what a links.
  function reaches(a, b,   d, n, i) {
    n = split(deps[a], d, " ")
    for (i = 1; i <= n; i++) if (d[i] == b || reaches(d[i], b)) return 1
    return 0
  }
  function level(t,   d, n, i, l, m) {
    if (t in lvl) return lvl[t]
    m = 0; n = split(deps[t], d, " ")
    for (i = 1; i <= n; i++) { l = level(d[i]) + 1; if (l > m) m = l }
    return lvl[t] = m
  }
  # What t links directly, less what another of them already links; sorted, comma-separated.
  function reduced(t,   d, n, i, j, keep, out, k, s, x) {
    n = split(deps[t], d, " "); k = 0
    for (i = 1; i <= n; i++) {
      keep = 1
      for (j = 1; j <= n; j++) if (j != i && reaches(d[j], d[i])) keep = 0
      if (!keep) continue
      x = short(d[i])
      for (j = k; j >= 1 && out[j] > x; j--) out[j + 1] = out[j]
      out[j + 1] = x; k++
    }
    s = ""
    for (i = 1; i <= k; i++) s = s (i > 1 ? ", " : "") out[i]
    return s
  }
  BEGIN { while ((getline line < dirs) > 0) { split(line, f, " "); dir[f[1]] = f[2] } }
  /^ *"node[0-9]+" \[ label = / {
    match($0, /"node[0-9]+"/); id = substr($0, RSTART + 1, RLENGTH - 2)
    match($0, /label = "[^"]*"/); name = substr($0, RSTART + 9, RLENGTH - 10)
    kind = ($0 ~ /shape = egg/) ? "program" : ($0 ~ /octagon|pentagon/) ? "library" : ""
    if (kind != "" && (name in dir) && dir[name] !~ /^tests(\/|$)/) { named[id] = name; is[name] = kind }
    next
  }
  /^ *"node[0-9]+" -> "node[0-9]+"/ {
    split($0, q, "\""); a = q[2]; b = q[4]
    if ((a in named) && (b in named) && is[named[b]] == "library" && !((a SUBSEP b) in seen)) {
      seen[a, b] = 1; deps[named[a]] = deps[named[a]] " " named[b]
    }
  }
  # One record a target: sort key (programs, then the layers from the top), column, name, links.
  END {
    for (t in is) {
      if (is[t] == "library")
        printf "1 %02d\tlayer %d\t%s\t%s\n", 99 - level(t), level(t),
               short(t) (dir[t] == "common" ? "" : " (" dir[t] "/)"), reduced(t)
      else
        printf "0 %s\t%s/\t%s\t%s\n", dir[t], dir[t], short(t), reduced(t)
    }
  }
' "$tmp/graph.dot" | LC_ALL=C sort -t $'\t' -k1,1 -k4,4 -k3,3 |
# Targets of one column that link the same are one group, the groups in order of their first name.
awk -F '\t' -v OFS='\t' '
  function flush() { if (names != "") print key, first, col, names (links == "" ? "" : " ← " links) }
  {
    if ($1 == key && $4 == links) { names = names ", " $3; next }
    flush()
    key = $1; col = $2; links = $4; names = $3; first = $3
  }
  END { flush() }
' | LC_ALL=C sort -t $'\t' -k1,1 -k2,2 |
awk -F '\t' '{ printf "%-12s%s\n", ($3 == col ? "" : $3), $4; col = $3 }'
