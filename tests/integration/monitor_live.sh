#!/usr/bin/env bash
# xvert_hil_monitor against a running rig: the whole HITL loop on loopback
# (xvert_fc_emulator, xvert_hil_server, xvert_rt_sim in HITL real time,
# 25 s at 200 Hz) in a partition of its own, watched by the monitor in
# --json and --record mode, which knows only the partition. Mid-run the
# emulated FC is frozen (SIGSTOP) for 3 s, then thawed (SIGCONT).
#
# Asserts:
#   - rates: over the steady seconds, the median frame rate is 200 Hz within
#     3 %, every steady second within 25 % (the monitor's own receipt counts
#     on a shared 2-vCPU host: a delivery stall moves samples between
#     seconds), the command rate the frame rate within 5 % in median;
#   - counts: the monitor received at least 98 % of the frames rt_sim
#     published and of the commands hil_server published, and its last
#     LinkStats equal the server's final report (frames sent, on time, late,
#     lost, duplicate), or trail it by at most one second of frames when the
#     final sample was not delivered before the server left;
#   - the FC: reported NOT ANSWERING within 2 s of the SIGSTOP, answering
#     again within 2 s of the SIGCONT, and answering in every steady second;
#   - who is connected: xvert_rt_sim and xvert_hil_server discovered with the
#     topics they write;
#   - record mode: one CSV row per sample received, headers with every field,
#     the ground truth rows equal to rt_sim's own truth CSV.
set -uo pipefail
BUILD=$1
SRC=$2
for b in controllers/xvert_fc_emulator hil_server/xvert_hil_server rt_sim/xvert_rt_sim hil_server/xvert_hil_monitor; do
  [ -x "$BUILD/$b" ] || { echo "SKIP: $BUILD/$b is not built"; exit 77; }
done
OUT=$(mktemp -d)
PART="it_monitor_$$"
BASE=$((46300 + 3 * ($$ % 300)))
SERVER_PORT=$BASE FC_PORT=$((BASE + 1))
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill -CONT "$p" 2>/dev/null; kill -INT "$p" 2>/dev/null; done
  for p in "${PIDS[@]}"; do wait "$p" 2>/dev/null; done
  if [ "${XVERT_KEEP_OUT:-0}" = 1 ]; then echo "outputs kept in $OUT"; else rm -rf "$OUT"; fi
}
trap cleanup EXIT  # XVERT_KEEP_OUT=1 keeps the outputs (their folder is printed)
now() { /usr/bin/python3 -c 'import time; print(f"{time.monotonic():.3f}")'; }
# Waits (up to $2 s) for a monitor line, after the first $3, whose FC state
# is $1; prints the seconds it took.
wait_fc_state() {
  local want=$1 limit=$2 skip=$3 t0 t
  t0=$(now)
  while :; do
    if tail -n +"$((skip + 1))" "$OUT/monitor.jsonl" 2>/dev/null | grep -q "\"fc\": {\"state\": \"$want\""; then
      t=$(now); /usr/bin/python3 -c "print(f'{$t - $t0:.3f}')"; return 0
    fi
    t=$(now)
    if /usr/bin/python3 -c "import sys; sys.exit(0 if $t - $t0 > $limit else 1)"; then echo "timeout"; return 1; fi
    sleep 0.05
  done
}

mkdir -p "$OUT/rec"
"$BUILD/controllers/xvert_fc_emulator" --bind 127.0.0.1 --port "$FC_PORT" --server 127.0.0.1 --controller INDI \
  --gains "$SRC/config/gains/hitl.yaml" --quiet --stats-json "$OUT/fc_emulator.json" >"$OUT/fc_emulator.txt" 2>&1 &
FC_PID=$!
PIDS+=($FC_PID)
"$BUILD/hil_server/xvert_hil_server" --fc "127.0.0.1:$FC_PORT" --bind "127.0.0.1:$SERVER_PORT" --partition "$PART" \
  --policy hold --lost-ms 100 --report-json "$OUT/hil_server.json" --quiet >"$OUT/hil_server.txt" 2>"$OUT/hil_server.err" &
SERVER_PID=$!
PIDS+=($SERVER_PID)
"$BUILD/hil_server/xvert_hil_monitor" --partition "$PART" --json --record "$OUT/rec" \
  >"$OUT/monitor.jsonl" 2>"$OUT/monitor.err" &
MON_PID=$!
PIDS+=($MON_PID)
sleep 0.5
# Two frame readers: the server and the monitor, so the monitor sees frame 0.
"$BUILD/rt_sim/xvert_rt_sim" --mode hitl --controller INDI --gains "$SRC/config/gains/hitl.yaml" --partition "$PART" \
  --duration 25 --wait-readers 2 --quiet --report-json "$OUT/rt_sim.json" --truth-csv "$OUT/truth.csv" \
  >"$OUT/rt_sim.txt" 2>&1 &
SIM_PID=$!
PIDS+=($SIM_PID)

