# Shared helpers of the multi-process tests. Every run goes through tools/lib/launch.sh,
# which puts the processes in a private network namespace.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
: "${AERO_BUILD_DIR:?set by ctest}"
export AERO_CONFIG_DIR="$ROOT/deploy/config"
TMP="$(mktemp -d)"
# Processes a test starts by hand (not through the launcher) go in CLEANUP_PIDS: they are
# killed when it ends, pass or fail. AERO_KEEP_TMP=1 keeps a test's runs and logs to look at.
CLEANUP_PIDS=()
cleanup() {
  local p
  for p in "${CLEANUP_PIDS[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  if [[ "${AERO_KEEP_TMP:-0}" == 1 ]]; then echo "test files kept in $TMP" >&2; else rm -rf "$TMP"; fi
}
trap cleanup EXIT

fail() { echo "FAIL: $*" >&2; exit 1; }
pass() { echo "ok: $*"; }

aero_run() { "$ROOT/tools/lib/launch.sh" "$@"; }

# The processes of the project still alive.
aero_processes() { pgrep -f "$AERO_BUILD_DIR/bin/aero_" || true; }

source "$ROOT/tests/integration/summary.sh"
