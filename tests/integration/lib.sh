# Shared helpers of the multi-process tests. Every run goes through tools/lib/launch.sh,
# which puts the processes in a private network namespace.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
: "${AERO_BUILD_DIR:?set by ctest}"
export AERO_CONFIG_DIR="$ROOT/deploy/config"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT

fail() { echo "FAIL: $*" >&2; exit 1; }
pass() { echo "ok: $*"; }

aero_run() { "$ROOT/tools/lib/launch.sh" "$@"; }

# json FILE EXPR: one value with jq.
json() { jq -r "$2" "$1"; }

# The processes of the project still alive.
aero_processes() { pgrep -f "$AERO_BUILD_DIR/bin/aero_" || true; }

# problems SUMMARY: why the run is not ok, one per line.
problems() { json "$1" '.problems[]'; }

# stream_missing SUMMARY TOPIC WRITER: how many periods that stream lost.
stream_missing() {
  jq -r --arg t "$2" --arg w "$3" '.streams[] | select(.topic == $t and .writer == $w) | .missing' "$1"
}

# events SUMMARY: the plant's decisions, joined, for messages.
events() { json "$1" '.events | join("; ")'; }
