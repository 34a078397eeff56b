#!/usr/bin/env bash
# tools/aero bench_foxglove (and the "foxglove" part of tools/aero bench): what the live
# Foxglove server costs the loop. The real-time loop at 1 kHz with 4 controllers, 20 s, four
# times in a row: without a watch; with tools/aero watch --foxglove and no client (what the
# watch's own readers cost); with a client that subscribed to every channel and never reads
# (its socket paused: the server's queue for it fills and drops); with a client that reads
# everything. Latency p50/p99/max of each, the ratios, what the watch sent and dropped for its
# client and its CPU.
# Ratios within one run of the script: the machine is shared.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="${AERO_BUILD_DIR:-$ROOT/build}"
out="$ROOT/out/bench/foxglove"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --help|-h)
      cat <<'USAGE'
usage: tools/aero bench_foxglove [--out DIR]

Writes DIR/foxglove.json: the real-time loop (1 kHz, cascade in charge and lqr, mpc, mrac in
shadow, 20 s, deadline 50 periods) without a watch, with tools/aero watch --foxglove and no
client, with one client that never reads, and with one client that reads every channel:
latency p50/p99/max (sensors written -> command of the one in charge at the plant), periods
answered in the window, lost samples, the watch's CPU and what it sent and dropped for its
client; and the ratios of p50 and p99 with a client over the watch alone and over no watch.
USAGE
      exit 0 ;;
    *) echo "aero bench_foxglove: unknown option '$1'" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
launch="$ROOT/tools/lib/launch.sh"
source "$ROOT/tools/lib/bench_common.sh"  # startup_ms, cpu_json
sed -e 's/^duration_s: .*/duration_s: 20.0/' -e 's/^name: .*/name: "bench20"/' \
  "$ROOT/deploy/config/scenarios/bench10.pbtxt" > "$out/bench20.pbtxt"

pids=()
stop_helpers() { local p; for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; pids=(); }
trap stop_helpers EXIT

one_case() {  # name client(none|idle|stall|read): no watch, a watch alone, with that client
  local name="$1" client="$2" dir="$out/$1"
  rm -rf "$dir"; mkdir -p "$dir"
  echo "aero bench_foxglove: $name (1 kHz, 4 controllers, 20 s)" >&2
  "$launch" --scenario "$out/bench20.pbtxt" --realtime --rate 1000 --deadline 50 --out "$dir" \
    --active cascade --shadow lqr,mpc,mrac >"$dir.stdout" 2>&1 &
  local run=$!
  if [[ "$client" != none ]]; then
    for _ in $(seq 1 300); do grep -q "running .* steps" "$dir/logs/plant.log" 2>/dev/null && break; sleep 0.05; done
    "$ROOT/tools/lib/watch.sh" --run "$dir" --port 0 --foxglove --foxglove-port 0 >"$dir/watch.log" 2>&1 &
    pids+=($!)
    local url=""
    for _ in $(seq 1 100); do
      url=$(sed -n 's/^aero_watch: foxglove \(ws:[^ ]*\).*/\1/p' "$dir/watch.log")
      [[ -n "$url" ]] && break; sleep 0.05
    done
    [[ -n "$url" ]] || { echo "aero bench_foxglove: the watch did not start: $(cat "$dir/watch.log")" >&2; exit 1; }
    if [[ "$client" != idle ]]; then
      node "$ROOT/web/tests/foxglove_stall.mjs" "$url" "$client" >"$dir/client.log" 2>&1 &
      pids+=($!)
    fi
  fi
  wait "$run" || true
  stop_helpers
  sleep 0.5  # the watch's own last lines (its CPU, its clients)
  local dropped="" sent="" watch_cpu=""
  if [[ -f "$dir/watch.log" ]]; then
    dropped=$(sed -n 's/.*foxglove client .* left: \([0-9]*\) messages sent, \([0-9]*\) dropped.*/\2/p' "$dir/watch.log" | tail -n1)
    sent=$(sed -n 's/.*foxglove client .* left: \([0-9]*\) messages sent, \([0-9]*\) dropped.*/\1/p' "$dir/watch.log" | tail -n1)
    # Its CPU over the run's wall time (it started just after period 0).
    watch_cpu=$(grep -o 'cpu: user [0-9.]* s, system [0-9.]* s' "$dir/watch.log" | tail -n1 |
      awk -v w="$(jq .wall_s "$dir/summary.json")" '{ printf "%.3f", ($3 + $6) / (w > 0 ? w : 1) }') || true
  fi
  jq -n --argjson lat "$(cat "$dir/latency.json" 2>/dev/null || echo null)" --slurpfile s "$dir/summary.json" \
    --argjson cpu "$(cpu_json "$dir")" --arg client "$client" \
    --argjson dropped "${dropped:-null}" --argjson sent "${sent:-null}" --argjson watch_cpu "${watch_cpu:-null}" \
    '{client: $client,
      latency_us: (if $lat then {p50: $lat.p50_us, p99: $lat.p99_us, max: $lat.max_us} else null end),
      periods_answered_in_window: $lat.periods, periods: $lat.run_periods,
      lost_in_transit: $s[0].lost_in_transit, failovers: $s[0].failovers,
      watch: (if $client == "none" then null else {cpu_fraction_of_one_core: $watch_cpu,
              messages_sent_to_client: $sent, messages_dropped_for_client: $dropped} end),
      cpu_fraction_of_one_core: $cpu}' > "$dir.json"
}

one_case without none
one_case watch_alone idle
one_case stalled_client stall
one_case reading_client read
jq -n --slurpfile a "$out/without.json" --slurpfile w "$out/watch_alone.json" \
  --slurpfile b "$out/stalled_client.json" --slurpfile c "$out/reading_client.json" '
  def ratio(x; y): if (x == null or y == null or y == 0) then null else x / y end;
  {without: $a[0], watch_alone: $w[0], stalled_client: $b[0], reading_client: $c[0],
   p99_stalled_over_watch_alone: ratio($b[0].latency_us.p99; $w[0].latency_us.p99),
   p50_stalled_over_watch_alone: ratio($b[0].latency_us.p50; $w[0].latency_us.p50),
   p99_stalled_over_without: ratio($b[0].latency_us.p99; $a[0].latency_us.p99),
   p99_watch_alone_over_without: ratio($w[0].latency_us.p99; $a[0].latency_us.p99),
   p99_reading_over_without: ratio($c[0].latency_us.p99; $a[0].latency_us.p99),
   p50_reading_over_without: ratio($c[0].latency_us.p50; $a[0].latency_us.p50)}' > "$out/foxglove.json"
cat "$out/foxglove.json"
