#!/usr/bin/env bash
# tools/aero bench: the benchmarks, one JSON. Numbers are percentiles and ratios from one run
# on a shared machine: compare them within a run, not across machines.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="${AERO_BUILD_DIR:-$ROOT/build}"
out="$ROOT/out/bench"
quick=0 only=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --quick) quick=1; shift ;;
    --only) only="$2"; shift 2
      [[ $only == realtime || $only == delivery ]] ||
        { echo "aero bench: --only takes realtime or delivery" >&2; exit 2; } ;;
    --help|-h)
      cat <<'USAGE'
usage: tools/aero bench [--out DIR] [--quick | --only realtime | --only delivery]

Writes DIR/bench.json:
  loop      real-time loop latency (sensors written -> command of the one in charge at the
            plant) p50/p99/max at 500 Hz with 1 and 4 controllers and at 1 kHz with 1, 2, 4
            and 8 (what each shadow costs the one in charge), and hops_us: the
            same period hop by hop (sensors_transit, estimator, state_transit, controller,
            command_transit; docs/DESIGN.md, "The budget of a period"), over the periods
            answered within 80% of the period (periods_answered_in_window of periods), lost
            samples, failovers (deadline 50 periods, so the VM's stalls do not end the
            measurement), CPU per process, and the ratio to a bare DDS hop
  bare_hop  a bare Fast DDS ping-pong of the sensors sample over the same transport, each end
            taking it after a waitset hand-off (bare_hop_us: what the loop's hops are
            measured against) and where it lands, on the receive thread, as the loop's processes do
            (bare_hop_listener_us: the floor of a hop as the loop takes it); by the default
            delivery, data sharing (delivery.bare_hop_listener_us has both)
  lockstep  Test 1 (80 s) in lockstep with 1 and 4 controllers: wall time, real-time factor,
            the period (period_us) against its floor, three listener hops in a row
            (floor_period_us; fraction_of_floor = floor / period, 1 at the floor)
  recorder  1 kHz, 4 controllers, 60 s in real time: what the recorder lost on the way, per
            stream, from the writers' sequence numbers (target 0; it loses nothing unless it
            falls kRealtimeRepairDepth = 1024 periods behind), apart from the periods a
            controller never answered (those were never sent)
  startup_ms  every case: from the plant's start to period 0 (every process matched)
  machine   the machine's own wake-up latency (cyclictest, one thread per CPU, 2 ms interval,
            the loop's priority): the floor under every real-time number above; on a VM it
            shows the stalls when the hypervisor takes a vCPU away
  core      in-process: controller step and estimator update times, MPC QP iterations,
            the system-identification analysis of a 120 s log
  security  DDS-Security's cost: loop latency (500 Hz, 1 controller) and lockstep speed
            (Test 1) secured against plain, as ratios (tools/aero bench_secure)
  foxglove  the live Foxglove server's cost: loop latency (1 kHz, 4 controllers) without a
            watch, with a client that never reads and with one that reads everything, and the
            ratios (tools/aero bench_foxglove)
  realtime  Test 1 (80 s) in real time at 500 Hz with 4 controllers, the default deadline
            (2 periods) and hold limit (20 ms), three times idle and twice beside
            stress-ng --cpu 2: per run the failovers, the holds of the last applied command
            (nobody to blame) and the longest, their causes, the periods on the safe output,
            auto-returns, and the PI beside lockstep's (lockstep_4); targets: 0 periods on the
            safe output, 0 failovers, PI within 2 % of lockstep's (targets_met)
  tune      tools/aero tune lqr over the table's six cases, cold (bounds computed) and warm
            (bounds kept): wall seconds against the 600 s target (tools/aero bench_tune)
  delivery  how the loop's samples go between processes on one host: the shared-memory
            transport (AERO_DDS_DELIVERY=transport) against data sharing (the default), case
            by case in turn in the same run: 1 kHz with 1, 4 and 8 controllers (latency
            p50/p99/max, hops_us, lost) and lockstep Test 1 with 1 and 4 (real-time factor);
            each with cpu_us_per_delivered_sample (every process's CPU over the samples the
            loop delivers, 3N+4 a period with N controllers), and data_sharing over transport
            as ratios (below 1: data sharing is the better)
--quick runs the loop at 500 Hz only and lockstep with 1 controller (for a smoke check), and
no security, foxglove, tune, delivery or real-time part; --only realtime runs lockstep_4 and
the real-time runs only; --only delivery the delivery section only.
USAGE
      exit 0 ;;
    *) echo "aero bench: unknown option '$1'" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