fail=0
sleep 8
T_STOP=$(now)
n_lines=$(wc -l <"$OUT/monitor.jsonl")
kill -STOP "$FC_PID"
stop_delay=$(wait_fc_state silent 2.0 "$n_lines") || { echo "FAIL: the monitor did not report the FC not answering within 2 s of SIGSTOP"; fail=1; }
sleep 3
T_CONT=$(now)
n_lines=$(wc -l <"$OUT/monitor.jsonl")
kill -CONT "$FC_PID"
cont_delay=$(wait_fc_state alive 2.0 "$n_lines") || { echo "FAIL: the monitor did not report the FC answering within 2 s of SIGCONT"; fail=1; }
wait "$SIM_PID"
sim_rc=$?
sleep 0.5  # the server settles every frame, answered or lost
kill -INT "$SERVER_PID" "$FC_PID"
wait "$SERVER_PID"; wait "$FC_PID"
sleep 1.2  # at least one more monitor line after the server's final LinkStats
kill -INT "$MON_PID"
wait "$MON_PID"
mon_rc=$?
PIDS=()
[ "$sim_rc" -eq 0 ] || { echo "FAIL: xvert_rt_sim exit $sim_rc"; cat "$OUT/rt_sim.txt"; fail=1; }
[ "$mon_rc" -eq 0 ] || { echo "FAIL: xvert_hil_monitor exit $mon_rc"; cat "$OUT/monitor.err"; fail=1; }
[ -s "$OUT/hil_server.json" ] || { echo "FAIL: no hil_server report"; cat "$OUT/hil_server.err"; fail=1; }

/usr/bin/python3 - "$OUT" "$T_STOP" "$T_CONT" "${stop_delay:-timeout}" "${cont_delay:-timeout}" <<'PY' || fail=1
import csv, json, statistics, sys
out, t_stop, t_cont, stop_delay, cont_delay = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4], sys.argv[5]
lines = [json.loads(l) for l in open(f"{out}/monitor.jsonl")]
r = json.load(open(f"{out}/rt_sim.json")); h = json.load(open(f"{out}/hil_server.json"))
problems = []
def check(ok, msg):
    if not ok: problems.append(msg)
F, C, S, T = "xvert_sensor_frame", "xvert_actuator_command", "xvert_vehicle_state", "xvert_fc_telemetry"
ticks = [l for l in lines if l["event"] == "tick"]
final = lines[-1]
check(final["event"] == "final", "the last line is not the final report")
# Steady seconds: a full window, frames flowing at both ends, the FC
# answering, and away from the freeze (its onset and the backlog after it).
silent = [l for l in lines if l["sources"]["fc"]["state"] == "silent"]
check(len(silent) > 0, "no line shows the FC silent")
first_silent_t = silent[0]["t_s"] if silent else 1e9
last_silent_t = silent[-1]["t_s"] if silent else -1e9
steady = [l for l in ticks if l["window_s"] > 0.9 and l["topics"][F]["in_window"] > 0
          and l["topics"][F]["received"] > 400 and l["run_id"] is not None
          and not (first_silent_t - 1.5 <= l["t_s"] <= last_silent_t + 2.5)]
# Leave out the last second of frames (rt_sim ends mid-window).
last_frame_t = max(l["t_s"] for l in ticks if l["topics"][F]["in_window"] > 0)
steady = [l for l in steady if l["t_s"] < last_frame_t - 0.5]
check(len(steady) >= 8, f"only {len(steady)} steady seconds of about 14")
fr = [l["topics"][F]["rate_hz"] for l in steady]
cr = [l["topics"][C]["rate_hz"] for l in steady]
if fr:
    med = statistics.median(fr)
    check(abs(med - 200.0) <= 6.0, f"median frame rate {med:.1f} Hz, expected 200 +- 6")
    check(all(150.0 <= x <= 250.0 for x in fr), f"a steady second's frame rate is off by more than 25 %: {fr}")
    ratio = statistics.median(c / f for c, f in zip(cr, fr) if f > 0)
    check(0.95 <= ratio <= 1.05, f"median command/frame rate ratio {ratio:.3f}")
    check(all(l["sources"]["fc"]["state"] == "alive" for l in steady), "FC not answering in a steady second")
    check(all(l["sources"]["simulator"]["state"] == "alive" for l in steady), "simulator silent in a steady second")
# Counts against the processes' own reports.
got_frames = final["topics"][F]["received"]
check(got_frames >= 0.98 * r["frames_published"], f"monitor got {got_frames} of {r['frames_published']} frames")
check(got_frames <= r["frames_published"], f"monitor got {got_frames} frames, more than published")
got_cmds = final["topics"][C]["received"]
check(got_cmds >= 0.98 * h["commands_published"] and got_cmds <= h["commands_published"],
      f"monitor got {got_cmds} commands, server published {h['commands_published']}")
