#!/usr/bin/env bash
# What watching a rig costs: one real-time HITL rig at 200 Hz (scripts/hitl_loop.sh:
# xvert_fc_emulator, xvert_hil_server, xvert_rt_sim SCHED_FIFO) run three
# times in one go, each in a partition of its own:
#
#   bare    nobody watching;
#   mcap    xvert_hil_monitor --record-mcap (+ --latency-log): every sample of
#           every topic into an MCAP file;
#   bridge  xvert_foxglove_bridge with one client taking everything
#           (tests/interop/mcap/read_all.mjs, @foxglove/ws-protocol: every
#           channel subscribed, every message decoded).
#
# Prints the rig's own figures side by side (FC-link RTT p50/p99 from the
# server; loop overruns, missed deadlines, wake-up latency p99 and the loop
# delay the plant felt from the simulator; replies lost) and the observers'
# CPU over the rig's run, from /proc/PID/stat (utime + stime), in % of one
# core. The observers read over DDS only: the rig never waits for them, so any
# difference in the rig's figures is the CPU they take from a 2-vCPU host.
#
#   scripts/observer_cost.sh [--duration S (30)] [--out DIR (out/observer_cost)] [--build DIR (build)]
#
# Without node/npm (or the npm registry), the bridge run has no client and
# says so. Exit status: 1 if a run did not finish.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="$ROOT/build" OUT="$ROOT/out/observer_cost" DURATION=30
while [ $# -gt 0 ]; do
  case "$1" in
    --duration) DURATION=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --build) BUILD=$2; shift 2 ;;
    *) echo "observer_cost: unknown option '$1'" >&2; exit 2 ;;
  esac
done
for b in controllers/xvert_fc_emulator hil_server/xvert_hil_server rt_sim/xvert_rt_sim hil_server/xvert_hil_monitor \
         hil_server/xvert_foxglove_bridge; do
  [ -x "$BUILD/$b" ] || { echo "observer_cost: $BUILD/$b is not built" >&2; exit 1; }
done
mkdir -p "$OUT"
# The Node client (tests/interop/mcap/node_deps.sh installs its packages);
# in a subshell, since node_deps.sh exits when it cannot.
HERE="$ROOT/tests/interop/mcap"
NODE_DIR="$BUILD/tests/interop/mcap"
NODE_OK=0
if why=$(BUILD="$BUILD" HERE="$HERE" bash -c 'source "$HERE/node_deps.sh" read_all.mjs' 2>&1); then
  NODE_OK=1
else
  echo "observer_cost: the bridge runs without a client: $why" >&2
fi
CLK_TCK=$(getconf CLK_TCK)
cpu_ticks() { awk '{print $14 + $15}' "/proc/$1/stat" 2>/dev/null || echo 0; }
now_s() { /usr/bin/python3 -c 'import time; print(f"{time.monotonic():.3f}")'; }

run() {  # variant
  local v=$1 dir="$OUT/$1" part="obs_${1}_$$_$RANDOM"
  rm -rf "$dir"
  mkdir -p "$dir"
  local pids=() names=()
  case "$v" in
    mcap)
      "$BUILD/hil_server/xvert_hil_monitor" --partition "$part" --record-mcap "$dir/run.mcap" \
        --latency-log "$dir/latency_log.csv" >/dev/null 2>"$dir/monitor.err" &
      pids+=($!) names+=("xvert_hil_monitor --record-mcap") ;;
    bridge)
      local port=$((45900 + $$ % 90))
      "$BUILD/hil_server/xvert_foxglove_bridge" --partition "$part" --address 127.0.0.1 --port "$port" \
        --report-json "$dir/bridge.json" >/dev/null 2>"$dir/bridge.err" &
      pids+=($!) names+=("xvert_foxglove_bridge")
      if [ "$NODE_OK" -eq 1 ]; then
        sleep 0.5
        node "$NODE_DIR/read_all.mjs" "ws://127.0.0.1:$port" "$dir" >"$dir/client.json" 2>"$dir/client.err" &
        pids+=($!) names+=("its client (node read_all.mjs)")
        for _ in $(seq 100); do [ -f "$dir/ready" ] && break; sleep 0.1; done
      fi ;;
  esac
  sleep 1
  local t0 c0=() c1=()
  t0=$(now_s)
  for p in "${pids[@]}"; do c0+=("$(cpu_ticks "$p")"); done
  XVERT_HITL_PARTITION="$part" bash "$ROOT/scripts/hitl_loop.sh" --build "$BUILD" --duration "$DURATION" --out "$dir" \
    --quiet >"$dir/hitl_loop.txt" 2>&1
  local rc=$? t1
  t1=$(now_s)
  for p in "${pids[@]}"; do c1+=("$(cpu_ticks "$p")"); done
  touch "$dir/done"  # the client prints its counts and leaves
  sleep 1
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null; done
  : >"$dir/observers.txt"
  for i in "${!pids[@]}"; do
    /usr/bin/python3 -c "import sys; print(f'{sys.argv[1]}\t{100.0 * (int(sys.argv[3]) - int(sys.argv[2])) / int(sys.argv[4]) / (float(sys.argv[6]) - float(sys.argv[5])):.2f}')" \
      "${names[$i]}" "${c0[$i]}" "${c1[$i]}" "$CLK_TCK" "$t0" "$t1" >>"$dir/observers.txt"
  done
  [ "$rc" -eq 0 ] && [ -s "$dir/rt_sim.json" ] && [ -s "$dir/hil_server.json" ] || {
    echo "observer_cost: the $v run failed (see $dir/hitl_loop.txt)" >&2; return 1; }
}

