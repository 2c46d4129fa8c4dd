#!/usr/bin/env bash
# What DDS Security costs the loop: the real-time HITL loop (scripts/hitl_loop.sh:
# xvert_fc_emulator, xvert_hil_server, xvert_rt_sim SCHED_FIFO at 200 Hz) run
# alternately with security on (the rig's default: authenticated roles,
# access control, the commands encrypted) and off (--no-security), ROUNDS
# times each, in one go, each run in a partition of its own.
#
# Prints, per setting, over the rounds pooled (the median of the rounds'
# p50 and of their p99), the two DDS hops the rig measures itself, the
# frame out (rt_sim -> hil_server, the server's dds_hop_out) and the command
# back (hil_server -> rt_sim, the simulator's command_dds_back), the FC
# link's round trip and the loop delay the plant felt; and each round's
# figures below.
#
#   scripts/security_cost.sh [--rounds N (3)] [--duration S (20)] [--out DIR (out/security_cost)]
#                            [--build DIR (build)]
# Exit status: 1 if a run did not finish.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="$ROOT/build" OUT="$ROOT/out/security_cost" DURATION=20 ROUNDS=3
while [ $# -gt 0 ]; do
  case "$1" in
    --rounds) ROUNDS=$2; shift 2 ;;
    --duration) DURATION=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --build) BUILD=$2; shift 2 ;;
    *) echo "security_cost: unknown option '$1'" >&2; exit 2 ;;
  esac
done
mkdir -p "$OUT"
for i in $(seq 1 "$ROUNDS"); do
  for s in on off; do
    args=()
    [ "$s" = off ] && args=(--no-security)
    # A run that fails (e.g. Fast DDS's shared-memory transport aborting on
    # a lock timeout on an overloaded host, with or without security) is run
    # once more, and the retry is said.
    ok=0
    for attempt in 1 2; do
      echo "[security_cost] round $i, security $s: ${DURATION} s of the HITL loop (attempt $attempt)" >&2
      if bash "$ROOT/scripts/hitl_loop.sh" --build "$BUILD" --controller INDI --duration "$DURATION" \
        --partition "seccost_${s}_${i}_${attempt}_$$" --out "$OUT/${s}_$i" --quiet "${args[@]}" >"$OUT/${s}_$i.txt" 2>&1; then
        ok=1; break
      fi
      echo "[security_cost] round $i with security $s failed:" >&2
      grep -m 3 -E 'what\(\)|Aborted|FAIL|error' "$OUT/${s}_$i.txt" >&2
    done
    [ "$ok" -eq 1 ] || { tail -20 "$OUT/${s}_$i.txt"; echo "security_cost: round $i with security $s failed twice" >&2; exit 1; }
  done
done
/usr/bin/python3 - "$OUT" "$ROUNDS" <<'PY'
import json, statistics, sys
out, rounds = sys.argv[1], int(sys.argv[2])
def figures(d):
    r = json.load(open(f"{d}/rt_sim.json"))
    h = json.load(open(f"{d}/hil_server.json"))
    return {"frame out (rt_sim -> server)": h["dds_hop_out"], "command back (server -> rt_sim)": r["command_dds_back"],
            "FC link round trip": h["rtt"], "loop delay (sampled -> in effect)": r["loop_delay"]}
runs = {s: [figures(f"{out}/{s}_{i}") for i in range(1, rounds + 1)] for s in ("on", "off")}
names = list(runs["on"][0])
med = lambda s, n, k: statistics.median(x[n][k] / 1e3 for x in runs[s])
print(f"DDS Security cost: {rounds} rounds of the HITL loop each way, alternating; medians of the rounds' percentiles [us]")
print(f"  {'':<36}{'on p50':>10}{'off p50':>10}{'on p99':>10}{'off p99':>10}")
for n in names:
    print(f"  {n:<36}{med('on', n, 'p50_ns'):>10.1f}{med('off', n, 'p50_ns'):>10.1f}"
          f"{med('on', n, 'p99_ns'):>10.1f}{med('off', n, 'p99_ns'):>10.1f}")
print("Each round [us] (p50 / p99):")
for i in range(rounds):
    for s in ("on", "off"):
        x = runs[s][i]
        print(f"  round {i + 1} security {s:<3} " + "  ".join(
            f"{n.split(' (')[0]} {x[n]['p50_ns'] / 1e3:.1f}/{x[n]['p99_ns'] / 1e3:.1f} (n {x[n]['count']})" for n in names))
PY