launch="$ROOT/tools/lib/launch.sh"
four=(--active cascade --shadow lqr,mpc,mrac)

source "$ROOT/tools/lib/bench_common.sh"  # startup_ms, cpu_json

loop_case() {  # name rate args...
  local name="$1" rate="$2"; shift 2
  echo "aero bench: loop $name ($rate Hz, real time, 10 s)" >&2
  # A 50-period deadline: the VM's own stalls (see machine) would otherwise fail every
  # controller over within seconds and end the measurement; latency is what is measured here.
  "$launch" --scenario bench10 --realtime --rate "$rate" --deadline 50 --out "$out/$name" "$@" \
    >/dev/null 2>&1 || true
  jq -n --argjson lat "$(cat "$out/$name/latency.json")" --slurpfile s "$out/$name/summary.json" \
    --argjson cpu "$(cpu_json "$out/$name")" \
    '{rate_hz: '"$rate"', controllers: ($s[0].controllers | length),
      latency_us: {p50: $lat.p50_us, p99: $lat.p99_us, max: $lat.max_us}, overruns: $lat.overruns,
      hops_us: ($lat.hops_us // null),
      periods_answered_in_window: $lat.periods, periods: $lat.run_periods,
      missing_periods: $s[0].lost_samples, lost_in_transit: $s[0].lost_in_transit,
      failovers: $s[0].failovers,
      startup_ms: '"$(startup_ms "$out/$name")"',
      cpu_fraction_of_one_core: $cpu}' > "$out/$name.json"
}

lockstep_case() {  # name args...
  local name="$1"; shift
  echo "aero bench: lockstep $name (Test 1, 80 s)" >&2
  "$launch" --scenario test1 --out "$out/$name" "$@" >/dev/null 2>&1 || true
  jq '{controllers: (.controllers | length), pi: (.pi // null), wall_s: .wall_s,
       realtime_factor: (.duration_s / .wall_s),
       period_us: (.wall_s / (.steps | tonumber) * 1e6),
       lost_samples: .lost_samples, ok: .ok, startup_ms: '"$(startup_ms "$out/$name")"'}' \
    "$out/$name/summary.json" > "$out/$name.json"
}

