#!/usr/bin/env bash
# The HIL server's added latency, in one go: the bare UDP ping-pong at the
# same rate and datagram size on this machine (xvert_udp_pingpong: an echo,
# no processing), then the whole loop (xvert_rt_sim + xvert_hil_server +
# xvert_fc_emulator) in real time, both for the same duration. Prints both
# round-trip distributions, the server's added latency at p50 and p99 (its
# measured round trip minus the bare one; and the same without the FC's own
# processing time, which the bare echo does not have), and the server's CPU
# use at 200 Hz.
#   scripts/hil_latency_bench.sh [seconds=30]
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SECS=${1:-30}
BUILD="$ROOT/build"
bash "$ROOT/scripts/setup.sh" >&2 || exit 2
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
PORT=47890
COUNT=$((SECS * 200))
"$BUILD/drivers/xvert_udp_pingpong" --server --port "$PORT" >"$OUT/pong.txt" 2>&1 &
PONG=$!
sleep 0.3
"$BUILD/drivers/xvert_udp_pingpong" --client --to "127.0.0.1:$PORT" --rate 200 --size 96 --count "$COUNT" \
  --json "$OUT/ping.json" >"$OUT/ping.txt" 2>"$OUT/ping.err" || { cat "$OUT/ping.err"; exit 1; }
kill -INT "$PONG" 2>/dev/null; wait "$PONG" 2>/dev/null
bash "$ROOT/scripts/hitl_loop.sh" --controller INDI --duration "$SECS" --quiet --out "$OUT/hitl" >"$OUT/hitl.txt" 2>&1 \
  || { tail -20 "$OUT/hitl.txt"; exit 1; }
/usr/bin/python3 - "$OUT" "$SECS" <<'PY'
import json, sys
out, secs = sys.argv[1], sys.argv[2]
p = json.load(open(f"{out}/ping.json"))
h = json.load(open(f"{out}/hitl/hil_server.json"))
# Both measure send (user space) to the kernel receive stamp of the reply.
bare = p["rtt_kernel_us"]
def pct(d, k):
    for key in (k, k + "_us"):
        if key in d: return float(d[key])
    raise KeyError(k)
b50, b99 = pct(bare, "p50"), pct(bare, "p99")
r50, r99 = h["rtt"]["p50_ns"] / 1e3, h["rtt"]["p99_ns"] / 1e3
n50, n99 = h["network"]["p50_ns"] / 1e3, h["network"]["p99_ns"] / 1e3
print(f"FC link round trip at 200 Hz, 96-byte downlinks, {secs} s each, one after the other [us]")
print(f"  {'':<44}{'p50':>9}{'p99':>9}")
print(f"  {'bare UDP ping-pong (echo)':<44}{b50:>9.1f}{b99:>9.1f}")
print(f"  {'HIL server, measured round trip':<44}{r50:>9.1f}{r99:>9.1f}")
print(f"  {'HIL server, round trip minus FC processing':<44}{n50:>9.1f}{n99:>9.1f}")
print(f"  added latency (round trip - bare):          p50 {r50 - b50:.1f} us, p99 {r99 - b99:.1f} us")
print(f"  added latency (network part - bare):        p50 {n50 - b50:.1f} us, p99 {n99 - b99:.1f} us  (target p99 < 50 us)")
cpu = 100.0 * h["cpu_seconds"] / h["wall_seconds"]
print(f"  hil_server CPU: {h['cpu_seconds']:.2f} s over {h['wall_seconds']:.1f} s = {cpu:.2f} % of one core (target < 5 %)")
PY
