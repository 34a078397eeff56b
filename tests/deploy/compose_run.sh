# deploy/compose as docker-compose reads it (`docker-compose config`): every service's command
# run as its own process with the service's environment, in a network namespace of its own
# at the service's address on a bridge the test made (as the compose network gives each
# container), the installed programs standing for the image's (both are `cmake --install`),
# read-only volumes the files they mount, writable ones the test's own. Each service's health
# check, run as compose would, passes once its process is ready; the run's summary is ok.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
COMPOSE="$ROOT/deploy/compose/docker-compose.yml"
if command -v docker-compose >/dev/null; then dc=(docker-compose); else dc=(docker compose); fi
"${dc[@]}" -f "$COMPOSE" config >"$TMP/compose.yml" 2>"$TMP/compose.err" ||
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

wait_exit plant 600
((RC == 0)) || fail "the plant exited $RC: $(tail -3 "$TMP/logs/plant.log")"
wait_exit recorder 60
for s in $services; do [[ $s == plant || $s == recorder ]] || wait_exit "$s" 30; done
! healthy plant || fail "the plant's health check still passes after it ended"
summary=$(find "$TMP/volumes/recorder" -name summary.json)
[[ -n "$summary" ]] || fail "no summary.json in the recorder's volume: $(tail -3 "$TMP/logs/recorder.log")"
[[ $(json "$summary" .ok) == true ]] || fail "the compose run is not ok: $(json "$summary" '.problems | join("; ")')"
pass "the compose loop over its bridge: $(json "$summary" .scenario), $(json "$summary" '.controllers | keys | join(",")'), ok, lost $(json "$summary" .lost_samples), wall $(json "$summary" .wall_s) s"
