#!/usr/bin/env bash
# MCAP recordings of a real HITL run, read back with Foxglove's libraries
# (check_mcap.mjs: @mcap/core, @foxglove/omgidl-parser,
# @foxglove/omgidl-serialization from npm, exact versions in
# package-lock.json, installed into the build tree at test time).
#
#   mcap_foxglove.sh BUILD SRC
#
# 1. HITL run at 200 Hz, 30 s of the maneuver in real time: the emulated
#    FC, xvert_hil_server (--latency-log) and xvert_rt_sim in a partition of
#    their own, watched by xvert_hil_monitor with --record (CSV) and
#    --record-mcap (+ the latency log). (Not lockstep: the rig then runs as
#    fast as the host allows, 1.6 to 2.2 kHz here, and the monitor's
#    best-effort readers fall behind the writers' data-sharing pools on a
#    busy 2-core host: samples are lost before they reach any recorder (4203
#    of 6000 frames in one try), and the counts cannot equal the rig's.
#    XVERT_MCAP_TEST_MODE=lockstep tries it anyway.) The MCAP file is read with McapIndexedReader over a file
#    handle; every message of every channel is decoded from the schema text
#    stored in the file and compared, every column, with the monitor's CSV
#    of the same samples; the ground truth with rt_sim's truth CSV; the
#    latency channel with the server's log; the summary's message counts
#    with the processes' JSON reports.
# 2. Real-time run (HITL, 200 Hz), the monitor killed with SIGKILL once it
#    has taken 500 frames (2.5 s): the file has no footer, and a reader that scans records
#    (McapStreamReader) decodes every message up to the last complete chunk,
#    the last one less than 2 s (a chunk is 1 s) before the kill.
#
# Exit 77 (skip) when node or the npm registry is unavailable.
set -uo pipefail
BUILD=$1
SRC=$2
HERE="$SRC/tests/interop/mcap"
# Skips unless built; Node and its packages; OUT, PIDS and their cleanup.
source "$HERE/rig_common.sh" check_mcap.mjs controllers/xvert_fc_emulator hil_server/xvert_hil_server rt_sim/xvert_rt_sim hil_server/xvert_hil_monitor
fail=0
# CPU seconds a process has used so far (utime + stime).
cpu_s() { awk -v hz="$(getconf CLK_TCK)" '{ print ($14 + $15) / hz }' "/proc/$1/stat" 2>/dev/null || echo 0; }

# Starts the FC emulator and the server for a run in $1 (a folder), partition $2, mode $3.
start_link() {
  local dir=$1 part=$2 mode=$3 base=$((45200 + 3 * ($$ % 250) + $4))
  local fc_port=$((base + 1)) extra=()
  [ "$mode" = lockstep ] && extra+=(--reliable)
  "$BUILD/controllers/xvert_fc_emulator" --bind 127.0.0.1 --port "$fc_port" --server 127.0.0.1 --controller INDI \
    --gains "$SRC/config/gains/hitl.yaml" --quiet --stats-json "$dir/fc_emulator.json" >"$dir/fc_emulator.txt" 2>&1 &
  FC_PID=$!
  PIDS+=($FC_PID)
  "$BUILD/hil_server/xvert_hil_server" "${extra[@]}" --fc "127.0.0.1:$fc_port" --bind "127.0.0.1:$base" \
    --partition "$part" --policy hold --lost-ms 100 --latency-log "$dir/latency_log.csv" \
    --report-json "$dir/hil_server.json" --quiet >"$dir/hil_server.txt" 2>"$dir/hil_server.err" &
  SERVER_PID=$!
  PIDS+=($SERVER_PID)
}

# --- 1. a recorded run, read back ------------------------------------------------
MODE=${XVERT_MCAP_TEST_MODE:-hitl}
RUN="$OUT/$MODE"
mkdir -p "$RUN/rec"
PART="it_mcap_$$_$RANDOM"
start_link "$RUN" "$PART" "$MODE" 0
SIM_EXTRA=()
[ "$MODE" = lockstep ] && SIM_EXTRA+=(--lockstep-timeout-ms 1000)
"$BUILD/hil_server/xvert_hil_monitor" --partition "$PART" --json --record "$RUN/rec" \
  --record-mcap "$RUN/run.mcap" --latency-log "$RUN/latency_log.csv" >"$RUN/monitor.jsonl" 2>"$RUN/monitor.err" &
