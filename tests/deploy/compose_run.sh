# deploy/compose as docker-compose reads it (`docker-compose config`): every service's command
# run as its own process with the service's environment, in a network namespace of its own
# at the service's address on a bridge the test made (as the compose network gives each
# container), the installed programs standing for the image's (both are `cmake --install`),
# read-only volumes the files they mount, writable ones the test's own. Each service's health
# check, run as compose would, passes once its process is ready. A shadow controller killed
# and restarted at once (restart: on-failure) rejoins; the summary misses at most its commands
# while it was dead.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
COMPOSE="$ROOT/deploy/compose/docker-compose.yml"
if command -v docker-compose >/dev/null; then dc=(docker-compose); else dc=(docker compose); fi
# hover20 (20 s), not the default test1 (80 s): long enough for the restart below, and a
# quarter of the exposure to this shared machine's stalls (once, at load 11, both controllers
# missed a lockstep period by more than the 1 s step timeout, 63 s into test1).
AERO_SCENARIO=hover20 "${dc[@]}" -f "$COMPOSE" config >"$TMP/compose.yml" 2>"$TMP/compose.err" ||
  fail "docker-compose config: $(cat "$TMP/compose.err")"
pass "${dc[*]} config: $(grep -c '^  [a-z]' <(sed -n '/^services:/,/^[a-z]/p' "$TMP/compose.yml")) services"
/usr/bin/python3 -c 'import json, sys, yaml; json.dump(yaml.safe_load(sys.stdin), sys.stdout)' \
  <"$TMP/compose.yml" >"$TMP/compose.json"
install_prefix
services=$(jq -r '.services | keys[]' "$TMP/compose.json")

