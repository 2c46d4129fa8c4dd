#!/usr/bin/env bash
# A soak run of the whole HITL loop on loopback, then a verdict.
#
#   scripts/soak.sh --duration S [--summary-every S] [--controller BNC|NDI|INDI] [--out DIR]
#                   [--log-max-mb M] [--log-keep K] [--rss-every S] [--warmup S] [--rss-bound-kib K]
#                   [--domain D]  (the DDS domain of every process; default: the rig's, config/rig.yaml)
#                   [--server-fifo P] [--fc-fifo P] [--dds-priority P]  (SCHED_FIFO priorities of the
#                                 server's link threads, the emulated FC's loop, and the DDS threads of
#                                 rt_sim and the server, as on a rig; default 0: SCHED_OTHER, the rig's for DDS)
#   BUILD=/path/to/build scripts/soak.sh ...      (default: $ROOT/build)
#
# Runs, as scripts/hitl_loop.sh does (ports and DDS partition of this run's
# own), xvert_fc_emulator, xvert_hil_server and xvert_rt_sim --soak (the
# benchmark maneuver flown back to back, tracking metrics per repetition),
# plus xvert_hil_monitor --json when it is built. Every process writes a
# summary every --summary-every seconds (stderr and DIR/*.summary.jsonl);
# the latency log and the ground truth rotate by size (--log-max-mb, keeping
# --log-keep files each), so disk use is bounded too. The resident memory
# (VmRSS) of each process is sampled every --rss-every seconds into
# DIR/rss.csv.
#
# At the end it checks, and prints as a table:
#   - no crash: every process exits 0, rt_sim ran every step;
#   - every frame accounted for, exactly: rt_sim published = hil_server
#     took + missed on the DDS hop; hil_server took = sent to the FC;
#     sent = answered (on time + late) + lost, none outstanding; the FC got
#     every frame sent and the server classified every reply it sent;
#     commands published by the server = commands taken by rt_sim;
#   - the monitor's final totals equal the server's and rt_sim's;
#   - resident memory flat: max RSS after the warm-up minus RSS at the end
#     of the warm-up < --rss-bound-kib (1024: the issue's 1 MiB) per process;
#   - summaries present at the configured interval, from all three.
# Exit status 0 when every check passes, 1 otherwise, 2 on a bad option.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${BUILD:-$ROOT/build}"
DURATION="" SUMMARY=60 CONTROLLER=INDI OUT="$ROOT/out/soak" LOG_MAX_MB=64 LOG_KEEP=8 RSS_EVERY=2 WARMUP=60
RSS_BOUND_KIB=1024 LOST_MS=100 GAINS="$ROOT/config/gains/hitl.yaml" DOMAIN_OPT=()
SERVER_FIFO=0 FC_FIFO=0 DDS_PRIO=()
while [ $# -gt 0 ]; do
  case "$1" in
    --duration) DURATION=$2; shift 2 ;;
    --summary-every) SUMMARY=$2; shift 2 ;;
    --controller) CONTROLLER=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --log-max-mb) LOG_MAX_MB=$2; shift 2 ;;
    --log-keep) LOG_KEEP=$2; shift 2 ;;
    --rss-every) RSS_EVERY=$2; shift 2 ;;
    --warmup) WARMUP=$2; shift 2 ;;
    --rss-bound-kib) RSS_BOUND_KIB=$2; shift 2 ;;
    --domain) DOMAIN_OPT=(--domain "$2"); shift 2 ;;
    --server-fifo) SERVER_FIFO=$2; shift 2 ;;
    --fc-fifo) FC_FIFO=$2; shift 2 ;;
    --dds-priority) DDS_PRIO=(--dds-priority "$2"); shift 2 ;;
    *) echo "soak: unknown option '$1'" >&2; exit 2 ;;
  esac
done
[ -n "$DURATION" ] || { echo "soak: --duration S is required" >&2; exit 2; }
for b in rt_sim/xvert_rt_sim hil_server/xvert_hil_server controllers/xvert_fc_emulator; do
  [ -x "$BUILD/$b" ] || { echo "soak: $BUILD/$b is not built" >&2; exit 2; }
