# Helpers of the security tests: a lab of their own, the loop in a private network namespace
# (the launcher's), and aero_rogue, a participant that is not ours, inside that namespace.
source "$(dirname "${BASH_SOURCE[0]}")/../fault/lib.sh"
: "${AERO_ROGUE:?set by ctest}"
SECURE="$ROOT/tools/lib/secure.sh"
# A failed test keeps its runs' logs, summaries and rogue reports (not the labs' keys) in
# build/Testing/secure/<test>/, and says where: a run that failed cannot be looked at again.
keep_on_failure() {
  local rc=$? keep p
  # Nothing outlives a test: its rogues, and a run still going (the launcher stops its own).
  for p in "${ROGUES[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  if [[ -n "${RUN_PID:-}" ]] && kill -0 "$RUN_PID" 2>/dev/null; then
    kill -INT "$RUN_PID" 2>/dev/null || true
    wait "$RUN_PID" 2>/dev/null || true
  fi
  if ((rc != 0)); then
    keep="$AERO_BUILD_DIR/Testing/secure/$(basename "$0" .sh)"
    rm -rf "$keep" && mkdir -p "$keep"
    (cd "$TMP" && find . \( -path '*/logs/*' -o -name '*.json' -o -name '*.err' -o -name '*.stdout' \
      -o -name '*.out' \) -exec cp --parents {} "$keep" \; 2>/dev/null) || true
    echo "logs of the failed runs: $keep" >&2
  fi
  rm -rf "$TMP"
}
trap keep_on_failure EXIT
BIN="$AERO_BUILD_DIR/bin"
TWO62=4611686018427387904  # 2^62: a command "from the future" that used to hide every real one

# make_lab DIR [ARGS...]: a new lab (tools/aero secure init).
make_lab() {
  local dir="$1"; shift
  "$SECURE" init --out "$dir" "$@" >"$TMP/init.log" 2>&1 || fail "secure init: $(cat "$TMP/init.log")"
}

# forge_governance LAB OUT: the lab's governance with aero/command and aero/select free of
# write access control, signed by the lab's own permissions CA. A participant that runs with it
# creates writers its permissions do not allow: what one that skips its local permission check
# (a patched Fast DDS) would do. The other participants still check its permissions.
forge_governance() {
  local rule
  rule() {
    printf '        <topic_rule><topic_expression>%s</topic_expression>' "$1"
    printf '<enable_discovery_protection>true</enable_discovery_protection>'
    printf '<enable_liveliness_protection>true</enable_liveliness_protection>'
    printf '<enable_read_access_control>true</enable_read_access_control>'
    printf '<enable_write_access_control>false</enable_write_access_control>'
    printf '<metadata_protection_kind>SIGN</metadata_protection_kind>'
    printf '<data_protection_kind>NONE</data_protection_kind></topic_rule>\n'
  }
  awk -v a="$(rule aero/command)" -v b="$(rule aero/select)" \
    '/<topic_access_rules>/ { print; print a; print b; next } { print }' \
    "$1/governance.xml" > "$2.xml"
  openssl smime -sign -text -in "$2.xml" -out "$2" \
    -signer "$1/ca/private/permissions_ca/permissions_ca.pem" \
    -inkey "$1/ca/private/permissions_ca/permissions_ca.key" 2>/dev/null || fail "cannot forge"
  grep -q "<enable_write_access_control>false" "$2.xml" || fail "the forged governance is not forged"
}

# launch_bg OUT ARGS...: the launcher in the background (RUN_PID); returns once the run's
# network namespace exists, before the plant starts, so a rogue can be there from period 0.
launch_bg() {
  local out="$1"; shift
  mkdir -p "$out"
  env --default-signal=INT "$ROOT/tools/lib/launch.sh" --out "$out" "$@" >"$out.stdout" 2>&1 &
  RUN_PID=$!
  for _ in $(seq 1 200); do
    [[ -f "$out/launcher.pid" ]] && return 0
    kill -0 "$RUN_PID" 2>/dev/null || fail "the run ended before it started: $(cat "$out.stdout")"
    sleep 0.05
  done
  fail "the run did not start"
}

# rogue_bg OUT NAME ARGS...: aero_rogue in the run's namespace and domain, in the background;
# its report in OUT/NAME.json, its log in OUT/NAME.err; its pid appended to ROGUES.
# nsenter and env exec: the pid is the rogue's own, so stop_rogues reaches it.
ROGUES=()
rogue_bg() {
  local out="$1" name="$2"; shift 2
  nsenter --net="/proc/$(cat "$out/launcher.pid")/ns/net" env AERO_DOMAIN_ID="$AERO_DOMAIN_ID" \
    "$AERO_ROGUE" "$@" >"$out/$name.json" 2>"$out/$name.err" &
  ROGUES+=($!)
  sleep 0.4  # not two handshakes at the same instant (tools/lib/launch.sh, stagger)
}
# stop_rogues: each rogue is told to stop (it prints its report) and waited for.
stop_rogues() {
  local p
  for p in "${ROGUES[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${ROGUES[@]}"; do wait "$p" || true; done
  ROGUES=()
}

# wait_running OUT: until the run's plant has begun period 0.
wait_running() {
  for _ in $(seq 1 600); do
    grep -q "running .* steps" "$1/logs/plant.log" 2>/dev/null && return 0
    kill -0 "$RUN_PID" 2>/dev/null || fail "the run ended before it ran: $(tail -n 5 "$1/logs/plant.log")"
    sleep 0.1
  done
  fail "the run did not start: $(tail -n 5 "$1/logs/plant.log")"
}

# rogue OUT NAME JQ: one value of a rogue's report (its last line: Fast DDS may log before).
rogue() { tail -n 1 "$1/$2.json" | jq -r "$3"; }

# in_netns CMD...: a command in a new private network namespace of its own.
in_netns() { unshare -n bash -c 'ip link set lo up; exec "$@"' _ "$@"; }
