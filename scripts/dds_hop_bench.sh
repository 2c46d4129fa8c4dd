#!/usr/bin/env bash
# DDS hop benchmark: one-way latency of a SensorFrame between two processes
# on this host. xvert_dds_ping writes frames at a fixed rate, stamping
# send_mono_ns (CLOCK_MONOTONIC) just before Write; xvert_listen takes them
# through a WaitSet and records take time minus send_mono_ns. Runs twice:
# shared memory allowed (Fast DDS data sharing / SHM transport), then UDPv4
# only (--no-shm, loopback). Prints p50 and p99 for each beside eProsima's
# published Fast DDS figures and the ratio.
#
#   scripts/dds_hop_bench.sh [--seconds S] [--rate HZ] [--cpu N] [--build DIR]
#
#   --seconds S   frames for S seconds per mode (default 10)
#   --rate HZ     frame rate (default 200, the rig's)
#   --cpu N       pin both processes (DDS threads included) to CPU N; default
#                 not pinned. Placement changes the result: report it.
#   --build DIR   build directory (default build/); built if needed
#
# Exit status: 0; 1 if a run lost, duplicated or miscounted frames; 2 on a
# set-up failure.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="$ROOT/build"
SECS=10
RATE=200
CPU=-1
while (( $# )); do
  case "$1" in
    --seconds) SECS="$2"; shift 2 ;;
    --rate) RATE="$2"; shift 2 ;;
    --cpu) CPU="$2"; shift 2 ;;
    --build) BUILD="$2"; shift 2 ;;
    -h|--help) sed -n '2,21p' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "dds_hop_bench: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

# eProsima's published Fast DDS latency for small samples over UDP loopback
# on a desktop Xeon (their latency benchmark), in microseconds.
REF_P50_US=8
REF_P99_US=14

TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
if [[ ! -f "$BUILD/build.ninja" && ! -f "$BUILD/Makefile" ]]; then
  cmake -S "$ROOT" -B "$BUILD" -G Ninja >"$TMP/build.log" 2>&1 || { cat "$TMP/build.log" >&2; exit 2; }
fi
cmake --build "$BUILD" --target xvert_listen xvert_dds_ping >>"$TMP/build.log" 2>&1 || { cat "$TMP/build.log" >&2; exit 2; }
LISTEN="$BUILD/hil_server/xvert_listen"
PING="$BUILD/hil_server/xvert_dds_ping"

# A domain and partition of its own, away from the rig (0) and the tests
# (100..199).
DOMAIN=$(( 200 + $$ % 30 ))
PARTITION="xvert_hop_bench_$$"
COUNT=$(python3 -c "print(round($RATE * $SECS))")

# The last two modes hold a PM QoS wake-up latency request of 0 us
# (/dev/cpu_dma_latency, as cyclictest and xvert_rt_sim do during a run): the
# idle vCPU then polls instead of halting, and a cross-CPU wake-up is cheap.
MODES="shm udp"
if [[ -w /dev/cpu_dma_latency ]]; then MODES="shm udp shm_qos udp_qos"; fi
status=0
for mode in $MODES; do
  flags=(--domain "$DOMAIN" --partition "$PARTITION" --cpu "$CPU")
  [[ "$mode" == udp* ]] && flags+=(--no-shm)
  if [[ "$mode" == *_qos ]]; then
    exec 3>/dev/cpu_dma_latency
    printf '\0\0\0\0' >&3
  fi
  # The listener stops when the writer leaves; --duration only bounds it.
  "$LISTEN" --topic frames "${flags[@]}" --duration "$(( SECS + 30 ))" --until-unmatched \
    --expect-count "$COUNT" --json >"$TMP/listen_$mode.json" 2>"$TMP/listen_$mode.err" &
  lpid=$!
  if ! "$PING" "${flags[@]}" --rate "$RATE" --duration "$SECS" --json >"$TMP/ping_$mode.json" 2>"$TMP/ping_$mode.err"; then
    echo "dds_hop_bench: xvert_dds_ping ($mode) failed:" >&2
    cat "$TMP/ping_$mode.err" >&2
    kill "$lpid" 2>/dev/null || true
    wait "$lpid" 2>/dev/null || true
    exit 2
  fi
  lstatus=0
  wait "$lpid" || lstatus=$?
  if (( lstatus == 2 )) || [[ ! -s "$TMP/listen_$mode.json" ]]; then
    echo "dds_hop_bench: xvert_listen ($mode) failed:" >&2
    cat "$TMP/listen_$mode.err" >&2
    exit 2
  fi
  (( lstatus == 0 )) || status=1
  if [[ "$mode" == *_qos ]]; then exec 3>&-; fi
done

python3 - "$TMP" "$RATE" "$SECS" "$CPU" "$REF_P50_US" "$REF_P99_US" $MODES <<'EOF'
import json, os, platform, sys
tmp, rate, secs, cpu, ref50, ref99 = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), float(sys.argv[5]), float(sys.argv[6])
load = os.getloadavg()
print(f"DDS hop benchmark: SensorFrame at {rate:g} Hz for {secs:g} s, xvert_dds_ping -> xvert_listen, two processes on one host")
print(f"  host {platform.node()}, kernel {platform.release()}, {os.cpu_count()} CPUs, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
print(f"  placement: {'both pinned to CPU %d' % cpu if cpu >= 0 else 'not pinned'}, SCHED_OTHER; latency = take time (WaitSet thread) - send_mono_ns, CLOCK_MONOTONIC")
print()
print(f"  {'mode':<26}{'received':>12}{'gaps':>6}{'p50 us':>9}{'p99 us':>9}{'max us':>9}{'Write p50 us':>14}{'p50 / ref':>11}{'p99 / ref':>11}")
names = {"shm": "shared memory allowed", "udp": "UDPv4 loopback only",
         "shm_qos": "shm, cpu_dma_latency 0", "udp_qos": "UDPv4, cpu_dma_latency 0"}
for mode in sys.argv[7:]:
    l = json.load(open(f"{tmp}/listen_{mode}.json"))
    p = json.load(open(f"{tmp}/ping_{mode}.json"))
    lat = l.get("latency_us") or {}
    p50, p99, mx = lat.get("p50", float("nan")), lat.get("p99", float("nan")), lat.get("max", float("nan"))
    print(f"  {names[mode]:<26}{str(l['received']) + '/' + str(p['sent']):>12}{l['gaps']:>6}{p50:>9.1f}{p99:>9.1f}{mx:>9.1f}"
          f"{p['write_us']['p50']:>14.1f}{'x%.1f' % (p50 / ref50):>11}{'x%.1f' % (p99 / ref99):>11}")
print()
print(f"  reference: eProsima's published Fast DDS figures, small samples over UDP loopback on a desktop Xeon:")
print(f"             p50 ~{ref50:g} us, p99 ~{ref99:g} us")
EOF
exit "$status"
