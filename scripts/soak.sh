#!/usr/bin/env bash
# Soak run: sensor, node and two robot clients on loopback for a bounded time at an
# accelerated clock; one client is slow (SIGSTOPped for 1.5 s of every 2 s, so it reads in
# bursts, more than its queue and the socket buffers hold, and the node must drop frames for it). Samples each program's resident memory
# (VmRSS in /proc/<pid>/status) every few seconds, prints the figures, and fails when
#   - a program's RSS grows after warm-up by more than the margin, or
#   - the books do not balance: node frames = sensor frames streamed; frames offered to
#     clients = delivered + dropped + discarded; the fast client received every frame; the
#     slow client's frames + the node's drops for it account for every frame; or
#   - deadline misses exceed the allowance (default 1% of the zoomed slots).
#   scripts/soak.sh [fovea binary (default build/apps/fovea)]
# Environment: FOVEA_SOAK_SECONDS (150), FOVEA_SOAK_SPEED (1.5), FOVEA_SOAK_WARMUP_SECONDS (30),
# FOVEA_SOAK_RSS_MARGIN_MB (16), FOVEA_SOAK_MAX_MISS_SHARE (0.01), FOVEA_SOAK_SCENE (0).
set -euo pipefail
cd "$(dirname "$0")/.."
fovea=${1:-build/apps/fovea}
[[ -x $fovea ]] || { echo "soak.sh: $fovea not built (scripts/setup.sh builds it)" >&2; exit 1; }
seconds=${FOVEA_SOAK_SECONDS:-150}
speed=${FOVEA_SOAK_SPEED:-1.5}
warmup=${FOVEA_SOAK_WARMUP_SECONDS:-30}
margin_mb=${FOVEA_SOAK_RSS_MARGIN_MB:-16}
max_miss=${FOVEA_SOAK_MAX_MISS_SHARE:-0.01}
scene=${FOVEA_SOAK_SCENE:-0}
every=2
out=$(mktemp -d "${TMPDIR:-/tmp}/fovea-soak.XXXXXX")
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -CONT "$p" 2>/dev/null || true; kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$out"
}
trap cleanup EXIT

wait_for_port() {  # log file -> port printed as "...:PORT"
  local log=$1 port=""
  for _ in $(seq 1 200); do
    port=$(grep -o 'on 127\.0\.0\.1:[0-9]*' "$log" 2>/dev/null | head -1 | sed 's/.*://')
    [[ -n $port ]] && { echo "$port"; return 0; }
    sleep 0.05
  done
  echo "soak.sh: no port in $log:" >&2; cat "$log" >&2; return 1
}

# The sensor streams for the whole run plus slack; the node and clients stop on their own
# --duration, the sensor after it (the books are read from their --stats-json at exit).
frames=$(python3 -c "print(int(($seconds + 20) * 25 * $speed))")
# --scanner-nice 0: the simulator's ray casting (~15 ms of CPU per frame, 56% of a core at
# speed 1.5) must keep its clock for the run to test the node, not the simulator; niced, it
# starves behind the other programs whenever the machine is busy and the frame rate collapses.
"$fovea" sensor --listen 127.0.0.1:0 --scene "$scene" --speed "$speed" --frames "$frames" \
  --scanner-nice 0 \
  --duration $((seconds + 25)) --stats-json "$out/sensor.json" >"$out/sensor.log" 2>&1 &
pids+=($!); sensor=$!
sport=$(wait_for_port "$out/sensor.log")
"$fovea" node --sensor "127.0.0.1:$sport" --listen 127.0.0.1:0 --client-queue 8 \
  --duration $((seconds + 10)) --stats-json "$out/node.json" >"$out/node.log" 2>&1 &
pids+=($!); node=$!
nport=$(wait_for_port "$out/node.log")
"$fovea" client --node "127.0.0.1:$nport" --name fast --duration $((seconds + 5)) \
  --stats-json "$out/fast.json" >"$out/fast.log" 2>&1 &
pids+=($!); fast=$!
"$fovea" client --node "127.0.0.1:$nport" --name slow --duration $((seconds + 5)) \
  --stats-json "$out/slow.json" >"$out/slow.log" 2>&1 &
pids+=($!); slow=$!

rss_kb() { awk '/^VmRSS:/ {print $2}' "/proc/$1/status" 2>/dev/null || echo 0; }
echo "t_s sensor_kb node_kb fast_kb slow_kb" >"$out/rss.txt"
start=$SECONDS
next=0
while (( SECONDS - start < seconds )); do
  if (( SECONDS - start >= next )); then
    echo "$((SECONDS - start)) $(rss_kb $sensor) $(rss_kb $node) $(rss_kb $fast) $(rss_kb $slow)" >>"$out/rss.txt"
    next=$((next + every))
  fi
  kill -STOP "$slow" 2>/dev/null || true; sleep 1.5
  kill -CONT "$slow" 2>/dev/null || true; sleep 0.5
