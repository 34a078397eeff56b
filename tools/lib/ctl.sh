#!/usr/bin/env bash
# tools/aero ctl | topic: talks to a running loop. Finds the run (the newest, or --run DIR),
# enters its network namespace and DDS domain, and runs PROGRAM (aero_ctl or aero_topic) there.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="${AERO_BUILD_DIR:-$ROOT/build}"
program="$1"; shift
verb="${program#aero_}"
run="$ROOT/out/current"
if [[ "${1:-}" == "--run" ]]; then run="$2"; shift 2; fi
if [[ $# -eq 0 || "$1" == "--help" || "$1" == "-h" ]]; then
  echo "usage: tools/aero $verb [--run DIR] ...   (--run: the run directory; default: the newest run, out/current)"
  echo
  "$BUILD/bin/$program" --help
  exit 0
fi
# A command's own options (tools/aero ctl select --help) need no run.
for a in "$@"; do [[ "$a" == "--help" || "$a" == "-h" ]] && exec "$BUILD/bin/$program" "$@"; done
[[ -f "$run/launcher.pid" ]] || { echo "aero $verb: no run at $run (start one with tools/aero run)" >&2; exit 1; }
pid=$(cat "$run/launcher.pid")
export AERO_DOMAIN_ID="$(cat "$run/domain" 2>/dev/null || echo 0)"
# A secured run: the operator's identity of the same lab (unless AERO_SECURE_DIR says another).
if [[ -z "${AERO_SECURE_DIR:-}" && -f "$run/secure" ]]; then export AERO_SECURE_DIR="$(cat "$run/secure")"; fi
kill -0 "$pid" 2>/dev/null || { echo "aero $verb: the run in $run is over" >&2; exit 1; }
if [[ "$(readlink /proc/$pid/ns/net)" != "$(readlink /proc/self/ns/net)" ]]; then
  exec nsenter --net="/proc/$pid/ns/net" "$BUILD/bin/$program" "$@"
fi
exec "$BUILD/bin/$program" "$@"
