#!/usr/bin/env bash
# The HIL server's cost, measured like with like in one run:
#
#   bare  xvert_udp_pingpong --fc-protocol -> xvert_fc_emulator: valid
#         downlinks at 200 Hz straight to the emulated FC, each round trip
#         timed from just before sendto to the reply's kernel receive stamp
#   loop  xvert_rt_sim -> xvert_hil_server -> the same xvert_fc_emulator
#         (scripts/hitl_loop.sh), the round trip timed by the server the same
#         way (send_time_ns, taken just before sendto -> the reply's stamp)
#
# Same FC binary, controller (INDI), gains and rate in both, pinned to the
# same CPU (the rig's loop cpu, away from the server's: on a board it would
# not share the server's CPU, and a co-located FC woken by the downlink's
# sendto would preempt the server inside it) as SCHED_FIFO FC_FIFO (60,
# below rt_sim's loop); the bare client sits on the server's CPU (the rig's
# dds_cpu) as SCHED_FIFO SERVER_FIFO (70), as the server's downlink and
# uplink threads do (xvert_hil_server --fifo); one /dev/cpu_dma_latency
# request (0 us) is held across the whole bench when the device is
# writable, so that both see the same power-management QoS. The two alternate in ROUNDS rounds (bare first
# in odd rounds, loop first in even ones), so that machine noise (other
# builds, a VM's neighbours) hits both alike. The samples of all rounds are
# pooled (exact percentiles).
#
# Printed:
#   - the round trip, FC processing and network part (round trip - FC) of
#     both, and loop - bare at each percentile: what running inside the rig
#     does to the link (the rest of the rig's load; not the server's own
#     processing, which neither round trip contains);
#   - the server's time, measured directly by the server on its clock:
#     downlink (DDS sample taken -> sendto returned) and uplink (the reply's
#     kernel stamp -> the command's DataWriter::write returned), per round,
#     each with its parts, which add up to it exchange by exchange: the
#     server's own code (take -> sendto called; recvmsg returned -> write
#     called: target p99 < 20 us), the kernel's (inside sendto, which on
#     loopback also runs the FC's receive path; stamp -> recvmsg returned,
#     the delivery and the thread's wake-up, printed beside the bare
#     client's own) and DDS's (inside DataWriter::write);
#   - the server's CPU at 200 Hz from /proc/PID/stat (utime + stime) over
#     the steady part of each loop run, excluding start-up and shut-down
#     (target < 5 % of one core).
#
#   scripts/hil_latency_bench.sh [seconds=30] [rounds=3]
#     seconds: of each kind in total (each round runs seconds/rounds of each)
#   Environment: SERVER_FIFO (70) and FC_FIFO (60), 0 for SCHED_OTHER;
#   NO_SECURITY=1 runs the loop without DDS Security (default: the rig's);
#   XVERT_BENCH_NO_SETUP=1 skips scripts/setup.sh (binaries already built).
# Exit status 0; 1 if a component failed; 2 on bad usage.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SECS=${1:-30}
ROUNDS=${2:-3}
case "$SECS$ROUNDS" in *[!0-9]*) echo "usage: hil_latency_bench.sh [seconds] [rounds]" >&2; exit 2 ;; esac
[ "$ROUNDS" -ge 1 ] || { echo "hil_latency_bench: rounds >= 1" >&2; exit 2; }
PER=$((SECS / ROUNDS))
[ "$PER" -ge 6 ] || { echo "hil_latency_bench: at least 6 s per round (seconds / rounds)" >&2; exit 2; }
BUILD="$ROOT/build"
if [ "${XVERT_BENCH_NO_SETUP:-0}" != 1 ]; then bash "$ROOT/scripts/setup.sh" >&2 || exit 2; fi
OUT=$(mktemp -d)
EPID=""
cleanup() {
  [ -n "$EPID" ] && kill -INT "$EPID" 2>/dev/null && wait "$EPID" 2>/dev/null
  rm -rf "$OUT"
}
trap cleanup EXIT
GAINS="$ROOT/config/gains/hitl.yaml"
SECURITY_ARGS=()
[ "${NO_SECURITY:-0}" = 1 ] && SECURITY_ARGS=(--no-security)
SERVER_FIFO=${SERVER_FIFO:-70}
FC_FIFO=${FC_FIFO:-60}
# The rig's CPU for the server's (DDS) threads: the bare client goes there too.
CPU=$(sed -n 's/^ *dds_cpu: *\(-\{0,1\}[0-9]*\).*/\1/p' "$ROOT/config/rig.yaml" | head -n 1)
CPU=${CPU:--1}
[ "$CPU" -lt "$(nproc)" ] || CPU=-1
# The FC's CPU: the rig's loop cpu (rt_sim's loop sleeps most of each period).
FC_CPU=$(sed -n 's/^ *cpu: *\(-\{0,1\}[0-9]*\).*/\1/p' "$ROOT/config/rig.yaml" | head -n 1)
FC_CPU=${FC_CPU:--1}
[ "$FC_CPU" -lt "$(nproc)" ] || FC_CPU=-1
PMQOS="not held (/dev/cpu_dma_latency not writable)"
if [ -w /dev/cpu_dma_latency ] && exec 9>/dev/cpu_dma_latency 2>/dev/null; then
  printf '\x00\x00\x00\x00' >&9 && PMQOS="held at 0 us for the whole bench"
