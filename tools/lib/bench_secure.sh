#!/usr/bin/env bash
# tools/aero bench_secure (and the "security" part of tools/aero bench): what DDS-Security
# costs, secured against plain in one run on one machine: the real-time loop's latency at
# 500 Hz with one controller, the lockstep speed of Test 1, the start-up. Ratios secured/plain:
# compare them within a run, not across machines.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
out="$ROOT/out/bench/security"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --help|-h)
      cat <<'USAGE'
usage: tools/aero bench_secure [--out DIR]

Writes DIR/security.json: for the plain and the secured profile (a lab made in DIR/lab),
  loop_500hz_1   real time, 500 Hz, 1 controller, 10 s: latency p50/p99/max (sensors written
                 -> command at the plant), periods answered in the window, CPU per process
  lockstep_1     Test 1 (80 s) in lockstep, 1 controller: wall time, real-time factor
  startup_ms     plant start to period 0 (every process matched: for the secured profile,
                 authenticated and permitted)
and the ratios secured / plain of each.
USAGE
      exit 0 ;;
    *) echo "aero bench_secure: unknown option '$1'" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
launch="$ROOT/tools/lib/launch.sh"
lab="$out/lab"
[[ -f "$lab/ca/identity_ca.pem" ]] || "$ROOT/tools/lib/secure.sh" init --out "$lab" 2>/dev/null

source "$ROOT/tools/lib/bench_common.sh"  # startup_ms, cpu_json

for profile in plain secured; do
  sec=(); [[ $profile == secured ]] && sec=(--secure "$lab")
  echo "aero bench_secure: $profile: loop 500 Hz, 1 controller, 10 s" >&2
  # A 50-period deadline, as tools/aero bench: the VM's stalls would end the measurement.
  "$launch" --scenario bench10 --realtime --rate 500 --deadline 50 "${sec[@]}" \
    --out "$out/$profile/loop" >/dev/null 2>&1 || true
  jq -n --argjson lat "$(cat "$out/$profile/loop/latency.json" 2>/dev/null || echo null)" \
    --slurpfile s "$out/$profile/loop/summary.json" --argjson cpu "$(cpu_json "$out/$profile/loop")" \
    '{latency_us: (if $lat then {p50: $lat.p50_us, p99: $lat.p99_us, max: $lat.max_us} else null end),
      periods_answered_in_window: $lat.periods, periods: $lat.run_periods,
      lost_samples: $s[0].lost_samples, secured: $s[0].secured,
      startup_ms: '"$(startup_ms "$out/$profile/loop")"', cpu_fraction_of_one_core: $cpu}' \
    > "$out/$profile/loop.json"
  echo "aero bench_secure: $profile: lockstep Test 1, 1 controller" >&2
  "$launch" --scenario test1 "${sec[@]}" --out "$out/$profile/lockstep" >/dev/null 2>&1 || true
  jq '{wall_s: .wall_s, realtime_factor: (if .wall_s > 0 then .duration_s / .wall_s else null end),
       lost_samples: .lost_samples, ok: .ok, secured: .secured,
       startup_ms: '"$(startup_ms "$out/$profile/lockstep")"'}' \
    "$out/$profile/lockstep/summary.json" > "$out/$profile/lockstep.json"
done

# Ratios secured / plain; null when either side could not be measured.
jq -n --slurpfile pl "$out/plain/loop.json" --slurpfile sl "$out/secured/loop.json" \
  --slurpfile pk "$out/plain/lockstep.json" --slurpfile sk "$out/secured/lockstep.json" '
  def ratio(a; b): if (a == null or b == null or b == 0) then null else a / b end;
  {plain: {loop_500hz_1: $pl[0], lockstep_1: $pk[0]},
   secured: {loop_500hz_1: $sl[0], lockstep_1: $sk[0]},
   secured_over_plain: {
     loop_latency_p50: ratio($sl[0].latency_us.p50; $pl[0].latency_us.p50),
     loop_latency_p99: ratio($sl[0].latency_us.p99; $pl[0].latency_us.p99),
     lockstep_wall: ratio($sk[0].wall_s; $pk[0].wall_s),
     startup: ratio($sk[0].startup_ms; $pk[0].startup_ms)},
   note: "a run that did not start (a stuck DDS-Security handshake, docs/DESIGN.md) has null numbers: run the bench again"}' > "$out/security.json"
cat "$out/security.json"
