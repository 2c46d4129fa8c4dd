#!/usr/bin/env bash
# A lab of rigs: three whole HITL loops at once on this host
# (xvert_fc_emulator, xvert_hil_server, xvert_rt_sim each), on one DDS domain
# of the test's own, each rig in its own partition with its own FC-link
# ports and its own name (--rig-name), watched by one
# `xvert_hil_monitor --all --json` and one `--all` terminal page that know
# neither the partitions nor the names. In lockstep: the 2 vCPUs cannot hold
# three real-time loops, and lockstep makes every count exact. Each emulated
# FC takes at least 3 ms per frame, so that a rig runs for seconds, not a
# fraction of one; a reply counts as lost only after 5 s (a lockstep reply on
# this loaded host can take more than the real-time loop's 100 ms). Every
# process runs DDS over UDP only (--no-shm; see below).
#
#   lab_three_rigs.sh BUILD SRC [multicast | discovery_server]
#
# multicast (the default): discovery as the rig's participants do it out of
# the box. discovery_server: every process (the three rigs, both monitors)
# runs in a network namespace of the test's own that has loopback only (no
# multicast route: `ip route get 239.255.0.1` fails there), and discovers
# through a Fast DDS Discovery Server (`fastdds discovery`, fastdds-tools)
# named by ROS_DISCOVERY_SERVER, which makes every participant a client of
# it (the monitors a super client, which learns of every endpoint). The
# monitors and the rigs' servers start 3 s before the Discovery Server:
# until it runs, the monitors must find no rig (nothing is discovered
# without it); the simulators start after it. In both modes the monitors,
# each server and each simulator start 1 s apart (XVERT_LAB_STAGGER_S):
# eight secure participants started within 0.6 s left a pair that never
# authenticated in 8 of 41 runs (Fast DDS 2.9; hil_server/README.md).
# rt_sim's rejoin (--rejoin-after) now mends the pairs it is part of; the
# stagger stays for the others (a monitor and a server).
#
# Asserts, per rig, from the monitor's last JSON line for that rig's
# partition: the rig's name as announced in its discovery data; the
# simulator's steps exactly the rig's own count (4, 5 and 6 s of lockstep:
# 800, 1000, 1200 steps, so that a rig's figures shown under another's name
# fail); one run id per rig, its own; frames sent, replies on time, RTT p99
# (whole run) and loop overruns equal to that rig's own processes' reports;
# no reply lost, no lockstep timeout; in some second of the run the FC
# answering and frames flowing. The terminal page shows one line per rig
# with its name, partition and steps. Skips (77) with the reason when a
# binary is missing, and in the discovery_server mode when fastdds or
# network namespaces are missing.
set -uo pipefail
BUILD=$1
SRC=$2
MODE=${3:-multicast}
for b in controllers/xvert_fc_emulator hil_server/xvert_hil_server rt_sim/xvert_rt_sim hil_server/xvert_hil_monitor; do
  [ -x "$BUILD/$b" ] || { echo "SKIP: $BUILD/$b is not built"; exit 77; }
done
OUT=$(mktemp -d)
TAG="lab$$"
DOMAIN=$((200 + $$ % 30))  # a domain of the test's own: no other rig on it
BASE=$((45100 + 10 * ($$ % 200)))
NAMES=(bench_a bench_b bench_c)
STAGGER_S=${XVERT_LAB_STAGGER_S:-1}
SECONDS_OF=(4 5 6)
PIDS=()
NS=""
RUN=()
cleanup() {
  # `fastdds discovery` runs the server as its child: that goes too.
  for p in "${PIDS[@]}"; do for c in $(pgrep -P "$p"); do kill -INT "$c" 2>/dev/null; done; done
  for p in "${PIDS[@]}"; do kill -INT "$p" 2>/dev/null; done
  for p in "${PIDS[@]}"; do wait "$p" 2>/dev/null; done
  [ -n "$NS" ] && ip netns del "$NS" 2>/dev/null
  if [ "${XVERT_KEEP_OUT:-0}" = 1 ]; then echo "outputs kept in $OUT"; else rm -rf "$OUT"; fi
}
trap cleanup EXIT  # XVERT_KEEP_OUT=1 keeps the outputs (their folder is printed)