done
MONITOR_BIN="$BUILD/hil_server/xvert_hil_monitor"
mkdir -p "$OUT"
# Nothing from an earlier run may pass for this one's.
rm -f "$OUT"/*.json "$OUT"/*.jsonl "$OUT"/*.txt "$OUT"/*.err "$OUT"/rss.csv "$OUT"/run_info.json \
  "$OUT"/latency_log.csv* "$OUT"/truth.csv*
PART="soak_$$_$RANDOM$RANDOM"  # the PID alone is not unique across PID namespaces
BASE=$((47800 + 3 * ($$ % 500)))
SERVER_PORT=$BASE FC_PORT=$((BASE + 1))
declare -A PID=()
cleanup() {
  for p in "${PID[@]}"; do kill -INT "$p" 2>/dev/null; done
  for p in "${PID[@]}"; do wait "$p" 2>/dev/null; done
}
trap cleanup EXIT
trap 'echo "soak: interrupted" >&2; exit 1' INT TERM

# What the run was: for the verdict and the report's metadata line.
/usr/bin/python3 - "$OUT/run_info.json" "$ROOT" "$DURATION" "$SUMMARY" "$CONTROLLER" "$PART" <<'PY'
import json, subprocess, sys, time
path, root, duration, summary, controller, part = sys.argv[1:7]
def git(*a):
    try:
        return subprocess.run(["git", "-C", root, *a], capture_output=True, text=True, timeout=10).stdout.strip()
    except Exception:
        return ""
rev = git("describe", "--always", "--dirty", "--abbrev=12") or "unknown"
json.dump({"kind": "soak", "git_revision": rev, "duration_s": float(duration), "summary_every_s": float(summary),
           "controller": controller, "partition": part, "started_unix_s": time.time()}, open(path, "w"), indent=1)
PY

echo "[soak] ${DURATION} s of the HITL loop ($CONTROLLER, HITL gains), summaries every ${SUMMARY} s, out $OUT" >&2
"$BUILD/controllers/xvert_fc_emulator" --bind 127.0.0.1 --port "$FC_PORT" --server 127.0.0.1 \
  --controller "$CONTROLLER" --gains "$GAINS" --fifo "$FC_FIFO" --quiet --stats-json "$OUT/fc_emulator.json" \
  --summary-every-s "$SUMMARY" --summary-jsonl "$OUT/fc_emulator.summary.jsonl" \
  >"$OUT/fc_emulator.txt" 2>"$OUT/fc_emulator.err" &
PID[fc_emulator]=$!
"$BUILD/hil_server/xvert_hil_server" --fc "127.0.0.1:$FC_PORT" --bind "127.0.0.1:$SERVER_PORT" --partition "$PART" "${DOMAIN_OPT[@]}" \
  --lost-ms "$LOST_MS" --fifo "$SERVER_FIFO" "${DDS_PRIO[@]}" --latency-log "$OUT/latency_log.csv" --latency-log-max-mb "$LOG_MAX_MB" \
  --latency-log-keep "$LOG_KEEP" --report-json "$OUT/hil_server.json" --quiet \
  --summary-every-s "$SUMMARY" --summary-jsonl "$OUT/hil_server.summary.jsonl" \
  >"$OUT/hil_server.txt" 2>"$OUT/hil_server.err" &
PID[hil_server]=$!
READERS=1  # of the frames: the server, and the monitor when it runs (else the first could be the monitor alone)
if [ -x "$MONITOR_BIN" ]; then
  "$MONITOR_BIN" --partition "$PART" "${DOMAIN_OPT[@]}" --json >"$OUT/monitor.jsonl" 2>"$OUT/monitor.err" &
  PID[monitor]=$!
  READERS=2
else
  echo "[soak] $MONITOR_BIN is not built: its totals are not checked" >&2
fi
sleep 0.5
"$BUILD/rt_sim/xvert_rt_sim" --mode hitl --soak --duration "$DURATION" --controller "$CONTROLLER" --gains "$GAINS" \
  --partition "$PART" "${DOMAIN_OPT[@]}" "${DDS_PRIO[@]}" --wait-readers "$READERS" --quiet --report-json "$OUT/rt_sim.json" \
  --truth-csv "$OUT/truth.csv" --truth-max-mb "$LOG_MAX_MB" --truth-keep "$LOG_KEEP" \
  --summary-every-s "$SUMMARY" --summary-jsonl "$OUT/rt_sim.summary.jsonl" \
  >"$OUT/rt_sim.txt" 2>"$OUT/rt_sim.err" &
SIM=$!
PID[rt_sim]=$SIM

# Resident memory of every process, every RSS_EVERY seconds; the summaries
# go to the terminal as they come.
T0=$(date +%s.%N)
echo "t_s,process,pid,rss_kib,anon_kib,file_kib,shmem_kib" >"$OUT/rss.csv"
tail --pid=$$ -q -n +1 -F "$OUT/rt_sim.err" "$OUT/hil_server.err" "$OUT/fc_emulator.err" 2>/dev/null \
  | grep --line-buffered -E 'summary|repetition' >&2 &
TAIL=$!
while kill -0 "$SIM" 2>/dev/null; do
  now=$(date +%s.%N)
  for name in "${!PID[@]}"; do
    awk -v t="$now" -v t0="$T0" -v name="$name" -v pid="${PID[$name]}" '
      /^VmRSS:/ {v = $2} /^RssAnon:/ {a = $2} /^RssFile:/ {f = $2} /^RssShmem:/ {s = $2}
      END {if (v != "") printf "%.2f,%s,%s,%s,%s,%s,%s\n", t - t0, name, pid, v, a, f, s}' \
      "/proc/${PID[$name]}/status" 2>/dev/null >>"$OUT/rss.csv"
  done
  sleep "$RSS_EVERY"
done
wait "$SIM"
declare -A RC=()
RC[rt_sim]=$?
unset 'PID[rt_sim]'
# Let the server settle every frame (answered or lost), then stop the rest,
# the monitor last, so that it sees everyone's final statistics.
sleep "$(/usr/bin/python3 -c "print($LOST_MS / 1000.0 + 0.3)")"
for name in hil_server fc_emulator; do kill -INT "${PID[$name]}" 2>/dev/null; done
for name in hil_server fc_emulator; do wait "${PID[$name]}"; RC[$name]=$?; unset "PID[$name]"; done
if [ -n "${PID[monitor]:-}" ]; then
  sleep 1.5
  kill -INT "${PID[monitor]}" 2>/dev/null
  wait "${PID[monitor]}"; RC[monitor]=$?; unset 'PID[monitor]'
fi
sleep 0.3
kill "$TAIL" 2>/dev/null; wait "$TAIL" 2>/dev/null
trap - EXIT

cat "$OUT/rt_sim.txt" "$OUT/hil_server.txt" "$OUT/fc_emulator.txt"
echo
RCS=""
for name in "${!RC[@]}"; do RCS+="$name=${RC[$name]} "; done
/usr/bin/python3 "$ROOT/scripts/soak_verdict.py" "$OUT" --duration "$DURATION" --summary-every "$SUMMARY" \
  --warmup "$WARMUP" --rss-bound-kib "$RSS_BOUND_KIB" --exit-codes "$RCS" --monitor "$([ -x "$MONITOR_BIN" ] && echo yes || echo no)"
