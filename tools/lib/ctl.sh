#!/usr/bin/env bash
# tools/aero ctl: talks to a running loop. Finds the run (the newest, or --run DIR), enters
# its network namespace and DDS domain, and runs aero_ctl there.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="${AERO_BUILD_DIR:-$ROOT/build}"
run="$ROOT/out/current"
if [[ "${1:-}" == "--run" ]]; then run="$2"; shift 2; fi
if [[ $# -eq 0 || "$1" == "--help" || "$1" == "-h" ]]; then
  cat <<'USAGE'
usage: tools/aero ctl [--run DIR] select ID[,NEXT,...]
       tools/aero ctl [--run DIR] status

  select   put ID in charge of the motors now; the others are the failover order
  status   who is in charge, the mode, deadline misses and failovers so far
  --run    the run directory (default: the newest run, out/current)
USAGE
  exit 0
fi
[[ -f "$run/launcher.pid" ]] || { echo "aero ctl: no run at $run (start one with tools/aero run)" >&2; exit 1; }
pid=$(cat "$run/launcher.pid")
export AERO_DOMAIN_ID="$(cat "$run/domain" 2>/dev/null || echo 0)"
# A secured run: the operator's identity of the same lab (unless AERO_SECURE_DIR says another).
if [[ -z "${AERO_SECURE_DIR:-}" && -f "$run/secure" ]]; then export AERO_SECURE_DIR="$(cat "$run/secure")"; fi
kill -0 "$pid" 2>/dev/null || { echo "aero ctl: the run in $run is over" >&2; exit 1; }
if [[ "$(readlink /proc/$pid/ns/net)" != "$(readlink /proc/self/ns/net)" ]]; then
  exec nsenter --net="/proc/$pid/ns/net" "$BUILD/bin/aero_ctl" "$@"
fi
exec "$BUILD/bin/aero_ctl" "$@"