# UDP only (--no-shm) in both modes: as between hosts, and no shared-memory
# segment left locked by a process killed earlier on this shared host (Fast
# DDS then aborts with "Interprocess mutex timeout") can stop a rig.
DDS_FLAGS=(--domain "$DOMAIN" --no-shm)
case "$MODE" in
  multicast) ;;
  discovery_server)
    command -v fastdds >/dev/null || { echo "SKIP: fastdds (Debian fastdds-tools) is not installed: no Discovery Server"; exit 77; }
    [ "$(id -u)" -eq 0 ] || { echo "SKIP: a network namespace needs root"; exit 77; }
    NS="xvlab$$"
    ip netns add "$NS" 2>"$OUT/netns.err" || { echo "SKIP: ip netns add failed: $(cat "$OUT/netns.err")"; NS=""; exit 77; }
    ip -n "$NS" link set lo up || exit 1
    if ip -n "$NS" route get 239.255.0.1 >/dev/null 2>&1; then
      echo "FAIL: the namespace has a route to the DDS multicast group"; exit 1
    fi
    RUN=(ip netns exec "$NS")
    # Without DDS Security: with Fast DDS 2.9's Discovery Server the rigs'
    # frames matched, but the encrypted command topic never did (its
    # crypto tokens travel between the clients, 60 s and no match, three
    # rigs of three): hil_server/README.md, "DDS Security".
    DDS_FLAGS+=(--no-security)
    DS_PORT=$((11811 + $$ % 1000))
    export ROS_DISCOVERY_SERVER="127.0.0.1:$DS_PORT"
    ;;
  *) echo "usage: lab_three_rigs.sh BUILD SRC [multicast | discovery_server]"; exit 2 ;;
esac

# The monitors first: they know only the domain. (With shared memory, two
# monitors taking every rig's streams by Fast DDS's data sharing made the
# rigs' reliable lockstep streams lose samples here: hil_server/README.md,
# "A lab of rigs".)
"${RUN[@]}" "$BUILD/hil_server/xvert_hil_monitor" --all --json "${DDS_FLAGS[@]}" >"$OUT/monitor.jsonl" 2>"$OUT/monitor.err" &
MON_PID=$!
PIDS+=($MON_PID)
"${RUN[@]}" "$BUILD/hil_server/xvert_hil_monitor" --all "${DDS_FLAGS[@]}" >"$OUT/page.txt" 2>"$OUT/page.err" &
PAGE_PID=$!
PIDS+=($PAGE_PID)
sleep "$STAGGER_S"

SIM_PIDS=()
SERVER_PIDS=()
for i in 0 1 2; do
  name=${NAMES[$i]} part="${TAG}_${NAMES[$i]}_p$i" sp=$((BASE + 3 * i)) fp=$((BASE + 3 * i + 1))
  "${RUN[@]}" "$BUILD/controllers/xvert_fc_emulator" --bind 127.0.0.1 --port "$fp" --server 127.0.0.1 --controller INDI \
    --gains "$SRC/config/gains/hitl.yaml" --proc-delay-us 3000 --quiet --stats-json "$OUT/fc_$i.json" \
    >"$OUT/fc_$i.txt" 2>&1 &
  PIDS+=($!)
  "${RUN[@]}" "$BUILD/hil_server/xvert_hil_server" --reliable --fc "127.0.0.1:$fp" --bind "127.0.0.1:$sp" \
    --partition "$part" --rig-name "$name" "${DDS_FLAGS[@]}" --policy hold --lost-ms 5000 \
    --report-json "$OUT/server_$i.json" --quiet >"$OUT/server_$i.txt" 2>"$OUT/server_$i.err" &
  SERVER_PIDS+=($!)
  PIDS+=($!)
  sleep "$STAGGER_S"