fi
TICK=$(getconf CLK_TCK)

# cpu_ticks PID: utime + stime of the process (all its threads), in ticks.
cpu_ticks() {
  # The command name (field 2) may hold spaces: cut after its closing ')'.
  local rest
  rest=$(sed 's/^.*) //' "/proc/$1/stat" 2>/dev/null) || return 1
  set -- $rest
  echo $(( ${12} + ${13} ))
}

run_bare() {  # ROUND
  local r=$1 port=$((47900 + 2 * ($$ % 40))) i
  "$BUILD/controllers/xvert_fc_emulator" --bind 127.0.0.1 --port "$port" --server 127.0.0.1 --controller INDI \
    --gains "$GAINS" --cpu "$FC_CPU" --fifo "$FC_FIFO" --quiet --stats-json "$OUT/bare_$r.emu.json" >"$OUT/bare_$r.emu.txt" 2>&1 &
  EPID=$!
  sleep 0.5
  "$BUILD/drivers/xvert_udp_pingpong" --client --fc-protocol --to "127.0.0.1:$port" --rate 200 \
    --count $((PER * 200)) --warmup 200 --cpu "$CPU" --fifo "$SERVER_FIFO" --json "$OUT/bare_$r.json" --samples-out "$OUT/bare_$r.csv" \
    >"$OUT/bare_$r.txt" 2>&1
  i=$?
  kill -INT "$EPID" 2>/dev/null
  wait "$EPID" 2>/dev/null
  EPID=""
  [ "$i" -le 1 ] || { echo "bare round $r failed:"; cat "$OUT/bare_$r.txt"; exit 1; }
}

run_loop() {  # ROUND
  local r=$1 dir="$OUT/loop_$r" pid="" t1 c1 t2 c2 rows
  bash "$ROOT/scripts/hitl_loop.sh" --controller INDI --gains "$GAINS" --fc-cpu "$FC_CPU" --fc-fifo "$FC_FIFO" \
    --server-fifo "$SERVER_FIFO" --duration "$PER" --quiet "${SECURITY_ARGS[@]}" \
    --build "$BUILD" \
    --out "$dir" >"$OUT/loop_$r.txt" 2>&1 &
  local lpid=$!
  # The steady part: from the first second of replies to 2 s before the end.
  for _ in $(seq 300); do
    [ -s "$dir/hil_server.pid" ] && pid=$(cat "$dir/hil_server.pid")
    rows=$(wc -l <"$dir/latency_log.csv" 2>/dev/null || echo 0)
    [ -n "$pid" ] && [ "$rows" -gt 200 ] && break
    sleep 0.1
  done
  if [ -n "$pid" ] && c1=$(cpu_ticks "$pid"); then
    t1=$(date +%s.%N)
    sleep $((PER - 3))
    c2=$(cpu_ticks "$pid") && t2=$(date +%s.%N) && echo "$c1 $c2 $t1 $t2 $TICK" >"$OUT/loop_$r.cpu"
  fi
  wait "$lpid" || { echo "loop round $r failed:"; tail -20 "$OUT/loop_$r.txt"; exit 1; }
  [ -s "$dir/hil_server.json" ] || { echo "loop round $r: no server report"; tail -20 "$OUT/loop_$r.txt"; exit 1; }
}

