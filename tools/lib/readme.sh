#!/usr/bin/env bash
# README's shown output and pictures, from the real commands (tools/aero readme).
#
# A block of shown output sits between two markers and is what COMMAND prints on stdout, run
# from the clone's root:
#   <!-- output: COMMAND -->
#   ```
#   ...
#   ```
#   <!-- /output -->
# A picture is a line `![what](PATH)` after `<!-- figure: COMMAND -->`; COMMAND writes PATH.
# What depends on the machine (the wall time and the real-time factor of a run) is masked
# when checking; every digest, index and count must be what the command prints today.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"

usage() {
  cat <<'USAGE'
usage: tools/aero readme [--check] [--file README.md]

Runs every command whose output or picture README (or --file's: docs/DESIGN.md's layer
diagram) shows and writes it in (the file is replaced only once every command has succeeded).
--check writes nothing: it exits 1 and shows the difference when a block differs from what its
command prints now (the wall time and the real-time factor excepted), or a picture is missing.
USAGE
}

check=0 readme="$ROOT/README.md"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --help|-h) usage; exit 0 ;;
    --check) check=1; shift ;;
    --file) [[ $# -ge 2 ]] || { echo "aero readme: --file needs a path" >&2; exit 2; }
            readme="$2"; shift 2 ;;
    *) echo "aero readme: unknown option '$1' (tools/aero readme --help)" >&2; exit 2 ;;
  esac
done
[[ -f "$readme" ]] || { echo "aero readme: no file $readme" >&2; exit 2; }
# What regenerates this file, for the message of a failed check.
regenerate="tools/aero readme"
case "$(realpath "$readme")" in
  "$(realpath "$ROOT/README.md")") ;;
  "$(realpath "$ROOT")"/*) regenerate+=" --file $(realpath --relative-to="$ROOT" "$readme")" ;;
  *) regenerate+=" --file $readme" ;;
esac

# The machine's part of a line, the same on every machine once masked.
mask() { sed -E 's/wall [0-9.]+ s \([0-9.]+x real time\)/wall (this machine)/g'; }

picture_line='^!\[[^]]*\]\(([^)]*)\)'  # ![what](PATH)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
out="$tmp/readme" differs=0 blocks=0 lineno=0

# run_block LINE COMMAND: runs it, writes the new block to $out, keeps the old in $tmp/old.
run_block() {
  echo "aero readme: $readme:$1: $2" >&2
  if ! (cd "$ROOT" && bash -c "$2") >"$tmp/new" 2>"$tmp/err"; then
    echo "aero readme: $readme:$1: the command failed:" >&2
    tail -n 20 "$tmp/err" >&2
    exit 1
  fi
  # As a reader of README sees it: paths under the clone relative to it (the command ran
  # there), no blank lines around the output.
  sed -e "s#$ROOT/##g" "$tmp/new" | sed -e '/./,$!d' | sed -e ':a' -e '/^\n*$/{$d;N;ba' -e '}' >"$tmp/shown"
  mv "$tmp/shown" "$tmp/new"
  { echo '```'; cat "$tmp/new"; echo '```'; } >>"$out"
}

exec 3<"$readme"
while IFS= read -r line <&3; do
  lineno=$((lineno + 1))
  printf '%s\n' "$line" >>"$out"
  if [[ "$line" =~ ^'<!-- output: '(.*)' -->'$ ]]; then
    start=$lineno cmd="${BASH_REMATCH[1]}" blocks=$((blocks + 1))
    : >"$tmp/old"
    closed=0
    while IFS= read -r line <&3; do
      lineno=$((lineno + 1))
      if [[ "$line" == '<!-- /output -->' ]]; then closed=1; break; fi
      [[ "$line" == '```' ]] || printf '%s\n' "$line" >>"$tmp/old"
    done
    ((closed)) || { echo "aero readme: $readme:$start: no <!-- /output --> after it" >&2; exit 2; }
    run_block "$start" "$cmd"
    printf '%s\n' "$line" >>"$out"
    if ! diff -u --label "$readme:$start" --label "now: $cmd" \
        <(mask <"$tmp/old") <(mask <"$tmp/new") >"$tmp/diff"; then
      differs=$((differs + 1))
      ((check)) && cat "$tmp/diff"
    fi
  elif [[ "$line" =~ ^'<!-- figure: '(.*)' -->'$ ]]; then
    start=$lineno cmd="${BASH_REMATCH[1]}" blocks=$((blocks + 1))
    IFS= read -r line <&3 || line=""
    lineno=$((lineno + 1))
    printf '%s\n' "$line" >>"$out"
    [[ "$line" =~ $picture_line ]] ||
      { echo "aero readme: $readme:$start: a figure marker must be followed by ![...](PATH)" >&2; exit 2; }
    picture="${BASH_REMATCH[1]}"
    if ((check)); then
      [[ -s "$(dirname "$readme")/$picture" ]] || { echo "missing picture: $picture ($readme:$start)"; differs=$((differs + 1)); }
    else
      echo "aero readme: $readme:$start: $cmd" >&2
      (cd "$ROOT" && bash -c "$cmd") >"$tmp/err" 2>&1 ||
        { echo "aero readme: $readme:$start: the command failed:" >&2; tail -n 20 "$tmp/err" >&2; exit 1; }
      [[ -s "$(dirname "$readme")/$picture" ]] ||
        { echo "aero readme: $readme:$start: '$cmd' did not write $picture" >&2; exit 1; }
    fi
  fi
done
exec 3<&-
((blocks > 0)) || { echo "aero readme: $readme has no <!-- output: ... --> or <!-- figure: ... --> marker" >&2; exit 2; }

if ((check)); then
  if ((differs > 0)); then
    echo "aero readme: $differs of $blocks shown outputs differ from what their commands print ($regenerate regenerates them)" >&2
    exit 1
  fi
  echo "aero readme: $blocks shown outputs are what their commands print"
else
  cp "$out" "$readme.new" && mv "$readme.new" "$readme"
  echo "aero readme: $blocks blocks regenerated ($differs changed)"
fi
