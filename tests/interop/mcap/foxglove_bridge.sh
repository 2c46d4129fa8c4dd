#!/usr/bin/env bash
# xvert_foxglove_bridge during a real-time HITL run (200 Hz, 10 s): the
# emulated FC, xvert_hil_server and xvert_rt_sim in a partition of their
# own, the bridge serving it, and two clients: check_bridge.mjs, with
# @foxglove/ws-protocol's FoxgloveClient, that must receive >= 99 % of the
# frames and decode them, the link stats and the attitude error, and
# slow_client.py, that subscribes to everything and stops reading (a tiny
# receive buffer: its TCP window closes within a second or two).
#
#   foxglove_bridge.sh BUILD SRC
#
# Then the bridge's report: the slow client lost frames (counted) while
# its queue stayed within the bound, the first lost none, and the rig
# itself was not slowed: rt_sim missed no deadline it would not have
# missed anyway (its overruns are printed) and the server exchanged every
# frame it took with the FC. Exit 77 (skip) without node or the registry.
set -uo pipefail
BUILD=$1
SRC=$2
HERE="$SRC/tests/interop/mcap"
# Skips unless built; Node and its packages; OUT, PIDS and their cleanup.
source "$HERE/rig_common.sh" check_bridge.mjs controllers/xvert_fc_emulator hil_server/xvert_hil_server rt_sim/xvert_rt_sim hil_server/xvert_foxglove_bridge
fail=0
PART="it_bridge_$$_$RANDOM"
BASE=$((44100 + 4 * ($$ % 250)))
SERVER_PORT=$BASE FC_PORT=$((BASE + 1)) WS_PORT=$((BASE + 2))

"$BUILD/controllers/xvert_fc_emulator" --bind 127.0.0.1 --port "$FC_PORT" --server 127.0.0.1 --controller INDI \
  --gains "$SRC/config/gains/hitl.yaml" --quiet --stats-json "$OUT/fc_emulator.json" >"$OUT/fc_emulator.txt" 2>&1 &
FC_PID=$!
PIDS+=($FC_PID)
"$BUILD/hil_server/xvert_hil_server" --fc "127.0.0.1:$FC_PORT" --bind "127.0.0.1:$SERVER_PORT" --partition "$PART" \
  --policy hold --lost-ms 100 --report-json "$OUT/hil_server.json" --quiet >"$OUT/hil_server.txt" 2>"$OUT/hil_server.err" &
SERVER_PID=$!
PIDS+=($SERVER_PID)
# A small queue and socket buffer per client, so that the slow client fills them within the run.
"$BUILD/hil_server/xvert_foxglove_bridge" --partition "$PART" --address 127.0.0.1 --port "$WS_PORT" \
  --client-queue-kb 64 --sndbuf-kb 32 --report-json "$OUT/bridge.json" >"$OUT/bridge.txt" 2>"$OUT/bridge.err" &
BRIDGE_PID=$!
PIDS+=($BRIDGE_PID)
sleep 0.5
node "$NODE_DIR/check_bridge.mjs" "ws://127.0.0.1:$WS_PORT" "$OUT" >"$OUT/clients.txt" 2>&1 &
NODE_PID=$!
for _ in $(seq 100); do [ -f "$OUT/ready" ] && break; kill -0 "$NODE_PID" 2>/dev/null || break; sleep 0.1; done
[ -f "$OUT/ready" ] || { echo "FAIL: the first client did not get ready"; cat "$OUT/clients.txt" "$OUT/bridge.err"; exit 1; }
/usr/bin/python3 "$HERE/slow_client.py" "ws://127.0.0.1:$WS_PORT" "$OUT" >"$OUT/slow_client.txt" 2>&1 &
SLOW_PID=$!
PIDS+=($SLOW_PID)
for _ in $(seq 100); do [ -f "$OUT/slow_ready" ] && break; kill -0 "$SLOW_PID" 2>/dev/null || break; sleep 0.1; done
[ -f "$OUT/slow_ready" ] || { echo "FAIL: the slow client did not get ready"; cat "$OUT/slow_client.txt"; exit 1; }