# recorder_case: 60 s at 1 kHz with 4 controllers, real time: the recorder's losses by stream.
recorder_case() {
  local name=recorder_1khz_4_60s
  echo "aero bench: recorder loss ($name)" >&2
  sed -e 's/^duration_s: .*/duration_s: 60.0/' -e 's/^name: .*/name: "bench60"/' \
    "$ROOT/deploy/config/scenarios/bench10.pbtxt" > "$out/bench60.pbtxt"
  "$launch" --scenario "$out/bench60.pbtxt" --realtime --rate 1000 --deadline 50 \
    --out "$out/$name" "${four[@]}" >/dev/null 2>&1 || true
  jq '{rate_hz: 1000, controllers: (.controllers | length), periods: .steps,
       recorder_lost: .lost_in_transit,
       lost_by_stream: ([.streams[] | select(.lost_in_transit > 0) | {(.topic + " " + .writer): .lost_in_transit}] | add // {}),
       not_answered_by_controller: ([.streams[] | select(.topic == "aero/command" and .not_sent > 0) | {(.writer): .not_sent}] | add // {}),
       ok: .ok,
       repeats: .repeats, startup_ms: '"$(startup_ms "$out/$name")"'}' \
    "$out/$name/summary.json" > "$out/$name.json"
}

# machine_case: cyclictest's histograms of every CPU merged, as percentiles.
machine_case() {
  local prio=(); chrt -f 20 true 2>/dev/null && prio=(-p 20)
  local secs=$((quick ? 5 : 20))
  echo "aero bench: machine wake-up latency (cyclictest, $secs s)" >&2
  cyclictest -m -S "${prio[@]}" -i 2000 -D "$secs" -q -h 100000 --histfile=/dev/null \
    --json="$out/cyclictest.json" >/dev/null 2>&1
  jq '[.thread[].max] as $max | [.thread[].histogram | to_entries[] | {us: (.key | tonumber), n: .value}]
      | group_by(.us) | map({us: .[0].us, n: (map(.n) | add)}) | sort_by(.us) as $h
      | ($h | map(.n) | add) as $total
      | def pct(q): first(foreach $h[] as $b (0; . + $b.n; if . >= q * $total then $b.us else empty end));
      {interval_us: 2000, samples: $total, p50_us: pct(0.5), p99_us: pct(0.99),
       p999_us: pct(0.999), max_us: ($max | max),
       over_2ms: ($h | map(select(.us > 2000) | .n) | add // 0),
       over_10ms: ($h | map(select(.us > 10000) | .n) | add // 0)}' \
    "$out/cyclictest.json" > "$out/machine.json"
}

# realtime_case NAME idle|stress: Test 1 in real time with the four controllers, the defaults of
# deadline and hold limit: what a lab's comparison run meets on this machine.
realtime_case() {
  local name="$1" load="$2" hog=""
  if [[ $load == stress ]]; then
    command -v stress-ng >/dev/null || { echo "aero bench: no stress-ng (tools/aero setup)" >&2; return 0; }
    stress-ng --cpu 2 --timeout 300s >/dev/null 2>&1 &
    hog=$!
  fi
  echo "aero bench: real time $name (Test 1, 80 s, 4 controllers, $load)" >&2
  "$launch" --scenario test1 --realtime --out "$out/$name" "${four[@]}" >/dev/null 2>&1 || true
  if [[ -n "$hog" ]]; then kill "$hog" 2>/dev/null; wait "$hog" 2>/dev/null; fi
  jq --arg load "$load" '{load: $load, failovers: .failovers, holds: .holds,
      longest_hold_ms: (.longest_hold_ms // null), hold_causes: .hold_causes,
      safe_periods: (.safe_periods | tonumber), auto_returns: .auto_returns,
      pi: (.pi // null), in_charge_at_end: ([.controllers | to_entries[] | select(.value.role == "active") | .key][0] // null),
      lost_in_transit: (.lost_in_transit | tonumber), ok: .ok}' \
    "$out/$name/summary.json" > "$out/$name.json"
}

# The real-time section, against lockstep_4's index; each run's targets and all of them.
realtime_section() {
  local r
  for r in idle_1 idle_2 idle_3 stress_1 stress_2; do
    [[ -f "$out/realtime_$r.json" ]] && jq --arg n "$r" '{($n): .}' "$out/realtime_$r.json"
  done | jq -s 'add // {}' > "$out/realtime_runs.json"
  jq -n --slurpfile lockstep "$out/lockstep_4.json" --slurpfile runs "$out/realtime_runs.json" '
    ($lockstep[0].pi // null) as $lpi
    | $runs[0] | map_values(. + {lockstep_pi: $lpi,
        pi_over_lockstep: (if $lpi != null and .pi != null then .pi / $lpi else null end)})
    | map_values(. + {targets_met: (.safe_periods == 0 and .failovers == 0
        and .pi_over_lockstep != null and ((.pi_over_lockstep - 1) | fabs) <= 0.02)})
    | {scenario: "test1", rate_hz: 500, controllers: 4, deadline_periods: 2, hold_limit_ms: 20,
       lockstep_pi: $lpi, runs: ., targets_met: (length == 5 and ([.[].targets_met] | all))}' \
    > "$out/realtime.json"
}

bare_hop() {  # answer out
  unshare -n bash -c "ip link set lo up
    '$BUILD/tools/cli/aero_pingpong' --role pong --count 5000 --answer $1 &
    '$BUILD/tools/cli/aero_pingpong' --role ping --count 5000 --answer $1 --out '$2'; wait" >/dev/null
}

# CPU per delivered sample of a run: every process's CPU (their own cpu: lines) over the
# samples the loop delivered: sensors to the estimator and the recorder, the state to N
# controllers and the recorder, N commands to the plant and the recorder, applied to the recorder.
cpu_per_sample() {  # run dir -> µs, or null
  local dir="$1"
  jq -n --argjson cpu "$(cpu_json "$dir")" --slurpfile s "$dir/summary.json" '
    ($s[0].controllers | length) as $n | ($s[0].steps | tonumber) as $k
    | ([$cpu[]] | add) as $f
    | if $f == null or $k == 0 then null else ($f * $s[0].wall_s / ($k * (3 * $n + 4)) * 1e6) end'
}

# How many remote writers the run's processes read by data sharing, each as it last said
# (dds/data_sharing.h): 0 over the transport.
data_sharing_reads() {  # run dir -> number
  local f n total=0
  for f in "$1"/logs/*.log; do
    n=$(sed -n 's/.*data sharing: reads \([0-9]*\) writers.*/\1/p' "$f" | tail -n1)
    total=$((total + ${n:-0}))
  done
  echo "$total"
}

# delivery_section: the shared-memory transport against data sharing, each case run with one
# then the other, so the machine's hour weighs on both alike.
delivery_section() {
  local d c dir="$out/delivery"
  mkdir -p "$dir"
  for d in transport data_sharing; do
    echo "aero bench: bare DDS hop on the receive thread ($d)" >&2
    AERO_DDS_DELIVERY=$d bare_hop listener "$dir/bare_hop_listener_$d.json"
  done
  for c in loop_1khz_1 loop_1khz_4 loop_1khz_8 lockstep_1 lockstep_4; do
    for d in transport data_sharing; do
      local name="delivery/${d}_$c"
      case $c in
        loop_1khz_1) AERO_DDS_DELIVERY=$d loop_case "$name" 1000 ;;
        loop_1khz_4) AERO_DDS_DELIVERY=$d loop_case "$name" 1000 "${four[@]}" ;;
        loop_1khz_8) AERO_DDS_DELIVERY=$d loop_case "$name" 1000 --active cascade \
          --shadow lqr,mpc,mrac,mrac_mit,mrac_normalized,mrac_fixed,lqr_thesis ;;
        lockstep_1) AERO_DDS_DELIVERY=$d lockstep_case "$name" ;;
        lockstep_4) AERO_DDS_DELIVERY=$d lockstep_case "$name" "${four[@]}" ;;
      esac
      jq --argjson cpu "$(cpu_per_sample "$out/$name")" \
        --argjson ds "$(data_sharing_reads "$out/$name")" \
        '. + {cpu_us_per_delivered_sample: $cpu, writers_read_by_data_sharing: $ds}' \
        "$out/$name.json" > "$out/$name.tmp" &&
        mv "$out/$name.tmp" "$out/$name.json"
    done
  done
  local cases=() f
  for f in "$dir"/transport_*.json; do cases+=("$(basename "$f" .json | sed 's/^transport_//')"); done
  for c in "${cases[@]}"; do
    jq -n --arg c "$c" --slurpfile t "$dir/transport_$c.json" --slurpfile d "$dir/data_sharing_$c.json" '
      def ratio(a; b): if a == null or b == null or b == 0 then null else a / b end;
      {($c): {transport: $t[0], data_sharing: $d[0],
        data_sharing_over_transport: (
          if ($c | startswith("loop")) then
            {latency_p50: ratio($d[0].latency_us.p50; $t[0].latency_us.p50),
             latency_p99: ratio($d[0].latency_us.p99; $t[0].latency_us.p99),
             latency_max: ratio($d[0].latency_us.max; $t[0].latency_us.max),
             cpu_per_delivered_sample: ratio($d[0].cpu_us_per_delivered_sample; $t[0].cpu_us_per_delivered_sample)}
          else
            {realtime_factor: ratio($d[0].realtime_factor; $t[0].realtime_factor),
             cpu_per_delivered_sample: ratio($d[0].cpu_us_per_delivered_sample; $t[0].cpu_us_per_delivered_sample)}
          end)}}'
  done | jq -s 'add // {}' |
    jq --slurpfile t "$dir/bare_hop_listener_transport.json" \
      --slurpfile d "$dir/bare_hop_listener_data_sharing.json" \
      '. + {bare_hop_listener_us: {transport: $t[0], data_sharing: $d[0],
              data_sharing_over_transport: {p50: ($d[0].p50_us / $t[0].p50_us),
                                            p99: ($d[0].p99_us / $t[0].p99_us)}}}' \
    > "$out/delivery.json"
}

