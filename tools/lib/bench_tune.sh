#!/usr/bin/env bash
# tools/aero bench_tune (and the "tune" part of tools/aero bench): how long a tune of one
# family over the table's six cases takes (target: under 10 min on this 2-core VM), once from
# nothing (the six bounds computed first) and once with them kept (the search alone), with its
# progress line. Seconds from one run: the machine is shared, so the load beside it is given.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="${AERO_BUILD_DIR:-$ROOT/build}"
out="$ROOT/out/bench/tune"
family=lqr
evaluations=300
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --family) family="$2"; shift 2 ;;
    --evaluations) evaluations="$2"; shift 2 ;;
    --help|-h)
      cat <<'USAGE'
usage: tools/aero bench_tune [--out DIR] [--family lqr] [--evaluations 300]

Writes DIR/tune.json: tools/aero tune FAMILY over the table's six cases (the default tune) run
twice, cold (its own empty bound cache: the six bounds computed, then the search) and warm (the
bounds read back: the search alone): wall seconds of each, of the bounds and of the search, the
candidates tried, the objective before and after, how many progress lines it printed, the load
average beside it, and whether the cold tune took under 600 s. The tuned files go to DIR.
USAGE
      exit 0 ;;
    *) echo "aero bench_tune: unknown option '$1'" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
rm -rf "$out/cache" "$out/${family}_tuned.pbtxt"
load_before=$(cut -d' ' -f1 /proc/loadavg)
one() {  # $1: cold|warm
  local start end
  start=$(date +%s.%N)
  "$BUILD/tools/cli/aero_tune" "$family" --evaluations "$evaluations" --cache "$out/cache" \
    --out "$out/${family}_tuned.pbtxt" --overwrite --report none --json \
    > "$out/$1.json" 2> "$out/$1.progress"
  end=$(date +%s.%N)
  jq --arg wall "$(awk -v a="$start" -v b="$end" 'BEGIN { print b - a }')" \
     --arg lines "$(grep -c 'generation' "$out/$1.progress" || true)" \
     '{wall_s: ($wall | tonumber), bound_s: .bound_seconds, search_s: (.seconds - .bound_seconds),
       evaluations, generations, start_objective, tuned_objective,
       progress_lines: ($lines | tonumber)}' "$out/$1.json"
}
echo "aero bench: tune $family, six cases, cold" >&2
cold=$(one cold)
echo "aero bench: tune $family, six cases, warm" >&2
warm=$(one warm)
jq -n --arg family "$family" --argjson cold "$cold" --argjson warm "$warm" \
   --arg load "$load_before" --arg after "$(cut -d' ' -f1 /proc/loadavg)" --arg cores "$(nproc)" \
   '{family: $family, cases: 6, cores: ($cores | tonumber),
     load_average_before: ($load | tonumber), load_average_after: ($after | tonumber),
     target_s: 600, cold: $cold, warm: $warm, cold_under_target: ($cold.wall_s < 600)}' \
   > "$out/tune.json"
cat "$out/tune.json"
