#!/usr/bin/env bash
# Measurement you can trust (real-time HITL through the impairment relay):
# 1. a constant 10 ms added to the round trip (5 ms each way) raises the
#    measured RTT p50 by 10 ms, within 0.3 ms;
# 2. with 5 % loss, 1 % duplication and 1 % reordering injected from a seed,
#    every counter of the server equals the number injected, exactly.
set -uo pipefail
BUILD=$1
SRC=$2
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
# A reply is declared lost only after 1 s, so that a stall of this virtual
# machine (100 ms have been seen) cannot pass for an injected loss.
loop() { bash "$SRC/scripts/hitl_loop.sh" --controller INDI --duration 8 --lost-ms 1000 --quiet --out "$OUT/$1" "${@:2}" >"$OUT/$1.txt" 2>&1; }
loop base || { echo "FAIL: baseline run"; tail -20 "$OUT/base.txt"; exit 1; }
loop delay --impair "--down-delay-ms 5 --up-delay-ms 5" || { echo "FAIL: delay run"; tail -20 "$OUT/delay.txt"; exit 1; }
loop mix --impair "--up-loss 0.05 --up-dup 0.01 --up-reorder 0.01 --up-seed 42" \
  || { echo "FAIL: loss run"; tail -20 "$OUT/mix.txt"; exit 1; }
/usr/bin/python3 - "$OUT" <<'PY'
import json, sys
out = sys.argv[1]
base = json.load(open(f"{out}/base/hil_server.json")); delay = json.load(open(f"{out}/delay/hil_server.json"))
shift_ms = (delay["rtt"]["p50_ns"] - base["rtt"]["p50_ns"]) / 1e6
print(f"RTT p50: baseline {base['rtt']['p50_ns'] / 1e3:.1f} us, with 2 x 5 ms {delay['rtt']['p50_ns'] / 1e3:.1f} us: "
      f"shift {shift_ms:.3f} ms")
ok = abs(shift_ms - 10.0) <= 0.3
mix = json.load(open(f"{out}/mix/hil_server.json")); imp = json.load(open(f"{out}/mix/impairment.json"))
up = imp["uplink"]["impairment"]

# What the seed injected, recomputed independently of the relay: FateOf
# (drivers/include/xvert/link/impairment.hpp) is SplitMix64 seeded with
# SplitMix64Mix(seed) ^ index, five 53-bit draws per packet; loss, then
# duplication and reordering (not for lost packets); a held packet is released
# behind the next packet that is not lost; one still held at the end leaves by
# its 100 ms timeout: late, then, not out of order (the server waits 1 s
# before it declares a frame lost).
M = (1 << 64) - 1
def mix64(z):
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M
    return z ^ (z >> 31)
def fate(seed, i, loss, dup, reorder):
    state = mix64(seed) ^ i
    u = []
    for _ in range(5):
        state = (state + 0x9E3779B97F4A7C15) & M
        u.append((mix64(state) >> 11) * 2.0 ** -53)
    lost = u[0] < loss
    return lost, (not lost) and u[1] < dup, (not lost) and u[2] < reorder
n = up["offered"]
order, held, inj = [], None, {"dropped": 0, "duplicated": 0, "reordered": 0}
for i in range(n):
    lost, d, r = fate(42, i, 0.05, 0.01, 0.01)
    if lost:
        inj["dropped"] += 1
        continue
    if d: inj["duplicated"] += 1
    if r and held is None:
        inj["reordered"] += 1
        held = (i, d)
        continue
    order += [i] * (2 if d else 1)
    if held is not None:
        order += [held[0]] * (2 if held[1] else 1)
        held = None
if held is not None:  # no packet after it: it leaves last, by its timeout
    order += [held[0]] * (2 if held[1] else 1)
want = {"lost": inj["dropped"], "duplicate": 0, "out_of_order": 0}
seen, newest = set(), -1
for i in order:
    if i in seen:
        want["duplicate"] += 1
        continue
    seen.add(i)
    if i < newest: want["out_of_order"] += 1
    newest = max(newest, i)
print(f"  uplink: {n} replies offered; injected from seed 42: {inj}")
for k in inj:
    print(f"  relay {k}: {up[k]} (recomputed {inj[k]})")
    ok = ok and up[k] == inj[k]
for k in want:
    print(f"  server {k}: {mix[k]} (expected {want[k]})")
    ok = ok and mix[k] == want[k]
ok = ok and mix["on_time"] + mix["late"] + mix["lost"] + mix["outstanding"] == mix["frames_sent"]
print("PASS" if ok else "FAIL")
sys.exit(0 if ok else 1)
PY
