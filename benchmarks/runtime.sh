#!/usr/bin/env bash
# The issue's real-time targets (paper Section 6.2, Table 3), measured with the three programs
# as separate processes over loopback:
#   realtime     25 Hz, 2,000 frames (80 s): deadline misses, plan latency p99, network p99
#   immediate    as realtime with a 2 ms flyback (FLYBACK_MS) and the node's --method motion
#                (immediate steering): share of immediate plans on time, deadline misses
#   accelerated  --speed S: samples/s sustained by sensor -> node -> one client, drops
# Usage: benchmarks/runtime.sh [realtime|immediate|accelerated|all] [FOVEA_BINARY]
#   env: FRAMES (2000), SPEEDS ("12 20"), ACCEL_FRAMES (1000), OUT (a temp folder),
#        SCENE (0: a built-in scene, ray cast per sample) or REPLAY (a range-sequence folder the
#        sensor replays: a look-up per sample instead of ray casting, for the accelerated runs),
#        FLYBACK_MS (2: the immediate run's sensor flyback), PLAN_MARGIN_MS (1: its node's
#        --plan-margin-ms),
#        RT_PRIORITY (0: ordinary scheduling; N: --rt-priority N for sensor and node, SCHED_FIFO
#        on their deadline-path threads, needs root or CAP_SYS_NICE), SCANNER_NICE (the sensor's
#        --scanner-nice: unset keeps its default, 10, in realtime runs and 0 in accelerated ones)
# Prints a summary and leaves the JSON statistics in $OUT. Loopback only; every process is
# bounded by --frames and --duration.
set -euo pipefail
mode="${1:-all}"
fovea="${2:-$(dirname "$0")/../build/apps/fovea}"
frames="${FRAMES:-2000}"
speeds="${SPEEDS:-12 20}"
accel_frames="${ACCEL_FRAMES:-1000}"
scene="${SCENE:-0}"
source_args=(--scene "$scene")
[ -n "${REPLAY:-}" ] && source_args=(--replay "$REPLAY")
rt_args=()
[ "${RT_PRIORITY:-0}" != 0 ] && rt_args=(--rt-priority "$RT_PRIORITY")
sensor_args=()
# Accelerated runs un-nice the simulator by default: at 12x its thread needs most of a core, and
# niced (the real-time default, so that ray casting yields to the I/O threads) it starves
# behind them and lags its clock (measured: 8.0 M samples/s niced, 10.1-10.6 M un-niced).
[ -n "${SCANNER_NICE:-}" ] && sensor_args=(--scanner-nice "$SCANNER_NICE")
flyback_ms="${FLYBACK_MS:-2}"
run_sensor_args=()  # per run: extra sensor options
out="${OUT:-$(mktemp -d -t fovea-bench-XXXXXX)}"
mkdir -p "$out"
[ -x "$fovea" ] || { echo "runtime.sh: no fovea binary at $fovea" >&2; exit 2; }

pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap cleanup EXIT

wait_port() {  # wait_port LOGFILE -> prints the port from "listening on ...:PORT"
  for _ in $(seq 1 200); do
    port=$(grep -oE 'listening (for clients )?on 127\.0\.0\.1:[0-9]+' "$1" 2>/dev/null | grep -oE '[0-9]+$' | head -1 || true)
    [ -n "$port" ] && { echo "$port"; return 0; }
    sleep 0.05
  done
  echo "runtime.sh: no port in $1" >&2; cat "$1" >&2; return 1
}

# run NAME SPEED FRAMES [NODE_ARGS...]: one sensor, one node, one client.
run() {
  local name="$1" speed="$2" n="$3"; shift 3
  local dir="$out/$name"; mkdir -p "$dir"
  local seconds; seconds=$(python3 -c "print(int($n * 0.04 / $speed + 30))")
  local nice_args=("${sensor_args[@]}")
  [[ -z "${SCANNER_NICE:-}" && $name == accelerated* ]] && nice_args=(--scanner-nice 0)
  "$fovea" sensor "${source_args[@]}" --listen 127.0.0.1:0 --speed "$speed" --frames "$n" \
    --duration "$seconds" --stats-json "$dir/sensor.json" "${rt_args[@]}" "${nice_args[@]}" "${run_sensor_args[@]}" >"$dir/sensor.log" 2>&1 &
  pids+=($!); local sensor_pid=$!
  local sport; sport=$(wait_port "$dir/sensor.log")
  "$fovea" node --sensor "127.0.0.1:$sport" --listen 127.0.0.1:0 --frames "$n" --no-reconnect \
    --duration "$seconds" --client-queue 64 --stats --stats-every 10 --stats-json "$dir/node.json" "${rt_args[@]}" "$@" \
    >"$dir/node.log" 2>&1 &
  pids+=($!); local node_pid=$!
  local nport; nport=$(wait_port "$dir/node.log")
  "$fovea" client --node "127.0.0.1:$nport" --duration "$seconds" \
    --stats-json "$dir/client.json" >"$dir/client.log" 2>&1 &
  pids+=($!); local client_pid=$!
  wait "$sensor_pid" "$node_pid"
  sleep 0.5
  kill -INT "$client_pid" 2>/dev/null || true
  wait "$client_pid" || true
}