MON_PID=$!
PIDS+=($MON_PID)
sleep 0.5
# Two frame readers: the server and the monitor (the monitor sees frame 0).
T0=$(date +%s.%N)
"$BUILD/rt_sim/xvert_rt_sim" --mode "$MODE" --controller INDI --gains "$SRC/config/gains/hitl.yaml" --partition "$PART" \
  --duration 30 --wait-readers 2 "${SIM_EXTRA[@]}" --quiet --report-json "$RUN/rt_sim.json" \
  --truth-csv "$RUN/truth.csv" >"$RUN/rt_sim.txt" 2>&1
sim_rc=$?
T1=$(date +%s.%N)
[ "$sim_rc" -eq 0 ] || { echo "FAIL: xvert_rt_sim exited $sim_rc"; cat "$RUN/rt_sim.txt"; fail=1; }
sleep 0.5  # the server settles its last frames, its last LinkStats reach the monitor
kill -INT "$SERVER_PID" "$FC_PID"
wait "$SERVER_PID"; srv_rc=$?
wait "$FC_PID"
sleep 0.3  # the monitor drains the last samples and follows the log to its end
MON_CPU=$(cpu_s "$MON_PID")
kill -INT "$MON_PID"
wait "$MON_PID"; mon_rc=$?
PIDS=()
[ "$srv_rc" -eq 0 ] || { echo "FAIL: xvert_hil_server exited $srv_rc"; cat "$RUN/hil_server.err"; fail=1; }
[ "$mon_rc" -eq 0 ] || { echo "FAIL: xvert_hil_monitor exited $mon_rc"; fail=1; }
cat "$RUN/monitor.err"
echo "$MODE run: $(/usr/bin/python3 -c "print(f'{$T1 - $T0:.2f}')") s of wall time for 30 s of maneuver;" \
  "monitor (CSV + MCAP) used $MON_CPU s of CPU"
if [ "$fail" -eq 0 ]; then
  node "$NODE_DIR/check_mcap.mjs" full "$RUN" "$SRC/hil_server/foxglove/xvert_layout.json" || fail=1
fi

# --- 2. real-time run, the recorder killed with SIGKILL --------------------------
RUN="$OUT/killed"
mkdir -p "$RUN"
PART="it_mcap_kill_$$_$RANDOM"
start_link "$RUN" "$PART" hitl 1
"$BUILD/hil_server/xvert_hil_monitor" --partition "$PART" --json --record-mcap "$RUN/killed.mcap" \
  --latency-log "$RUN/latency_log.csv" >"$RUN/monitor.jsonl" 2>"$RUN/monitor.err" &
MON_PID=$!
PIDS+=($MON_PID)
sleep 0.5
"$BUILD/rt_sim/xvert_rt_sim" --mode hitl --controller INDI --gains "$SRC/config/gains/hitl.yaml" --partition "$PART" \
  --duration 6 --wait-readers 2 --quiet --report-json "$RUN/rt_sim.json" >"$RUN/rt_sim.txt" 2>&1 &
SIM_PID=$!
PIDS+=($SIM_PID)
# Killed once it has taken 2.5 s of frames (its --json ticks count them):
# at least two chunks of 1 s are complete by then.
frames_seen() {
  tail -n 1 "$RUN/monitor.jsonl" 2>/dev/null |
    /usr/bin/python3 -c 'import json, sys
try: print(json.loads(sys.stdin.read())["topics"]["xvert_sensor_frame"]["received"])
except Exception: print(0)'
}
for _ in $(seq 150); do [ "$(frames_seen)" -ge 500 ] && break; sleep 0.1; done
MON_CPU=$(cpu_s "$MON_PID")
echo "killing the monitor with SIGKILL after $(frames_seen) frames"
kill -KILL "$MON_PID"
KILL_NS=$(date +%s%N)
wait "$MON_PID" 2>/dev/null
wait "$SIM_PID"
echo "killed recording: $(stat -c %s "$RUN/killed.mcap") bytes; the monitor (MCAP only) had used $MON_CPU s of CPU"
node "$NODE_DIR/check_mcap.mjs" crash "$RUN/killed.mcap" "$KILL_NS" || fail=1

if [ "$fail" -ne 0 ]; then
  XVERT_KEEP_OUT=1
  exit 1
fi
echo "PASS"
exit 0