for r in $(seq "$ROUNDS"); do
  if [ $((r % 2)) -eq 1 ]; then run_bare "$r"; run_loop "$r"; else run_loop "$r"; run_bare "$r"; fi
done

echo "DDS Security in the loop: $([ ${#SECURITY_ARGS[@]} -gt 0 ] && echo "off (NO_SECURITY=1)" || echo "as the rig says (config/rig.yaml security.enabled)")"
/usr/bin/python3 - "$OUT" "$ROUNDS" "$PER" "$CPU" "$PMQOS" "$FC_CPU" "$SERVER_FIFO" "$FC_FIFO" <<'PY'
import csv, json, math, os, sys
out, rounds, per, cpu, pmqos, fc_cpu = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], sys.argv[5], sys.argv[6]
sfifo, ffifo = int(sys.argv[7]), int(sys.argv[8])
sched = lambda p: f"SCHED_FIFO {p}" if p > 0 else "SCHED_OTHER"

def pct(v, q):  # nearest rank
    if not v: return float("nan")
    return v[max(0, min(len(v) - 1, math.ceil(q / 100.0 * len(v)) - 1))]
Q = [50, 90, 99, 99.9]
def stats(v):
    v = sorted(v)
    return [len(v)] + [pct(v, q) / 1e3 for q in Q] + [(v[-1] if v else float("nan")) / 1e3]

bare = {"rtt": [], "fc": [], "net": []}
loop = {"rtt": [], "fc": [], "net": []}
bare_lost = loop_lost = 0
for r in range(1, rounds + 1):
    for row in csv.DictReader(open(f"{out}/bare_{r}.csv")):
        k, p = int(row["rtt_kernel_ns"]), int(row["fc_proc_ns"])
        if k < 0: bare_lost += 1; continue
        bare["rtt"].append(k); bare["fc"].append(p); bare["net"].append(k - p)
    with open(f"{out}/loop_{r}/latency_log.csv") as f:
        for row in csv.DictReader(line for line in f if not line.startswith("#")):
            if row["class"] == "lost": loop_lost += 1; continue
            if row["class"] not in ("on_time", "late") or row["kernel_timestamp"] != "1": continue
            k, p = int(row["rtt_ns"]), int(row["fc_ns"])
            loop["rtt"].append(k); loop["fc"].append(p); loop["net"].append(k - p)

print(f"HIL server latency bench: {rounds} rounds of {per} s bare + {per} s loop, alternating; 200 Hz; "
      f"FC xvert_fc_emulator INDI on CPU {fc_cpu}, {sched(ffifo)} (same binary, gains, CPU in both); "
      f"bare client and server link threads on CPU {cpu}, {sched(sfifo)}; "
      f"PM QoS {pmqos}")
hdr = f"  {'':<46}{'n':>8}{'p50':>9}{'p90':>9}{'p99':>9}{'p99.9':>9}{'max':>10}"
def line(name, s): print(f"  {name:<46}{s[0]:>8}" + "".join(f"{x:>9.1f}" for x in s[1:5]) + f"{s[5]:>10.1f}")
print("FC link, both measured from just before sendto to the reply's kernel receive stamp [us]")
print(hdr)
rows = [("round trip", "rtt"), ("  FC processing (fc_proc_ns)", "fc"), ("  network (round trip - FC)", "net")]
for name, k in rows:
    b, l = stats(bare[k]), stats(loop[k])
    line(f"bare  {name}", b)
    line(f"loop  {name}", l)
    print(f"  {'      loop - bare':<46}{'':>8}" + "".join(f"{l[i] - b[i]:>+9.1f}" for i in range(1, 5)) + f"{l[5] - b[5]:>+10.1f}")
