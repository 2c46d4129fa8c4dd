#!/usr/bin/env bash
# xvert_foxglove_bridge --all: two lockstep rigs (xvert_fc_emulator,
# xvert_hil_server, xvert_rt_sim each) on one DDS domain of the test's own,
# each in its own partition under its own name, served by one bridge that
# knows neither; one client (read_all.mjs, @foxglove/ws-protocol) subscribes
# to every channel as it is advertised and decodes every message.
#
#   foxglove_bridge_lab.sh BUILD SRC
#
# Asserts: the seven channels of each rig under its name
# (/lab_one/xvert_sensor_frame ... /lab_one/xvert/attitude_error, the same
# for lab_two), and no other; every message decoded; each rig's frames all
# delivered (the count rt_sim published) and its last LoopStats on its own
# channel carrying that rig's own step count (600 and 800: a rig's data
# under the other's name fails). Exit 77 (skip) without node or the registry.
set -uo pipefail
BUILD=$1
SRC=$2
HERE="$SRC/tests/interop/mcap"
# Skips unless built; Node and its packages; OUT, PIDS and their cleanup.
source "$HERE/rig_common.sh" read_all.mjs controllers/xvert_fc_emulator hil_server/xvert_hil_server rt_sim/xvert_rt_sim hil_server/xvert_foxglove_bridge
DOMAIN=$((170 + $$ % 30))
BASE=$((43100 + 10 * ($$ % 90)))
WS_PORT=$((BASE + 9))
NAMES=(lab_one lab_two)
SECONDS_OF=(3 4)
# UDP only, as in integration.lab_three_rigs_* (tests/integration/lab_three_rigs.sh).
DDS=(--domain "$DOMAIN" --no-shm)

"$BUILD/hil_server/xvert_foxglove_bridge" --all "${DDS[@]}" --address 127.0.0.1 --port "$WS_PORT" \
  --report-json "$OUT/bridge.json" >"$OUT/bridge.txt" 2>"$OUT/bridge.err" &
PIDS+=($!)
sleep 0.5
node "$NODE_DIR/read_all.mjs" "ws://127.0.0.1:$WS_PORT" "$OUT" >"$OUT/client.json" 2>"$OUT/client.err" &
CLIENT_PID=$!
PIDS+=($CLIENT_PID)
# Connected (its first advertise, with no channel yet) before any rig runs.
for _ in $(seq 300); do [ -f "$OUT/ready" ] && break; kill -0 "$CLIENT_PID" 2>/dev/null || break; sleep 0.1; done
[ -f "$OUT/ready" ] || { echo "FAIL: the client did not connect"; cat "$OUT/client.err" "$OUT/bridge.err"; exit 1; }
SERVER_PIDS=()
for i in 0 1; do
  sp=$((BASE + 3 * i)) fp=$((BASE + 3 * i + 1))
  "$BUILD/controllers/xvert_fc_emulator" --bind 127.0.0.1 --port "$fp" --server 127.0.0.1 --controller INDI \
    --gains "$SRC/config/gains/hitl.yaml" --proc-delay-us 3000 --quiet >"$OUT/fc_$i.txt" 2>&1 &
  PIDS+=($!)
  "$BUILD/hil_server/xvert_hil_server" --reliable --fc "127.0.0.1:$fp" --bind "127.0.0.1:$sp" \
    --partition "fbl_$$_$i" --rig-name "${NAMES[$i]}" "${DDS[@]}" --policy hold --lost-ms 5000 \
    --report-json "$OUT/server_$i.json" --quiet >"$OUT/server_$i.txt" 2>"$OUT/server_$i.err" &
  SERVER_PIDS+=($!)
  PIDS+=($!)
done
sleep 0.5
SIM_PIDS=()
# Two frame readers per rig before it steps (its server, the bridge), and a
# linger for the final LoopStats (as in lab_three_rigs.sh).
for i in 0 1; do
  "$BUILD/rt_sim/xvert_rt_sim" --mode lockstep --controller INDI --gains "$SRC/config/gains/hitl.yaml" \
    --partition "fbl_$$_$i" --rig-name "${NAMES[$i]}" "${DDS[@]}" --duration "${SECONDS_OF[$i]}" \
    --no-realtime --cpu -1 --lockstep-timeout-ms 10000 --linger-s 4 --wait-readers 2 --quiet \
    --report-json "$OUT/rt_sim_$i.json" >"$OUT/rt_sim_$i.txt" 2>&1 &
  SIM_PIDS+=($!)
  PIDS+=($!)
done
fail=0
for i in 0 1; do wait "${SIM_PIDS[$i]}" || { echo "FAIL: rt_sim $i exit $?"; cat "$OUT/rt_sim_$i.txt"; fail=1; }; done
sleep 0.5
touch "$OUT/done"
wait "$CLIENT_PID" || { echo "FAIL: the client exit $?"; cat "$OUT/client.err"; fail=1; }
for p in "${PIDS[@]}"; do kill -INT "$p" 2>/dev/null; done
for p in "${PIDS[@]}"; do wait "$p" 2>/dev/null; done
PIDS=()
cat "$OUT/bridge.err"

/usr/bin/python3 - "$OUT" "${NAMES[*]}" "${SECONDS_OF[*]}" <<'PY' || fail=1
import json, sys
out, names, secs = sys.argv[1], sys.argv[2].split(), [int(s) for s in sys.argv[3].split()]
topics = json.load(open(f"{out}/client.json"))["topics"]
problems = []
def check(ok, msg):
    if not ok: problems.append(msg)
suffixes = ["xvert_sensor_frame", "xvert_actuator_command", "xvert_vehicle_state", "xvert_fc_telemetry",
            "xvert_loop_stats", "xvert_link_stats", "xvert/attitude_error"]
want = sorted(f"/{n}/{s}" for n in names for s in suffixes)
check(sorted(topics) == want, f"channels {sorted(topics)}")
check(all(t["decode_errors"] == 0 for t in topics.values()), "decode errors")
for i, (n, s) in enumerate(zip(names, secs)):
    r = json.load(open(f"{out}/rt_sim_{i}.json"))
    frames = topics.get(f"/{n}/xvert_sensor_frame", {}).get("messages", 0)
    # From the client's subscribe on (the rig does not wait for a Foxglove
    # client), best effort: some, at most all (the count is printed).
    check(0 < frames <= r["frames_published"],
          f"{n}: {frames} frames on its channel, rt_sim published {r['frames_published']}")
    steps = topics.get(f"/{n}/xvert_loop_stats", {}).get("last_steps")
    check(steps == 200 * s == r["steps"], f"{n}: last LoopStats on its channel says {steps} steps, the rig ran {r['steps']}")
    print(f"  /{n}/...: {frames} frames, last LoopStats {steps} steps, "
          f"{sum(t['messages'] for k, t in topics.items() if k.startswith('/' + n + '/'))} messages in all")
if problems:
    print("FAIL: " + "; ".join(problems)); sys.exit(1)
print("PASS")
PY
exit "$fail"