# The container's paths on this machine: a read-only volume is its source; a writable one is
# the test's own directory; the container's own /tmp is the service's.
path_map() {  # SERVICE -> lines "container-path<TAB>host-path"
  jq -r --arg s "$1" '.services[$s].volumes[] | (if type == "string" then split(":") else [.source, .target, (if .read_only then "ro" else "rw" end)] end) | @tsv' \
    "$TMP/compose.json" | while IFS=$'\t' read -r src dst mode; do
    if [[ "$mode" == ro ]]; then printf '%s\t%s\n' "$dst" "$src"
    else mkdir -p "$TMP/volumes/$1$dst"; printf '%s\t%s\n' "$dst" "$TMP/volumes/$1$dst"; fi
  done
  mkdir -p "$TMP/containers/$1/tmp"
  printf '%s\t%s\n' /tmp "$TMP/containers/$1/tmp"
}
map() {  # SERVICE WORD: the word with a container path replaced by its host path
  local w="$2" dst src
  while IFS=$'\t' read -r dst src; do
    if [[ "$w" == "$dst" || "$w" == "$dst"/* ]]; then w="$src${w#"$dst"}"; break; fi
    if [[ "$w" == *"=$dst" || "$w" == *"=$dst"/* ]]; then w="${w%%=*}=$src${w#*="$dst"}"; break; fi
  done <"$TMP/map.$1"
  printf '%s\n' "$w"
}

make_bridge
for s in $services; do
  path_map "$s" >"$TMP/map.$s"
  ip=$(jq -r --arg s "$s" '.services[$s].networks.aero.ipv4_address' "$TMP/compose.json")
  [[ "$ip" == 10.231.10.* ]] || fail "service $s has no address of its own on the network aero: $ip"
  add_host "$s" "$ip/24"
  mapfile -t envs < <(jq -r --arg s "$s" '.services[$s].environment | to_entries[] | "\(.key)=\(.value)"' "$TMP/compose.json")
  mapfile -t cmd < <(jq -r --arg s "$s" '.services[$s].command[]' "$TMP/compose.json")
  args=()
  for w in "${envs[@]}"; do args+=("$(map "$s" "$w")"); done
  args+=(PATH="$PREFIX/bin:/usr/bin:/bin")
  for w in "${cmd[@]}"; do args+=("$(map "$s" "$w")"); done
  printf '%s\0' "${args[@]}" >"$TMP/command.$s"
  start "$s" on "$s" env -i "${args[@]}"
done
pass "started: $(echo $services)"

# healthy SERVICE: the service's own health check (CMD-SHELL) passes, run as compose runs it.
healthy() {
  local test; test=$(jq -r --arg s "$1" '.services[$s].healthcheck.test | if .[0] == "CMD-SHELL" then .[1] else error("not CMD-SHELL") end' "$TMP/compose.json")
  # `config` prints compose's escape $$ as it is; the container gets one $. The path is the
  # container's /tmp.
  test=${test//\$\$/\$}
  test=${test//\/tmp\//$TMP/containers/$1/tmp/}
  sh -c "$test"
}
for s in $services; do
  ok=0
  for _ in $(seq 1 600); do healthy "$s" && { ok=1; break; }; sleep 0.1; done
  ((ok)) || fail "$s never healthy: $(tail -3 "$TMP/logs/$s.log")"
done
pass "every service healthy by its own health check"

# restart: on-failure, as docker does it: the shadow controller killed, started again at once
# in its own container (its namespace, its /tmp) with its command. Over UDP alone it rejoins
# at once (deploy/systemd's RestartSec=4s is for shared memory: docs/DESIGN.md).
kill -9 "${PIDS[controller-lqr]}"
wait "${PIDS[controller-lqr]}" 2>/dev/null || true
sleep 0.1
mapfile -d '' -t args <"$TMP/command.controller-lqr"
start controller-lqr-restarted on controller-lqr env -i "${args[@]}"
wait_for "$TMP/logs/controller-lqr-restarted.log" "answering from this period on" 60
for _ in $(seq 1 100); do healthy controller-lqr && break; sleep 0.1; done
healthy controller-lqr || fail "the restarted controller-lqr is not healthy"
pass "controller-lqr killed and restarted at once: answering again, healthy"

wait_exit plant 600
((RC == 0)) || fail "the plant exited $RC: $(tail -3 "$TMP/logs/plant.log")"
wait_exit recorder 60
for s in $services controller-lqr-restarted; do
  [[ $s == plant || $s == recorder || $s == controller-lqr ]] || wait_exit "$s" 30
done
! healthy plant || fail "the plant's health check still passes after it ended"
summary=$(find "$TMP/volumes/recorder" -name summary.json)
[[ -n "$summary" ]] || fail "no summary.json in the recorder's volume: $(tail -3 "$TMP/logs/recorder.log")"
# Lockstep waits up to the step timeout (1 s) for every live controller: a shadow back within
# it answers the very period the plant waits on, and nothing is missing. Later, it misses the
# periods it was dead, in one gap, and nothing else may be missing.
gaps=$(jq -r '.streams[] | select(.writer == "lqr") | .gaps | length' "$summary")
if [[ $(json "$summary" .ok) == true ]]; then
  back="back within the step timeout: nothing missing"
else
  [[ $(json "$summary" '.problems | length') == 1 && $(json "$summary" '.problems[0]') == *"aero/command samples from lqr"* && $gaps == 1 ]] ||
    fail "the compose run: $(json "$summary" '.problems | join("; ")'); lqr's gaps: $gaps"
  back="missing only lqr's $(jq -r '.streams[] | select(.writer == "lqr") | .missing' "$summary") periods while it was dead"
fi
[[ $(json "$summary" .controllers.cascade.role) == active && $(json "$summary" .failovers) == 0 ]] ||
  fail "the shadow's restart moved the motors: $(json "$summary" '.events | join("; ")')"
# One /dev/shm for every service here, but each its own network namespace: no data sharing
# between them (dds/data_sharing.h), the transports by themselves.
for f in "$TMP"/logs/*.log; do
  n=$(sed -n 's/.*data sharing: reads \([0-9]*\) writers.*/\1/p' "$f" | tail -n1)
  [[ -z "$n" || "$n" == 0 ]] || fail "$(basename "$f" .log) reads $n writers by data sharing across containers"
done
pass "the compose loop over its bridge: $(json "$summary" .scenario), cascade in charge, 0 failovers, lost on the way $(json "$summary" .lost_in_transit); lqr $back; wall $(json "$summary" .wall_s) s"