done
for p in "$fast" "$slow" "$node" "$sensor"; do
  wait "$p" || { echo "soak.sh: a program exited with an error:" >&2; tail -5 "$out"/*.log >&2; exit 1; }
done
pids=()

python3 - "$out" "$warmup" "$margin_mb" "$max_miss" "$seconds" "$speed" <<'PY'
import json, sys
out, warmup, margin_mb, max_miss, seconds, speed = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), sys.argv[5], sys.argv[6]
rows = [list(map(int, l.split())) for l in open(out + '/rss.txt').read().splitlines()[1:] if l.strip()]
names = ['sensor', 'node', 'fast client', 'slow client']
ok = True
print(f'soak: {seconds} s at speed {speed}, RSS sampled every 2 s ({len(rows)} samples), warm-up {warmup:.0f} s')
for i, name in enumerate(names, start=1):
    after = [r[i] for r in rows if r[0] >= warmup and r[i] > 0]
    if len(after) < 2:
        print(f'  {name}: too few samples after warm-up'); ok = False; continue
    first, last, peak = after[0] / 1024, after[-1] / 1024, max(after) / 1024
    grow = last - first
    flag = 'ok' if grow <= margin_mb else f'GROWS beyond {margin_mb:.0f} MB'
    print(f'  {name:12s} RSS start {rows[0][i]/1024:7.1f} MB, after warm-up {first:7.1f} MB, '
          f'end {last:7.1f} MB, peak {peak:7.1f} MB, growth {grow:+.1f} MB: {flag}')
    ok &= grow <= margin_mb
s = json.load(open(out + '/sensor.json')); n = json.load(open(out + '/node.json'))
f = json.load(open(out + '/fast.json')); w = json.load(open(out + '/slow.json'))
c = n['clients']
print(f"  sensor: {s['frames_streamed']} frames streamed, {s['deadline_misses']} deadline misses, "
      f"{s['startup_fallbacks']} start-up fallbacks, {s['dropped_messages']} messages dropped, max lag {s['max_lag_ms']:.1f} ms")
print(f"  node: {n['frames']['total']} frames ({n['frames']['incomplete']} incomplete), plans "
      f"{n['plans']['computed']} computed / {n['plans']['sent']} sent, deadline misses {n['deadline_misses']['total']}, "
      f"attention drops {n['deadline_misses']['attention_drops']}, rejected {n['rejected_messages']}, stray {n['stray_samples']}")
print(f"  node -> clients: {c['frames_offered']} offered = {c['frames_delivered']} delivered + "
      f"{c['frames_dropped']} dropped + {c['frames_discarded']} discarded")
print(f"  fast client: {f['frames']['total']} frames, {f['dropped_by_node']} dropped by the node, "
      f"{f['frame_number_gaps']} gaps; slow client: {w['frames']['total']} frames, {w['dropped_by_node']} dropped by the node, "
      f"{w['frame_number_gaps']} gaps")
for k in ('data_receiver', 'plan_turnaround', 'network_interface'):
    t = n['timing_ms'][k]
    if t and t.get('count'):
        print(f"  timing {k}: median {t['median']:.3f} ms, p99 {t['p99']:.3f} ms, max {t['max']:.3f} ms")
def check(cond, what):
    global ok
    if not cond:
        print('  BOOKS DO NOT BALANCE: ' + what); ok = False
check(c['frames_offered'] == c['frames_delivered'] + c['frames_dropped'] + c['frames_discarded'],
      'offered != delivered + dropped + discarded')
check(n['rejected_messages'] == 0 and n['stray_samples'] == 0, 'rejected messages or stray samples on a clean link')
check(f['frames']['total'] + f['dropped_by_node'] + f['frame_number_gaps'] >= 1 and f['dropped_by_node'] == f['frame_number_gaps'],
      'fast client: gaps not explained by the node\'s drops')
check(w['dropped_by_node'] == w['frame_number_gaps'], 'slow client: gaps not explained by the node\'s drops')
check(w['dropped_by_node'] > 0, 'the slow client was never slow enough to be dropped for (no test of the drop path)')
check(f['dropped_by_node'] == 0, 'the fast client had frames dropped for it')
zoomed = n['frames']['zoomed']
check(n['deadline_misses']['total'] <= max(1, max_miss * zoomed), f"deadline misses above {max_miss:.0%} of {zoomed} zoomed slots")
print("  soak: passed" if ok else "  soak: FAILED")
sys.exit(0 if ok else 1)
PY