done
fail=0
if [ "$MODE" = discovery_server ]; then
  # Without the server nothing is discovered: the monitors find no rig.
  sleep 3
  if grep -q "found in partition" "$OUT/monitor.err" "$OUT/page.err"; then
    echo "FAIL: a rig was discovered before the Discovery Server ran:"; cat "$OUT/monitor.err"; fail=1
  fi
  "${RUN[@]}" fastdds discovery -i 0 -l 127.0.0.1 -p "$DS_PORT" >"$OUT/ds.txt" 2>&1 &
  DS_PID=$!
  PIDS+=($DS_PID)
  echo "Discovery Server started at 127.0.0.1:$DS_PORT (ROS_DISCOVERY_SERVER=$ROS_DISCOVERY_SERVER) in namespace $NS"
fi
# Three frame readers per rig before it steps: its server and both monitors.
# Each lingers 4 s after its last step, so that its final LoopStats (reliable)
# reaches the monitors even when a datagram of it must be repeated (the
# writer's heartbeat comes every 3 s).
for i in 0 1 2; do
  name=${NAMES[$i]} part="${TAG}_${NAMES[$i]}_p$i"
  "${RUN[@]}" "$BUILD/rt_sim/xvert_rt_sim" --mode lockstep --controller INDI --gains "$SRC/config/gains/hitl.yaml" \
    --partition "$part" --rig-name "$name" "${DDS_FLAGS[@]}" --duration "${SECONDS_OF[$i]}" --seed $((i + 1)) \
    --no-realtime --cpu -1 --lockstep-timeout-ms 10000 --linger-s 4 --wait-readers 3 --quiet --report-json "$OUT/rt_sim_$i.json" \
    >"$OUT/rt_sim_$i.txt" 2>&1 &
  SIM_PIDS+=($!)
  PIDS+=($!)
  sleep "$STAGGER_S"
done

for i in 0 1 2; do
  wait "${SIM_PIDS[$i]}" || { echo "FAIL: rt_sim $i exit $?"; cat "$OUT/rt_sim_$i.txt"; fail=1; }
done
# A LinkStats sample after each rig's last exchange (once a second), then stop.
sleep 1.5
for p in "${SERVER_PIDS[@]}"; do kill -INT "$p" 2>/dev/null; done
sleep 1.2
kill -INT "$MON_PID" "$PAGE_PID"
wait "$MON_PID" || { echo "FAIL: the --json monitor exit $?"; cat "$OUT/monitor.err"; fail=1; }
wait "$PAGE_PID" || { echo "FAIL: the page monitor exit $?"; cat "$OUT/page.err"; fail=1; }
for p in "${PIDS[@]}"; do for c in $(pgrep -P "$p"); do kill -INT "$c" 2>/dev/null; done; done
for p in "${PIDS[@]}"; do kill -INT "$p" 2>/dev/null; done
for p in "${PIDS[@]}"; do wait "$p" 2>/dev/null; done
PIDS=()
cat "$OUT/monitor.err"

/usr/bin/python3 - "$OUT" "$TAG" "$MODE" "${NAMES[*]}" "${SECONDS_OF[*]}" <<'PY' || fail=1
import json, sys
out, tag, mode, names, secs = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4].split(), [int(s) for s in sys.argv[5].split()]
lines = [json.loads(l) for l in open(f"{out}/monitor.jsonl")]
problems = []
def check(ok, msg):
    if not ok: problems.append(msg)