if [[ $only == delivery ]]; then
  delivery_section
  jq -n --slurpfile d "$out/delivery.json" \
    '{machine: {nproc: '"$(nproc)"', load_average: "'"$(cut -d' ' -f1-3 /proc/loadavg)"'"}, delivery: $d[0]}' \
    > "$out/bench.json"
  cat "$out/bench.json"
  exit 0
fi

if [[ $only == realtime ]]; then
  lockstep_case lockstep_4 "${four[@]}"
  for i in 1 2 3; do realtime_case "realtime_idle_$i" idle; done
  for i in 1 2; do realtime_case "realtime_stress_$i" stress; done
  realtime_section
  jq -n --slurpfile l "$out/lockstep_4.json" --slurpfile r "$out/realtime.json" \
    '{machine: {nproc: '"$(nproc)"'}, lockstep: {lockstep_4: $l[0]}, realtime: $r[0]}' > "$out/bench.json"
  cat "$out/bench.json"
  exit 0
fi

machine_case
echo "aero bench: bare DDS hop" >&2
bare_hop waitset "$out/bare_hop.json"
bare_hop listener "$out/bare_hop_listener.json"
loop_case loop_500hz_1 500
if ((quick == 0)); then
  loop_case loop_500hz_4 500 "${four[@]}"
  loop_case loop_1khz_1 1000
  loop_case loop_1khz_4 1000 "${four[@]}"
  # What each shadow costs the one in charge: 1 kHz with 2 and 8 too.
  loop_case loop_1khz_2 1000 --active cascade --shadow lqr
  loop_case loop_1khz_8 1000 --active cascade --shadow lqr,mpc,mrac,mrac_mit,mrac_normalized,mrac_fixed,lqr_thesis
