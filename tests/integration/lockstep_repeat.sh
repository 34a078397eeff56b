#!/usr/bin/env bash
# Lockstep loses nothing by construction, whatever the machine is doing: RUNS runs of the short
# scenario, each with every sample of every stream (0 lost) and all with one digest.
source "$(dirname "$0")/lib.sh"
runs="${AERO_REPEAT_RUNS:-50}"
first=""
for i in $(seq 1 "$runs"); do
  out="$TMP/run$i"
  rc=0
  aero_run --scenario short --out "$out" >"$out.txt" 2>&1 || rc=$?
  s="$out/summary.json"
  [[ $rc == 0 && -f "$s" ]] || fail "run $i exit $rc: $(tail -n 8 "$out.txt")"
  [[ $(json "$s" .lost_samples) == 0 && $(json "$s" .ok) == true ]] ||
    fail "run $i: lost $(json "$s" .lost_samples): $(problems "$s" | tr '\n' ';')"
  d=$(json "$s" .digest)
  [[ -z "$first" ]] && first="$d"
  [[ "$d" == "$first" ]] || fail "run $i: digest $d, run 1: $first"
  echo "run $i/$runs: ok, digest $d, wall $(json "$s" .wall_s) s" >&2
  rm -rf "$out"  # the logs of a good run are not needed; a failed one is kept for its message
done
pass "$runs lockstep runs: 0 lost, one digest $first"