check(final["commands_by_source"]["total"]["fc"] == got_cmds, "commands not all from the FC (policy hold)")
link = final["link"]
check(link is not None, "no LinkStats")
if link:
    exact = all(link[k] == h[k] for k in ("frames_sent", "on_time", "late", "lost", "duplicate"))
    trail = 0 <= h["frames_sent"] - link["frames_sent"] <= 210
    check(exact or trail, f"monitor's LinkStats {link} disagree with the server's report {h}")
    check(link["lost"] >= 400, f"only {link['lost']} lost: the 3 s freeze should lose ~600")
    check(0 < link["rtt_total"]["p50_us"] < 5000, f"RTT p50 {link['rtt_total']['p50_us']} us")
    check(link["rtt_total"]["count"] > 1000, "RTT percentiles over too few exchanges")
loop = final["loop"]
check(loop is not None and loop["steps"] > 3000 and loop["wakeup_total"]["count"] > 3000, f"LoopStats {loop}")
# Who is connected, in the middle of the run (at the end they have left).
mid = steady[len(steady) // 2]["participants"] if steady else []
names = {p["name"]: p for p in mid}
for n, w, rd in (("xvert_rt_sim", F, C), ("xvert_hil_server", "xvert_link_stats", F)):
    check(n in names and w in names[n]["writes"] and rd in names[n]["reads"],
          f"{n} not listed as writing {w} and reading {rd}: {mid}")
# Record mode.
def rows(name):
    with open(f"{out}/rec/{name}.csv") as f:
        return list(csv.DictReader(f))
fr_rows = rows(F)
check(len(fr_rows) == got_frames, f"{len(fr_rows)} frame rows for {got_frames} frames")
check(all(k in fr_rows[0] for k in ("rx_mono_ns", "run_id", "seq", "acc_mps2_2", "q_ref_3")), "frame CSV header")
check(len(rows(C)) == got_cmds, "command rows")
check(len(rows("xvert_link_stats")) == final["topics"]["xvert_link_stats"]["received"], "link stats rows")
truth = {row["seq"]: row for row in csv.DictReader(open(f"{out}/truth.csv"))}
st = rows(S)
check(len(st) == final["topics"][S]["received"] and len(st) > 3000, f"{len(st)} state rows")
bad = [s["seq"] for s in st if s["seq"] not in truth or
       any(float(s[a]) != float(truth[s["seq"]][b]) for a, b in (("p_ned_m_2", "pd_m"), ("q_0", "q0"), ("q_2", "q2")))]
check(not bad, f"{len(bad)} recorded states differ from rt_sim's truth CSV (e.g. seq {bad[:3]})")
# The attitude error: the largest the monitor reported equals the largest
# angle between the recorded states' q and their frames' q_ref.
import math
q_ref = {row["seq"]: [float(row[f"q_ref_{i}"]) for i in range(4)] for row in fr_rows}
def angle_deg(a, b):
    d = abs(sum(x * y for x, y in zip(a, b))) / math.sqrt(sum(x * x for x in a) * sum(y * y for y in b))
    return math.degrees(2.0 * math.acos(min(1.0, d)))
offline = [angle_deg([float(s[f"q_{i}"]) for i in range(4)], q_ref[s["seq"]]) for s in st if s["seq"] in q_ref]
att = [l["attitude_error"]["truth"]["max_deg"] for l in lines if l["attitude_error"]["truth"]]
check(len(offline) > 3000 and att and abs(max(att) - max(offline)) < 0.01,
      f"largest attitude error: monitor {max(att) if att else None}, from the recorded samples {max(offline) if offline else None}")
silent_for = silent[0]["sources"]["fc"]["silent_for_s"] if silent else float("nan")
print(f"monitor: {len(lines)} lines, steady seconds {len(steady)}, frame rate median {statistics.median(fr) if fr else 0:.1f} Hz "
      f"(min {min(fr) if fr else 0:.1f}, max {max(fr) if fr else 0:.1f}), command rate median {statistics.median(cr) if cr else 0:.1f} Hz; "
      f"frames {got_frames}/{r['frames_published']}, commands {got_cmds}/{h['commands_published']}; "
      f"LinkStats frames {link and link['frames_sent']} vs report {h['frames_sent']}, lost {link and link['lost']} vs {h['lost']}; "
      f"FC not answering shown {stop_delay} s after SIGSTOP (first silent line: silent for {silent_for:.3f} s), "
      f"answering {cont_delay} s after SIGCONT; largest attitude error {max(att) if att else 0:.2f} deg")
if problems:
    print("FAIL: " + "; ".join(problems)); sys.exit(1)
print("PASS")
PY
if [ "$fail" -ne 0 ]; then
  echo "--- monitor (last 3 lines)"; tail -n 3 "$OUT/monitor.jsonl" | cut -c1-2000
  echo "--- hil_server"; tail -5 "$OUT/hil_server.err"; cat "$OUT/monitor.err"
fi
exit "$fail"