fi
lockstep_case lockstep_1
((quick)) || lockstep_case lockstep_4 "${four[@]}"
((quick)) || recorder_case
if ((quick == 0)); then
  for i in 1 2 3; do realtime_case "realtime_idle_$i" idle; done
  for i in 1 2; do realtime_case "realtime_stress_$i" stress; done
fi
echo "aero bench: core (in-process)" >&2
"$BUILD/tools/cli/aero_bench_core" --out "$out/core.json" >/dev/null 2>&1 || echo '{}' > "$out/core.json"

jq -n --slurpfile bare "$out/bare_hop.json" --slurpfile listener "$out/bare_hop_listener.json" \
  --slurpfile core "$out/core.json" \
  --slurpfile m "$out/machine.json" \
  '{machine: ({nproc: '"$(nproc)"'} + {wakeup_latency: $m[0]}), bare_hop_us: $bare[0],
    bare_hop_listener_us: $listener[0], core: $core[0]}' > "$out/bench.json"
for f in "$out"/loop_*.json "$out"/lockstep_*.json "$out"/recorder_*.json; do
  [[ -f "$f" ]] || continue
  n=$(basename "$f" .json)
  jq --arg n "$n" --slurpfile v "$f" --slurpfile bare "$out/bare_hop.json" \
    --slurpfile listener "$out/bare_hop_listener.json" \
    'if ($n | startswith("loop")) then
       .loop[$n] = ($v[0] + {ratio_p50_to_bare_hop: ($v[0].latency_us.p50 / $bare[0].p50_us),
                             ratio_p99_to_bare_hop: ($v[0].latency_us.p99 / $bare[0].p99_us),
                             ratio_p50_to_listener_hop: ($v[0].latency_us.p50 / $listener[0].p50_us),
                             ratio_p99_to_listener_hop: ($v[0].latency_us.p99 / $listener[0].p99_us)})
     elif ($n | startswith("lockstep")) then
       .lockstep[$n] = ($v[0] + {floor_period_us: (3 * $listener[0].p50_us),
                                 fraction_of_floor: (3 * $listener[0].p50_us / $v[0].period_us)})
     else .recorder[$n] = $v[0] end' "$out/bench.json" > "$out/bench.tmp" && mv "$out/bench.tmp" "$out/bench.json"
done
if ((quick == 0)); then
  realtime_section
  jq --slurpfile r "$out/realtime.json" '.realtime = $r[0]' "$out/bench.json" > "$out/bench.tmp" &&
    mv "$out/bench.tmp" "$out/bench.json"
fi
# The shared-memory transport against data sharing (delivery_section above).
if ((quick == 0)); then
  delivery_section
  jq --slurpfile d "$out/delivery.json" '.delivery = $d[0]' "$out/bench.json" > "$out/bench.tmp" &&
    mv "$out/bench.tmp" "$out/bench.json"
fi
# What DDS-Security costs, secured against plain (tools/lib/bench_secure.sh).
if ((quick == 0)); then
  "$ROOT/tools/lib/bench_secure.sh" --out "$out/security" >/dev/null
  jq --slurpfile s "$out/security/security.json" '.security = $s[0]' "$out/bench.json" \
    > "$out/bench.tmp" && mv "$out/bench.tmp" "$out/bench.json"
fi
# What the live Foxglove server costs the loop (tools/lib/bench_foxglove.sh).
if ((quick == 0)); then
  "$ROOT/tools/lib/bench_foxglove.sh" --out "$out/foxglove" >/dev/null
  jq --slurpfile f "$out/foxglove/foxglove.json" '.foxglove = $f[0]' "$out/bench.json" \
    > "$out/bench.tmp" && mv "$out/bench.tmp" "$out/bench.json"
fi
# How long a tune of one family over six cases takes (tools/lib/bench_tune.sh).
if ((quick == 0)); then
  "$ROOT/tools/lib/bench_tune.sh" --out "$out/tune" >/dev/null
  jq --slurpfile t "$out/tune/tune.json" '.tune = $t[0]' "$out/bench.json" \
    > "$out/bench.tmp" && mv "$out/bench.tmp" "$out/bench.json"
fi
cat "$out/bench.json"
