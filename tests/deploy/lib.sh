# Helpers of the deployment tests: install the build to a temporary prefix and run the loop
# from what is installed, as a lab would (README, "Deploying").
#
# Every test runs in mount and network namespaces of its own: a private /dev/shm (Fast DDS's
# shared memory, which network namespaces do not separate: other runs on this machine never
# see ours) and a network with nothing but what the test makes. Nothing can leave the machine.
set -euo pipefail
if [[ -z "${AERO_DEPLOY_ISOLATED:-}" ]]; then
  exec env AERO_DEPLOY_ISOLATED=1 unshare -m -n --propagation private \
    bash -c 'mount -t tmpfs -o size=256m tmpfs /dev/shm && ip link set lo up && exec bash "$0"' "$0"
fi
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
: "${AERO_BUILD_DIR:?set by ctest}"
# What a deployment is given comes from its files, never from the caller's environment.
unset AERO_CONFIG_DIR AERO_DDS_PROFILE AERO_SECURE_DIR NOTIFY_SOCKET WATCHDOG_USEC
TMP="$(mktemp -d)"
PREFIX="$TMP/prefix"
CLEANUP_PIDS=()
cleanup() {
  local p
  for p in "${CLEANUP_PIDS[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  for p in "${CLEANUP_PIDS[@]}"; do wait "$p" 2>/dev/null || true; done
  if [[ "${AERO_KEEP_TMP:-0}" == 1 ]]; then echo "test files kept in $TMP" >&2; else rm -rf "$TMP"; fi
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
# What the test starts (start, add_host) gets SIGKILL when the test's shell dies, even when
# it is killed outright (ctest's timeout): setpriv --pdeathsig.

fail() { echo "FAIL: $*" >&2; exit 1; }
pass() { echo "ok: $*"; }

# install_prefix: cmake --install of the build into $PREFIX, as a lab installs it.
install_prefix() {
  cmake --install "$AERO_BUILD_DIR" --prefix "$PREFIX" >"$TMP/install.log" ||
    fail "cmake --install failed: $(tail -5 "$TMP/install.log")"
}

# env_file FILE: the KEY=VALUE lines of a systemd EnvironmentFile / compose env_file, as
# `env` arguments (comments and blank lines skipped).
env_file() { grep -E '^[A-Za-z_][A-Za-z0-9_]*=' "$1"; }

# set_env FILE KEY VALUE: what a lab does to its environment file.
set_env() { sed -i "s|^$2=.*|$2=$3|" "$1"; grep -q "^$2=" "$1" || fail "$1 has no $2"; }

# unit_command UNIT [INSTANCE]: the words of the unit's ExecStart, one per line, with
# ${VAR} replaced from the environment (as systemd does from EnvironmentFile: a word that is
# one ${VAR} stays one word) and %i by the instance.
unit_command() {
  local line words w name
  line=$(sed -n 's/^ExecStart=//p' "$1")
  [[ -n "$line" ]] || fail "$1 has no ExecStart="
  read -ra words <<<"$line"
  for w in "${words[@]}"; do
    w=${w//%i/${2:-}}
    while [[ $w =~ \$\{([A-Za-z_][A-Za-z0-9_]*)\} ]]; do
      name=${BASH_REMATCH[1]}
      w=${w//"\${$name}"/${!name-}}
    done
    printf '%s\n' "$w"
  done
}

# start NAME [on HOST] CMD...: a process of the test in the background (in that host's
# network namespace), output to $TMP/logs/NAME.log; its pid in PIDS[NAME]. The command is
# exec'd, never run by a function in a subshell: the pid killed at the end is the program's.
declare -A PIDS
start() {
  local name="$1"; shift
  if [[ "$1" == on ]]; then
    local host="$2"; shift 2
    set -- nsenter -t "${HOST[$host]}" -n "$@"
  fi
  mkdir -p "$TMP/logs"
  setpriv --pdeathsig KILL "$@" >"$TMP/logs/$name.log" 2>&1 &
  PIDS[$name]=$!
  CLEANUP_PIDS+=($!)
}

# wait_exit NAME SECONDS: waits for the process to end by itself; its exit status in RC.
wait_exit() {
  local pid=${PIDS[$1]}
  for _ in $(seq 1 $(($2 * 10))); do
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  kill -0 "$pid" 2>/dev/null && fail "$1 did not end within $2 s: $(tail -3 "$TMP/logs/$1.log")"
  RC=0
  wait "$pid" || RC=$?
}

# wait_for FILE PATTERN SECONDS: until the file has a line matching the pattern.
wait_for() {
  for _ in $(seq 1 $(($3 * 10))); do
    grep -q -- "$2" "$1" 2>/dev/null && return 0
    sleep 0.1
  done
  fail "no '$2' in $1 within $3 s"
}

source "$ROOT/tests/integration/summary.sh"

# Hosts (the multi-host and compose tests): each a network namespace of its own, held by a
# process of the test, joined by a veth pair to a bridge in the test's own namespace. The
# bridge has no address and the test's namespace no other link: nothing routes out. All of
# it goes when the test's processes end.
HOST_PIDS=()
declare -A HOST
make_bridge() { ip link add br0 type bridge && ip link set br0 up; }
# add_host NAME ADDRESS/PREFIX: its link is veth "v-<n>" on the bridge (n: the host's number).
add_host() {
  local n=${#HOST_PIDS[@]}
  setpriv --pdeathsig KILL unshare -n sleep 3600 &
  local pid=$!
  CLEANUP_PIDS+=($pid)
  HOST_PIDS+=($pid)
  HOST[$1]=$pid
  HOST_LINK[$1]="v-$n"
  # Until it is in a namespace of its own (setpriv and unshare exec in turn: the link reads
  # empty in between; a busy machine may take seconds): a link made before would land in ours.
  local ns
  for _ in $(seq 1 600); do
    ns=$(readlink "/proc/$pid/ns/net" 2>/dev/null || true)
    [[ -n "$ns" && "$ns" != $(readlink /proc/self/ns/net) ]] && break
    sleep 0.05
  done
  [[ -n "$ns" && "$ns" != $(readlink /proc/self/ns/net) ]] || fail "host $1 has no namespace of its own after 30 s"
  ip link add "v-$n" type veth peer name eth0 netns "$pid"
  ip link set "v-$n" master br0 up
  nsenter -t "$pid" -n ip addr add "$2" dev eth0
  nsenter -t "$pid" -n ip link set eth0 up
  nsenter -t "$pid" -n ip link set lo up
  nsenter -t "$pid" -n ip -4 -o addr show dev eth0 | grep -q " ${2%/*}/" ||
    fail "host $1 (pid $pid) has not $2 on eth0: $(nsenter -t "$pid" -n ip -o addr 2>&1)"
}
declare -A HOST_LINK
# on HOST CMD...: a command in that host's network namespace.
on() { local h="$1"; shift; nsenter -t "${HOST[$h]}" -n "$@"; }
