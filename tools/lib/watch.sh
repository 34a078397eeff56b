#!/usr/bin/env bash
# tools/aero watch: the live view of a running loop. Finds the run (the newest, or --run DIR),
# and starts aero_watch with what the run is (OUT/watch.args, written by the launcher): its
# page (and with --foxglove its Foxglove server) on this machine's 127.0.0.1, its DDS
# participant inside the run's network namespace and domain.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="${AERO_BUILD_DIR:-$ROOT/build}"
run="$ROOT/out/current"
if [[ "${1:-}" == "--run" ]]; then run="$2"; shift 2; fi
if [[ "${1:-}" == "--help" || "${1:-}" == "-h" ]]; then
  cat <<'USAGE'
usage: tools/aero watch [--run DIR] [--port PORT] [--foxglove [--foxglove-port PORT]]
                        [--operator] [--listen ADDR] [aero_watch options]

Serves the live view of a running loop on http://127.0.0.1:PORT/ (default 8470): pitch and
yaw against the command, the applied voltages and every controller's command (10 s of
history, ~25 updates/s), and the scoreboard (who is in charge, the run's index so far and
each shadow's predicted index, command rms difference, deadline misses, failovers, events).

  --run DIR    the run directory (default: the newest run, out/current)
  --port PORT  TCP port on 127.0.0.1 (0: any free one, printed)
  --foxglove   also serve the loop to Foxglove on ws://127.0.0.1:8765 (--foxglove-port):
               every topic, the rig in 3D, the plant's events; layout deploy/foxglove/aero.json
  --operator   the page gets select buttons, and Foxglove clients may publish on aero/select;
               each select goes through aero ctl select (the plant's answer is shown); in a
               secured run as the lab's operator identity
  --listen ADDR  listen on ADDR instead of 127.0.0.1 (no authentication: docs/WATCH.md says what
               that exposes)
Read-only without --operator. Every option of build/bin/aero_watch --help is taken.
USAGE
  exit 0
fi
[[ -f "$run/launcher.pid" && -f "$run/watch.args" ]] ||
  { echo "aero watch: no run at $run (start one with tools/aero run)" >&2; exit 1; }
pid=$(cat "$run/launcher.pid")
kill -0 "$pid" 2>/dev/null || { echo "aero watch: the run in $run is over" >&2; exit 1; }
export AERO_DOMAIN_ID="$(cat "$run/domain" 2>/dev/null || echo 0)"
if [[ -z "${AERO_SECURE_DIR:-}" && -f "$run/secure" ]]; then export AERO_SECURE_DIR="$(cat "$run/secure")"; fi
mapfile -t run_args < "$run/watch.args"
netns=()
if [[ "$(readlink /proc/$pid/ns/net)" != "$(readlink /proc/self/ns/net)" ]]; then
  netns=(--netns "/proc/$pid/ns/net")
fi
exec "$BUILD/bin/aero_watch" "${run_args[@]}" "${netns[@]}" "$@"