F = "xvert_sensor_frame"
parts = sorted({l["partition"] for l in lines})
check(parts == sorted(f"{tag}_{n}_p{i}" for i, n in enumerate(names)), f"partitions seen {parts}")
rows, run_ids = [], []
for i, (name, s) in enumerate(zip(names, secs)):
    part = f"{tag}_{name}_p{i}"
    mine = [l for l in lines if l["partition"] == part]
    r = json.load(open(f"{out}/rt_sim_{i}.json"))
    h = json.load(open(f"{out}/server_{i}.json"))
    if not mine:
        problems.append(f"{name}: no monitor line"); continue
    final = mine[-1]
    steps = 200 * s
    check(final["event"] == "final", f"{name}: the last line is not the final one")
    check(all(l["rig"] == name for l in mine), f"{name}: rig names shown {sorted({str(l['rig']) for l in mine})}")
    check(r["dds"]["rig"] == name and r["dds"]["partition"] == part, f"{name}: rt_sim's report says {r['dds']}")
    loop, link = final["loop"], final["link"]
    check(loop is not None and link is not None, f"{name}: no LoopStats or LinkStats")
    if not (loop and link):
        continue
    check(r["steps"] == steps, f"{name}: rt_sim ran {r['steps']} steps, expected {steps}")
    check(loop["steps"] == steps, f"{name}: monitor shows {loop['steps']} steps, expected {steps}")
    check(loop["run_id"] == link["run_id"] == final["run_id"], f"{name}: run ids {loop['run_id']}, {link['run_id']}, {final['run_id']}")
    run_ids.append(loop["run_id"])
    check(loop["command_timeouts"] == 0 and r["lockstep_timeouts"] == 0, f"{name}: lockstep timeouts")
    check(loop["overruns"] == r["overruns"], f"{name}: overruns {loop['overruns']} vs rt_sim {r['overruns']}")
    check(link["frames_sent"] == h["frames_sent"] == r["frames_published"],
          f"{name}: frames sent {link['frames_sent']}, server {h['frames_sent']}, rt_sim published {r['frames_published']}")
    check(link["on_time"] + link["late"] == link["frames_sent"] and link["lost"] == 0 and h["lost"] == 0,
          f"{name}: on time {link['on_time']} late {link['late']} lost {link['lost']} of {link['frames_sent']}")
    check(link["on_time"] == h["on_time"], f"{name}: on time {link['on_time']} vs server {h['on_time']}")
    p99 = h["rtt"]["p99_ns"] / 1e3
    check(abs(link["rtt_total"]["p99_us"] - p99) <= 0.1, f"{name}: RTT p99 {link['rtt_total']['p99_us']} us vs server {p99:.1f}")
    flowing = [l for l in mine if l["event"] == "tick" and l["topics"][F]["rate_hz"] > 0]
    check(any(l["sources"]["fc"]["state"] == "alive" for l in flowing), f"{name}: no second with frames and the FC answering")
    rate = max((l["topics"][F]["rate_hz"] for l in flowing), default=0.0)
    rows.append(f"{name} ({part}): steps {loop['steps']}, frames {link['frames_sent']}, lost {link['lost']}, "
                f"RTT p99 {link['rtt_total']['p99_us']:.1f} us, overruns {loop['overruns']}, peak frame rate {rate:.0f} Hz, "
                f"rt_sim's participant made again {r['dds_rejoins']}x")
check(len(set(run_ids)) == len(run_ids), f"run ids not distinct: {run_ids}")
# The terminal page: its last table has one line per rig, name and steps.
page = open(f"{out}/page.txt").read().split("xvert hil_monitor --all")
last = page[-1].splitlines() if len(page) > 1 else []
for i, (name, s) in enumerate(zip(names, secs)):
    hit = [l.split() for l in last if l.startswith(name + " ")]
    check(len(hit) == 1 and hit[0][1] == f"{tag}_{name}_p{i}" and hit[0][3] == str(200 * s),
          f"page: the line of {name} is {hit}")
check(sum(1 for l in last if l.startswith("bench_")) == 3, f"page: {last}")
print(f"{mode}: {len(lines)} monitor lines")
for r in rows: print("  " + r)
print("  last page:"); print("\n".join("    " + l for l in last if l.strip()))
if problems:
    print("FAIL: " + "; ".join(problems)); sys.exit(1)
print("PASS")
PY
if [ "$fail" -ne 0 ]; then
  for i in 0 1 2; do tail -3 "$OUT/server_$i.err"; done
  exit 1
fi