report() {  # report NAME SPEED
  python3 - "$out/$1" "$2" <<'PY'
import json, sys
d, speed = sys.argv[1], float(sys.argv[2])
s = json.load(open(f"{d}/sensor.json")); n = json.load(open(f"{d}/node.json"))
c = json.load(open(f"{d}/client.json"))
t = n["timing_ms"]
def f(x): return "-" if x is None else f"{x:.3f}"
print(f"== {d} (speed {speed:g}) ==")
print(f"frames: sensor {s['frames_streamed']}, node {n['frames']['total']}, client {c['frames']['total']}"
      f" (dropped by node {c['dropped_by_node']}, gaps {c['frame_number_gaps']})")
print(f"scheduling: node {'SCHED_FIFO' if n.get('realtime') else 'ordinary'}"
      f"{' (refused: ' + n['realtime_error'] + ')' if n.get('realtime_error') else ''}, sensor I/O "
      f"{'SCHED_FIFO' if s.get('realtime') else 'ordinary'}"
      f"{' (refused: ' + s['realtime_error'] + ')' if s.get('realtime_error') else ''}")
print(f"deadline misses: node {n['deadline_misses']['total']} {n['deadline_misses']}, sensor "
      f"{s['deadline_misses']} (start-up fallbacks {s['startup_fallbacks']}); plans late {s['plans']['late']}")
for key in ["data_receiver", "attention", "planner", "sensor_control_cycle", "plan_latency",
            "plan_turnaround", "network_interface"]:
    v = t[key]
    print(f"  {key:22s} median {f(v['median'])}  p99 {f(v['p99'])}  max {f(v['max'])} ms  (n={v['count']})")
print(f"  client latency         median {f(c['latency_ms']['median'])}  p99 {f(c['latency_ms']['p99'])}  "
      f"max {f(c['latency_ms']['max'])} ms")
rate = 1e6 * speed  # samples per second of sensor time x speed
wall = s["elapsed_s"]
print(f"samples sent {s['samples_sent']} in {wall:.2f} s: {s['samples_sent']/wall/1e6:.2f} M measured samples/s "
      f"({rate/1e6:.0f} M sample slots/s); sensor max lag {s['max_lag_ms']:.2f} ms, dropped {s['dropped_messages']}")
sc = s.get("scan_ms", {})
print(f"sensor ray casting per frame: median {f(sc.get('median'))}  p99 {f(sc.get('p99'))} ms "
      f"(frame period {40 / speed:g} ms: when the scan takes most of it, the sensor lags its clock "
      f"and the flyback window of immediate steering closes)")
# The issue's targets. These are timing, so they are judged here and not in test_runtime (whose
# checks must hold on a loaded CI machine: it asserts the accounting of misses, not their absence).
def verdict(name, ok, detail): print(f"  target {name:34s} {'met' if ok else 'MISSED'}  ({detail})")
misses = n["deadline_misses"]["total"]
im = n.get("immediate", {})
judged = im.get("on_time", 0) + im.get("fell_back", 0) + im.get("missed", 0)
if judged > 0:
    print(f"immediate steering: {im['on_time']} on time, {im['fell_back']} fell back, "
          f"{im['missed']} missed, {im['unanswered']} unanswered; client saw "
          f"{c.get('regions_immediate', 0)} immediate regions of {c['regions']}")
    share = im["on_time"] / judged
    verdict("immediate plans on time >= 95%", share >= 0.95, f"{100 * share:.1f}% of {judged}")
if speed == 1:
    verdict("zero deadline misses", misses == 0 and s["deadline_misses"] == 0,
            f"node {misses}, sensor {s['deadline_misses']}")
    p99 = t["plan_latency"]["p99"]
    verdict("plan latency p99 <= 2 ms", p99 is not None and p99 <= 2.0, f"{f(p99)} ms")
    p99 = t["network_interface"]["p99"]
    verdict("network interface p99 <= 5 ms", p99 is not None and p99 <= 5.0, f"{f(p99)} ms")
else:
    measured = s["samples_sent"] / wall if wall > 0 else 0.0
    verdict(">= 10 M samples/s sustained", measured >= 10e6, f"{measured/1e6:.2f} M/s")
    verdict("no drops toward the client", c["dropped_by_node"] == 0 and c["frame_number_gaps"] == 0,
            f"dropped {c['dropped_by_node']}, gaps {c['frame_number_gaps']}")
PY
}

if [ "$mode" = realtime ] || [ "$mode" = all ]; then
  run realtime 1 "$frames" --method paper
  report realtime 1
fi
if [ "$mode" = immediate ] || [ "$mode" = all ]; then
  run_sensor_args=(--flyback-ms "$flyback_ms")
  run immediate 1 "$frames" --method motion --plan-margin-ms "${PLAN_MARGIN_MS:-1}"
  run_sensor_args=()
  report immediate 1
fi
if [ "$mode" = accelerated ] || [ "$mode" = all ]; then
  for speed in $speeds; do
    run "accelerated-x$speed" "$speed" "$accel_frames" --method paper --plan-margin-ms 0.2
    report "accelerated-x$speed" "$speed"
  done
fi
echo "statistics: $out"