# Two frame readers: the server and the bridge.
"$BUILD/rt_sim/xvert_rt_sim" --mode hitl --controller INDI --gains "$SRC/config/gains/hitl.yaml" --partition "$PART" \
  --duration 10 --wait-readers 2 --quiet --report-json "$OUT/rt_sim.json" >"$OUT/rt_sim.txt" 2>&1
sim_rc=$?
[ "$sim_rc" -eq 0 ] || { echo "FAIL: xvert_rt_sim exited $sim_rc"; fail=1; }
sleep 0.5
touch "$OUT/done"
wait "$NODE_PID"
node_rc=$?
wait "$SLOW_PID" || { echo "FAIL: the slow client failed"; cat "$OUT/slow_client.txt"; fail=1; }
cat "$OUT/clients.txt"
[ "$node_rc" -eq 0 ] || fail=1
kill -INT "$BRIDGE_PID" "$SERVER_PID" "$FC_PID"
wait "$BRIDGE_PID"; bridge_rc=$?
wait "$SERVER_PID" "$FC_PID"
PIDS=()
[ "$bridge_rc" -eq 0 ] || { echo "FAIL: the bridge exited $bridge_rc"; cat "$OUT/bridge.err"; fail=1; }
cat "$OUT/bridge.err"

/usr/bin/python3 - "$OUT" <<'PY' || fail=1
import json, sys
out = sys.argv[1]
b = json.load(open(f"{out}/bridge.json"))
r = json.load(open(f"{out}/rt_sim.json"))
h = json.load(open(f"{out}/hil_server.json"))
ok = True
def check(c, m):
    global ok
    if not c:
        print(f"FAIL: {m}")
        ok = False
cl = b["clients"]
check(len(cl) == 2, f"two clients in the bridge's report ({len(cl)})")
if len(cl) == 2:
    fast, slow = cl
    check(fast["messages_dropped"] == 0, f"the first client lost {fast['messages_dropped']} messages")
    check(slow["messages_dropped"] > 0, "the slow client lost messages (counted)")
    check(slow["max_queued_bytes"] <= 64 * 1024, f"the slow client's queue stayed within 64 KiB ({slow['max_queued_bytes']})")
    check(fast["unsubscribes"] == 1, "the first client's unsubscribe was taken")
    print(f"bridge: first client sent {fast['messages_sent']}, dropped {fast['messages_dropped']}, max queued "
          f"{fast['max_queued_bytes']} B; slow client sent {slow['messages_sent']}, dropped {slow['messages_dropped']}, "
          f"max queued {slow['max_queued_bytes']} B")
check(b["taken"]["xvert_sensor_frame"] >= 0.99 * r["frames_published"],
      f"the bridge took {b['taken']['xvert_sensor_frame']} of {r['frames_published']} frames")
# The rig went on as usual: every frame the server took was exchanged with the FC.
check(h["frames_sent"] == h["frames_taken"], f"hil_server sent {h['frames_sent']} of {h['frames_taken']} frames taken")
check(h["lost"] == 0, f"hil_server lost {h['lost']} exchanges")
print(f"rig: rt_sim published {r['frames_published']} frames (overruns {r.get('overruns', '?')}, missed deadlines "
      f"{r.get('missed_deadlines', '?')}); hil_server took {h['frames_taken']}, lost {h['lost']}; bridge CPU "
      f"{100.0 * b['cpu_seconds'] / max(b['wall_seconds'], 1e-9):.1f} % of one core over {b['wall_seconds']:.1f} s")
sys.exit(0 if ok else 1)
PY
if [ "$fail" -ne 0 ]; then
  XVERT_KEEP_OUT=1
  exit 1
fi
echo "PASS"
exit 0