print(f"  lost: bare {bare_lost}, loop {loop_lost}")

print("The server's time, measured by hil_server per exchange, and its parts [us]")
print(hdr)
# Each window is the sum of its parts, exchange by exchange. The server's own
# processing is its code; the kernel's and DDS's parts are what the same
# calls cost any program on this machine (the bare client's own wake-up,
# reply stamp -> recvmsg returned, is printed beside the server's).
WINDOWS = (
    ("server_downlink", "downlink (DDS take -> sendto returned)", (
        ("server_downlink_code", "  server code (take -> sendto called)"),
        ("server_downlink_sendto", "  kernel: inside sendto"))),
    ("server_uplink", "uplink (reply stamp -> command written)", (
        ("server_uplink_wake", "  kernel: stamp -> recvmsg returned"),
        ("server_uplink_code", "  server code (recvmsg -> write called)"),
        ("server_uplink_write", "  DDS: inside DataWriter::write"))),
)
worst = {}
p50s = {}
for r in range(1, rounds + 1):
    h = json.load(open(f"{out}/loop_{r}/hil_server.json"))
    if r == 1: print(f"  server link threads as granted: {h.get('placement', '?')}")
    for key, name, parts in WINDOWS:
        for k, n in ((key, name),) + parts:
            s = h[k]
            line(f"round {r} {n}", [s["count"], s["p50_ns"] / 1e3, s["p90_ns"] / 1e3, s["p99_ns"] / 1e3,
                                    s["p999_ns"] / 1e3, s["max_ns"] / 1e3])
            worst[k] = max(worst.get(k, 0.0), s["p99_ns"] / 1e3)
            p50s.setdefault(k, []).append(s["p50_ns"] / 1e3)
bare_wake = []
for r in range(1, rounds + 1):
    for row in csv.DictReader(open(f"{out}/bare_{r}.csv")):
        k = int(row["rtt_kernel_ns"])
        if k >= 0: bare_wake.append(int(row["rtt_user_ns"]) - k)
line("bare client: kernel: stamp -> recvmsg returned", stats(bare_wake))
med = lambda v: sorted(v)[len(v) // 2]
code99 = max(worst["server_downlink_code"], worst["server_uplink_code"])
print(f"  server own processing (its code): downlink p50 {med(p50s['server_downlink_code']):.1f} us, "
      f"p99 {worst['server_downlink_code']:.1f} us; uplink p50 {med(p50s['server_uplink_code']):.1f} us, "
      f"p99 {worst['server_uplink_code']:.1f} us (worst round)  (target p99 < 20 us: "
      f"{'met' if code99 < 20 else 'NOT met'})")
print(f"  whole windows with the kernel's and DDS's parts: downlink p50 {med(p50s['server_downlink']):.1f} us, "
      f"p99 {worst['server_downlink']:.1f} us; uplink p50 {med(p50s['server_uplink']):.1f} us, "
      f"p99 {worst['server_uplink']:.1f} us (worst round)")

ticks = secs = 0.0
per_round = []
for r in range(1, rounds + 1):
    p = f"{out}/loop_{r}.cpu"
    if not os.path.exists(p): continue
    c1, c2, t1, t2, tick = open(p).read().split()
    dc, dt = (int(c2) - int(c1)) / int(tick), float(t2) - float(t1)
    ticks += dc; secs += dt; per_round.append(100.0 * dc / dt)
if secs > 0:
    cpu_pct = 100.0 * ticks / secs
    print(f"  hil_server CPU at 200 Hz (/proc/PID/stat utime+stime, steady part): {ticks:.2f} s over {secs:.1f} s = "
          f"{cpu_pct:.2f} % of one core; rounds " + ", ".join(f"{x:.2f} %" for x in per_round) +
          f"  (target < 5 %: {'met' if cpu_pct < 5 else 'NOT met'})")
else:
    print("  hil_server CPU: not measured (no server PID)")
PY