fail=0
for v in bare mcap bridge; do
  echo "observer_cost: $v, ${DURATION} s at 200 Hz ..." >&2
  run "$v" || fail=1
done
/usr/bin/python3 - "$OUT" "$DURATION" <<'PY'
import json, os, sys
out, duration = sys.argv[1], sys.argv[2]
variants = ["bare", "mcap", "bridge"]
rep = {}
for v in variants:
    d = f"{out}/{v}"
    try:
        rep[v] = (json.load(open(f"{d}/rt_sim.json")), json.load(open(f"{d}/hil_server.json")))
    except (OSError, ValueError):
        rep[v] = None
us = lambda ns: f"{ns / 1e3:.1f}"
rows = [
    ("FC link RTT p50 [us]", lambda r, h: us(h["rtt"]["p50_ns"])),
    ("FC link RTT p99 [us]", lambda r, h: us(h["rtt"]["p99_ns"])),
    ("replies lost", lambda r, h: str(h["lost"])),
    ("loop overruns", lambda r, h: str(r["overruns"])),
    ("missed deadlines", lambda r, h: str(r["missed_deadlines"])),
    ("wake-up latency p99 [us]", lambda r, h: us(r["wakeup_latency"]["p99_ns"])),
    ("loop delay p50 [us]", lambda r, h: us(r["loop_delay"]["p50_ns"])),
    ("loop delay p99 [us]", lambda r, h: us(r["loop_delay"]["p99_ns"])),
    ("steps", lambda r, h: str(r["steps"])),
    ("hil_server CPU [% of a core]", lambda r, h: f"{100.0 * h['cpu_seconds'] / max(h['wall_seconds'], 1e-9):.2f}"),
]
print(f"The rig at 200 Hz, {duration} s each, with and without observers (load average {os.getloadavg()[0]:.1f} at the end)")
print(f"  {'':<32}" + "".join(f"{v:>12}" for v in variants))
for name, f in rows:
    print(f"  {name:<32}" + "".join(f"{(f(*rep[v]) if rep[v] else '-'):>12}" for v in variants))
print("Observers' CPU over the rig's run (/proc/PID/stat utime + stime) [% of one core]:")
for v in variants:
    p = f"{out}/{v}/observers.txt"
    for line in (open(p).read().splitlines() if os.path.exists(p) else []):
        who, pct = line.split("\t")
        print(f"  {v:<8} {who:<36} {float(pct):6.2f}")
c = f"{out}/bridge/client.json"
if os.path.exists(c) and os.path.getsize(c) > 0:
    t = json.load(open(c))["topics"]
    got = sum(x["messages"] for x in t.values()); bad = sum(x["decode_errors"] for x in t.values())
    frames = t.get("xvert_sensor_frame", {}).get("messages", 0)
    pub = rep["bridge"][0]["frames_published"] if rep["bridge"] else 0
    print(f"  the bridge's client took {got} messages on {len(t)} channels ({frames} of {pub} frames), {bad} decode errors")
m = f"{out}/mcap/monitor.err"
if os.path.exists(m):
    for line in open(m):
        if "MCAP:" in line: print("  " + line.strip())
PY
exit "$fail"
