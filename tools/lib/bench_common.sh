# What tools/lib/bench.sh and bench_secure.sh read off a run directory, in one place.

# The plant's own start-up count (from its start to period 0); null when it never got there
# (a start that timed out).
startup_ms() {
  local ms; ms=$(sed -n 's/.*every process matched in \([0-9]*\) ms.*/\1/p' "$1/logs/plant.log" 2>/dev/null | head -n1)
  echo "${ms:-null}"
}

cpu_json() {  # run dir -> {"process": cpu_fraction_of_one_core}
  local dir="$1" wall; wall=$(jq .wall_s "$dir/summary.json")
  for f in "$dir"/logs/*.log; do
    local line; line=$(grep -o 'cpu: user [0-9.]* s, system [0-9.]* s' "$f" | tail -n1) || true
    [[ -n "$line" ]] || continue
    echo "$line" | awk -v n="$(basename "$f" .log)" -v w="$wall" \
      '{ printf "\"%s\": %.3f\n", n, ($3 + $6) / (w > 0 ? w : 1) }'
  done | paste -sd, | sed 's/^/{/; s/$/}/'
}
