#!/usr/bin/env bash
# The whole HITL loop on this host: the emulated flight controller
# (xvert_fc_emulator, the same portable code as the firmware, behind the same
# UDP protocol; or, with --fc pil, the firmware itself, cross-compiled for a
# Cortex-M0 and run by QEMU's microbit machine behind xvert_pil_bridge), the HIL server (xvert_hil_server: DDS <-> UDP, every exchange
# timed) and the real-time simulator (xvert_rt_sim), optionally with a
# user-space link impairment (xvert_udp_impair) between the server and the FC,
# and optionally with the FC side in its own network namespace.
#
#   scripts/hitl_loop.sh [options] [-- extra xvert_rt_sim options]
#     --controller BNC|NDI|INDI   (INDI)       --gains FILE  (config/gains/hitl.yaml)
#     --fc emulator|pil           (emulator) pil: processor in the loop (controllers/pil/README.md):
#                                 the image (scripts/pil_image.sh builds it if needed) in
#                                 qemu-system-arm -M microbit, its UART bridged to UDP by
#                                 xvert_pil_bridge (exit 77 with the reason without QEMU or the
#                                 ARM toolchain; --fc-proc-*, --fc-cpu and --reboot-* are the emulator's)
#     --pil-icount                with --fc pil: QEMU's -icount shift=0 (one instruction = 1 ns of the
#                                 image's clock, so fc_proc_ns counts the step's instructions)
#     --pil-record FILE           with --fc pil: the bridge's record of every exchange (xvert_fc_replay)
#     --mode hitl|lockstep        (hitl: real time; lockstep: deterministic, fast)
#     --lockstep-timeout-ms MS    (1000) lockstep: how long the simulator waits for each command
#     --duration S                (0: the whole maneuver)   --seed N (1)
#     --policy hold|hover|cut     (hold)       --lost-ms MS (100: a frame unanswered this long is lost)
#     --reboot-after N (FC reboots every N replies)   --reboot-downtime-ms D (deaf while booting)
#     --fc-proc-delay-us D        --fc-proc-jitter-us J    (mimic the Cortex-M0+ and the W5500)
#     --fc-m0-time TABLE          each reply waits the modelled Cortex-M0+ time of its own step
#                                 (scripts/firmware_cycles.sh: build/firmware_cycles/m0_time_<controller>.csv)
#     --fc-cpu C                  pin the emulated FC to CPU C (default: not pinned)
#     --fc-fifo P                 the emulated FC's loop SCHED_FIFO at priority P (default 0: SCHED_OTHER);
#                                 with --fc pil: QEMU and the bridge, whole processes (chrt)
#     --server-fifo P             the server's downlink and uplink threads SCHED_FIFO at P (default 0)
#     --impair "ARGS"             xvert_udp_impair options, e.g. "--down-delay-ms 5 --up-delay-ms 5"
#     --netns                     FC (and impairment) in a network namespace over a veth pair (root)
#     --transport udp|can         (udp) can: the FC link over a vcan interface xvcanN made for the run
#                                 (root and the vcan module; else exit 77 with the reason)
#     --can-fd                    CAN FD frames (2 per message) instead of classic 8-byte frames
#     --partition P               the run's DDS partition (default: one of its own, hitl_PID_RANDOM)
#     --wait-readers N            rt_sim waits for N frame readers, the server's among them (1)
#     --no-security               server and simulator without DDS Security (hil_server/README.md,
#                                 "DDS Security"; default: the rig's, on)
#     --out DIR                   (out/hitl)   --quiet   --build DIR (build: where the binaries are)
# Prints the simulator's report, the server's latency report, the end-to-end
# breakdown of a frame's loop and the tracking metrics; JSON and the latency
# log stay in DIR. Exit status: the simulator's, or 1 if a component failed.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="$ROOT/build"
CONTROLLER=INDI GAINS="$ROOT/config/gains/hitl.yaml" MODE=hitl DURATION=0 SEED=1 POLICY=hold LOST_MS=100
REBOOT=0 REBOOT_DOWN=0 PROC_DELAY=0 PROC_JITTER=0 IMPAIR="" NETNS=0 OUT="$ROOT/out/hitl" QUIET=0 FC_CPU=-1 FC_FIFO=0 SERVER_FIFO=0
TRANSPORT=udp CAN_FD=0 PART="" WAIT_READERS=1 M0_TIME="" FC_KIND=emulator PIL_ICOUNT=0 PIL_RECORD="" LOCKSTEP_TIMEOUT_MS=1000
EXTRA=() SECURITY_ARGS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --controller) CONTROLLER=$2; shift 2 ;;
    --fc) FC_KIND=$2; shift 2 ;;
    --pil-icount) PIL_ICOUNT=1; shift ;;
    --pil-record) PIL_RECORD=$2; shift 2 ;;
    --gains) GAINS=$2; shift 2 ;;
    --mode) MODE=$2; shift 2 ;;
    --lockstep-timeout-ms) LOCKSTEP_TIMEOUT_MS=$2; shift 2 ;;
    --duration) DURATION=$2; shift 2 ;;
    --seed) SEED=$2; shift 2 ;;
    --policy) POLICY=$2; shift 2 ;;
    --lost-ms) LOST_MS=$2; shift 2 ;;
    --reboot-after) REBOOT=$2; shift 2 ;;
    --reboot-downtime-ms) REBOOT_DOWN=$2; shift 2 ;;
    --fc-proc-delay-us) PROC_DELAY=$2; shift 2 ;;
    --fc-proc-jitter-us) PROC_JITTER=$2; shift 2 ;;
    --fc-m0-time) M0_TIME=$2; shift 2 ;;
    --fc-cpu) FC_CPU=$2; shift 2 ;;
    --fc-fifo) FC_FIFO=$2; shift 2 ;;
    --server-fifo) SERVER_FIFO=$2; shift 2 ;;
    --impair) IMPAIR=$2; shift 2 ;;
    --netns) NETNS=1; shift ;;
    --transport) TRANSPORT=$2; shift 2 ;;
    --can-fd) CAN_FD=1; shift ;;
    --out) OUT=$2; shift 2 ;;
    --partition) PART=$2; shift 2 ;;
    --wait-readers) WAIT_READERS=$2; shift 2 ;;
    --no-security) SECURITY_ARGS=(--no-security); shift ;;
    --build) BUILD=$2; shift 2 ;;
    --quiet) QUIET=1; shift ;;
    --) shift; EXTRA=("$@"); break ;;
    *) echo "hitl_loop: unknown option '$1'" >&2; exit 2 ;;
  esac
done
case "$TRANSPORT" in
  udp) ;;
  can)
    # The relay and the namespaces are UDP's; over CAN the bus is the link.
    [ -z "$IMPAIR" ] && [ "$NETNS" -eq 0 ] || { echo "hitl_loop: --impair and --netns are UDP only" >&2; exit 2; } ;;
  *) echo "hitl_loop: --transport udp|can, not '$TRANSPORT'" >&2; exit 2 ;;
esac
case "$FC_KIND" in
  emulator) ;;
  pil)
    [ "$TRANSPORT" = udp ] || { echo "hitl_loop: --fc pil is over UDP (the bridge), not CAN" >&2; exit 2; }
    command -v qemu-system-arm >/dev/null 2>&1 ||
      { echo "SKIP: --fc pil needs qemu-system-arm (Debian qemu-system-arm; scripts/setup.sh installs it)"; exit 77; }
    [ -x "$BUILD/controllers/xvert_pil_bridge" ] ||
      { echo "SKIP: no $BUILD/controllers/xvert_pil_bridge (built only where arm-none-eabi-g++ is found)"; exit 77; } ;;
  *) echo "hitl_loop: --fc emulator|pil, not '$FC_KIND'" >&2; exit 2 ;;
esac
mkdir -p "$OUT"
# Nothing from an earlier run may pass for this one's.
rm -f "$OUT"/{rt_sim,hil_server,fc_emulator,impairment,pil_bridge}.json "$OUT"/{rt_sim,hil_server,fc_emulator,impairment,pil_bridge,qemu}.txt \
  "$OUT"/hil_server.err "$OUT"/hil_server.pid "$OUT"/latency_log.csv "$OUT"/truth.csv "$OUT"/candump.log
# The partition is this run's own: the PID alone is not unique where
# several PID namespaces share one network (containers on one host).
# --partition (or XVERT_HITL_PARTITION, for observers started beforehand:
# scripts/observer_cost.sh) names it instead.
[ -n "$PART" ] || PART="${XVERT_HITL_PARTITION:-hitl_$$_$RANDOM$RANDOM}"
# Ports of this run's own (two runs at once must not meet): 47800 + 3k.
BASE=$((47800 + 3 * ($$ % 500)))
SERVER_ADDR=127.0.0.1 FC_ADDR=127.0.0.1 SERVER_PORT=$BASE FC_PORT=$((BASE + 1)) RELAY_PORT=$((BASE + 2))
PIDS=()
NS=""
CANIF=""
PIL_DIR=""
cleanup() {
  for p in "${PIDS[@]}"; do kill -INT "$p" 2>/dev/null; done
  for p in "${PIDS[@]}"; do wait "$p" 2>/dev/null; done
  if [ -n "$PIL_DIR" ]; then rm -rf "$PIL_DIR"; fi
  if [ -n "$NS" ]; then ip netns del "$NS" 2>/dev/null; fi
  if [ -n "$CANIF" ]; then ip link del "$CANIF" 2>/dev/null; fi
}
trap cleanup EXIT
# A stop (SIGINT, SIGTERM: a user, `timeout`) ends the script, and so the run:
# cleanup stops every process of it.
trap 'exit 130' INT TERM
log() { [ "$QUIET" -eq 1 ] || echo "[hitl] $*" >&2; }

FC_RUN=()
if [ "$NETNS" -eq 1 ]; then
  [ "$(id -u)" -eq 0 ] || { echo "hitl_loop: --netns needs root" >&2; exit 77; }
  NS="xvfc$$"
  VH="xvh$$" VF="xvf$$"
  ip netns add "$NS" || { echo "hitl_loop: ip netns add failed" >&2; exit 77; }
  ip link add "$VH" type veth peer name "$VF" || exit 1
  # Until VF is in the namespace, deleting the namespace would not remove the pair.
  ip link set "$VF" netns "$NS" || { ip link del "$VH" 2>/dev/null; exit 1; }
  ip addr add 10.213.8.1/24 dev "$VH" && ip link set "$VH" up || exit 1
  ip -n "$NS" addr add 10.213.8.2/24 dev "$VF" && ip -n "$NS" link set "$VF" up && ip -n "$NS" link set lo up || exit 1
  SERVER_ADDR=10.213.8.1 FC_ADDR=10.213.8.2
  FC_RUN=(ip netns exec "$NS")
  log "FC side in network namespace $NS ($FC_ADDR), server at $SERVER_ADDR over a veth pair"
fi

# Over CAN: a virtual CAN interface of this run's own, both ends on it.
FC_LINK=() SERVER_LINK=()
if [ "$TRANSPORT" = can ]; then
  [ "$(id -u)" -eq 0 ] || { echo "vcan: creating a vcan interface needs root"; exit 77; }
  CANIF="xvcan$(($$ % 1000))"
  if ! why=$(ip link add dev "$CANIF" type vcan 2>&1); then
    CANIF=""
    echo "vcan: ip link add type vcan failed: ${why:-no reason given} (no CAN in this kernel?)"
    exit 77
  fi
  if [ "$CAN_FD" -eq 1 ]; then
    ip link set "$CANIF" mtu 72 || { echo "hitl_loop: $CANIF: no CAN FD (mtu 72 refused)" >&2; exit 1; }
    FC_LINK+=(--can-fd) SERVER_LINK+=(--can-fd)
  fi
  ip link set up "$CANIF" || { echo "hitl_loop: ip link set up $CANIF failed" >&2; exit 1; }
  FC_LINK+=(--transport can --can-if "$CANIF")
  SERVER_LINK+=(--transport can --can-if "$CANIF" --candump-log "$OUT/candump.log")
  log "FC link over CAN on $CANIF ($([ "$CAN_FD" -eq 1 ] && echo FD || echo classic)), frames logged to $OUT/candump.log"
fi

# 1. The flight controller: emulated, or the firmware in QEMU behind the bridge.
if [ "$FC_KIND" = pil ]; then
  bash "$ROOT/scripts/pil_image.sh" --build "$BUILD" --gains "$GAINS" --controllers "$CONTROLLER" >"$OUT/pil_image.txt" 2>&1
  case $? in
    0) ;;
    77) cat "$OUT/pil_image.txt"; exit 77 ;;
    *) cat "$OUT/pil_image.txt" >&2; echo "hitl_loop: scripts/pil_image.sh failed" >&2; exit 1 ;;
  esac
  # The UART's Unix socket: a short path of this run's own (sun_path holds 108 bytes).
  PIL_DIR=$(mktemp -d /tmp/xvert_pil.XXXXXX)
  QEMU_ARGS=(-M microbit -nographic -monitor none -kernel "$BUILD/pil/$CONTROLLER/xvert_pil_fc.elf"
             -chardev "socket,id=uart0,path=$PIL_DIR/uart.sock,server=on,wait=off" -serial chardev:uart0)
  [ "$PIL_ICOUNT" -eq 1 ] && QEMU_ARGS+=(-icount shift=0)
  # QEMU hands the UART's bytes between its threads some 20 times per frame
  # (a 6-byte receive FIFO): on a loaded machine each hand-off waits for the
  # scheduler, so --fc-fifo matters more here than for the emulator.
  PIL_PRIO=()
  [ "$FC_FIFO" -gt 0 ] && PIL_PRIO=(chrt -f "$FC_FIFO")
  "${PIL_PRIO[@]}" qemu-system-arm "${QEMU_ARGS[@]}" >"$OUT/qemu.txt" 2>&1 &
  PIDS+=($!)
  BRIDGE_EXTRA=()
  [ -n "$PIL_RECORD" ] && BRIDGE_EXTRA+=(--record "$PIL_RECORD")
  "${FC_RUN[@]}" "${PIL_PRIO[@]}" "$BUILD/controllers/xvert_pil_bridge" --bind "$FC_ADDR" --port "$FC_PORT" --server "$SERVER_ADDR" \
    --uart "$PIL_DIR/uart.sock" --stats-json "$OUT/pil_bridge.json" "${BRIDGE_EXTRA[@]}" >"$OUT/pil_bridge.txt" 2>&1 &
  PIDS+=($!)
  log "FC: $(tail -n 1 "$OUT/pil_image.txt" | sed 's/^\[pil_image\] //') in qemu-system-arm -M microbit$([ "$PIL_ICOUNT" -eq 1 ] && echo ' -icount shift=0'), bridged by xvert_pil_bridge$([ "$FC_FIFO" -gt 0 ] && echo ", both SCHED_FIFO $FC_FIFO")"
else
  [ -n "$M0_TIME" ] && FC_LINK+=(--m0-time "$M0_TIME")
  "${FC_RUN[@]}" "$BUILD/controllers/xvert_fc_emulator" "${FC_LINK[@]}" --bind "$FC_ADDR" --port "$FC_PORT" --server "$SERVER_ADDR" \
    --controller "$CONTROLLER" --gains "$GAINS" --proc-delay-us "$PROC_DELAY" --proc-jitter-us "$PROC_JITTER" \
    --seed "$SEED" --reboot-after "$REBOOT" --reboot-downtime-ms "$REBOOT_DOWN" --cpu "$FC_CPU" --fifo "$FC_FIFO" --quiet --stats-json "$OUT/fc_emulator.json" \
    >"$OUT/fc_emulator.txt" 2>&1 &
  PIDS+=($!)
fi
FC_TARGET="$FC_ADDR:$FC_PORT"

# 2. The impairment, in front of the FC, on the FC's side of the network.
if [ -n "$IMPAIR" ]; then
  # shellcheck disable=SC2086
  "${FC_RUN[@]}" "$BUILD/drivers/xvert_udp_impair" --listen-address "$FC_ADDR" --listen-port "$RELAY_PORT" \
    --forward-to "$FC_ADDR:$FC_PORT" --json-out "$OUT/impairment.json" $IMPAIR >"$OUT/impairment.txt" 2>&1 &
  PIDS+=($!)
  FC_TARGET="$FC_ADDR:$RELAY_PORT"
  log "impairment between server and FC: $IMPAIR"
fi

# 3. The HIL server (reliable DDS streams when the simulator is in lockstep).
SERVER_EXTRA=("${SERVER_LINK[@]}" --fifo "$SERVER_FIFO" "${SECURITY_ARGS[@]}")
[ "$MODE" = lockstep ] && SERVER_EXTRA+=(--reliable)
"$BUILD/hil_server/xvert_hil_server" "${SERVER_EXTRA[@]}" --fc "$FC_TARGET" --bind "$SERVER_ADDR:$SERVER_PORT" --partition "$PART" \
  --policy "$POLICY" --lost-ms "$LOST_MS" --latency-log "$OUT/latency_log.csv" --report-json "$OUT/hil_server.json" \
  --quiet >"$OUT/hil_server.txt" 2>"$OUT/hil_server.err" &
PIDS+=($!)
echo "$!" >"$OUT/hil_server.pid"  # for a bench that reads its CPU time (/proc/PID/stat)
sleep 0.5

# 4. The simulator, in the foreground.
SIM_ARGS=(--mode "$MODE" --controller "$CONTROLLER" --gains "$GAINS" --seed "$SEED" --partition "$PART"
  --wait-readers "$WAIT_READERS" --report-json "$OUT/rt_sim.json" --truth-csv "$OUT/truth.csv" "${SECURITY_ARGS[@]}")
[ "$DURATION" != 0 ] && SIM_ARGS+=(--duration "$DURATION")
[ "$MODE" = lockstep ] && SIM_ARGS+=(--lockstep-timeout-ms "$LOCKSTEP_TIMEOUT_MS")
[ "$QUIET" -eq 1 ] && SIM_ARGS+=(--quiet)
log "xvert_rt_sim ${SIM_ARGS[*]} ${EXTRA[*]}"
"$BUILD/rt_sim/xvert_rt_sim" "${SIM_ARGS[@]}" "${EXTRA[@]}" >"$OUT/rt_sim.txt" &
SIM_PID=$!
PIDS+=("$SIM_PID")
# XVERT_HANG_DUMP_S=S (the tests set it): if rt_sim still runs after S
# seconds, every thread's stack of every process of the run goes to
# $OUT/hang_stacks.txt (gdb), so that a hang a test then times out on can
# be read afterwards. The run itself goes on.
WATCH_PID=""
if [ -n "${XVERT_HANG_DUMP_S:-}" ] && command -v gdb >/dev/null 2>&1; then
  (
    # Stopped (the run ended first): its sleep goes too, so that nothing
    # keeps the script's output open.
    trap '[ -n "${sp:-}" ] && kill "$sp" 2>/dev/null; exit 0' TERM
    sleep "$XVERT_HANG_DUMP_S" &
    sp=$!
    wait "$sp"
    kill -0 "$SIM_PID" 2>/dev/null || exit 0
    for p in "${PIDS[@]}"; do
      echo "=== pid $p: $(tr '\0' ' ' <"/proc/$p/cmdline" 2>/dev/null)"
      gdb -p "$p" -batch -ex "thread apply all bt" 2>/dev/null | grep -E '^(Thread|#)'
    done >"$OUT/hang_stacks.txt"
    echo "hitl_loop: rt_sim still running after $XVERT_HANG_DUMP_S s: stacks in $OUT/hang_stacks.txt" >&2
  ) &
  WATCH_PID=$!
fi
wait "$SIM_PID"
rc=$?
[ -n "$WATCH_PID" ] && { kill "$WATCH_PID" 2>/dev/null; wait "$WATCH_PID" 2>/dev/null; }
# Let the server settle every frame (answered or lost) before it stops.
sleep "$(/usr/bin/python3 -c "print(max(0.3, $LOST_MS / 1000.0 + 0.2))")"
cleanup
PIDS=()
trap - EXIT
[ -n "$NS" ] && { ip link del "xvh$$" 2>/dev/null; true; }

cat "$OUT/rt_sim.txt"
echo
cat "$OUT/hil_server.txt"
grep -v '^\[hil\] FC ' "$OUT/hil_server.err" | head -20
echo
if [ "$FC_KIND" = pil ]; then cat "$OUT/pil_bridge.txt"; else cat "$OUT/fc_emulator.txt"; fi
[ -f "$OUT/impairment.txt" ] && cat "$OUT/impairment.txt"
[ -s "$OUT/hil_server.json" ] && [ -s "$OUT/rt_sim.json" ] || { echo "hitl_loop: a component did not finish (see $OUT)"; exit 1; }

/usr/bin/python3 - "$OUT" <<'PY'
import json, sys
out = sys.argv[1]
r = json.load(open(f"{out}/rt_sim.json"))
h = json.load(open(f"{out}/hil_server.json"))
def us(s, k): return s[k] / 1e3
rows = [("frame sampled -> sent (rt_sim)", r["frame_sampled_to_sent"]),
        ("DDS hop out (rt_sim -> hil_server)", h["dds_hop_out"]),
        ("server downlink (take -> sendto done)", h["server_downlink"]),
        ("FC link round trip", h["rtt"]),
        ("  of which FC processing", h["fc_time"]),
        ("  of which network", h["network"]),
        ("server uplink (reply -> command written)", h["server_uplink"]),
        ("DDS hop back (hil_server -> rt_sim)", r["command_dds_back"]),
        ("frame sent -> command received (all)", r["frame_to_command"]),
        ("command received -> in effect", r["command_wait"]),
        ("LOOP DELAY the plant felt (sampled -> in effect)", r["loop_delay"])]
print(f"\nEnd-to-end breakdown of a frame's loop [us]; commands take effect: {r['apply_mode']}")
print(f"  {'':<50}{'n':>8}{'p50':>10}{'p90':>10}{'p99':>10}{'p99.9':>10}{'max':>11}")
for name, s in rows:
    print(f"  {name:<50}{s['count']:>8}{us(s,'p50_ns'):>10.1f}{us(s,'p90_ns'):>10.1f}{us(s,'p99_ns'):>10.1f}"
          f"{us(s,'p999_ns'):>10.1f}{us(s,'max_ns'):>11.1f}")
# The loop delay is, per command, exactly sampled -> sent + sent -> received
# + received -> in effect; medians need not add up, means do.
if r["mode"] == "hitl":
    print("  (per command: loop delay = sampled -> sent + sent -> received + received -> in effect)")
else:
    print(f"  ({r['mode']}: the loop delay is the modelled one, {r['virtual_delay']} + FC compute {r['fc_compute']}, "
          "not the wall-clock path above)")
hist = r["command_age_hist"]
total = sum(hist)
ages = ", ".join(f"{i}{'+' if i == len(hist) - 1 else ''}: {n} ({100.0 * n / total:.1f} %)" for i, n in enumerate(hist) if n)
print(f"  command age the plant felt [steps of {1000.0 / r['rate_hz']:.0f} ms]: {ages}")
print(f"  frames published by rt_sim {r['frames_published']}, taken by hil_server {h['frames_sent']} "
      f"(lost on the best-effort DDS hop: {r['frames_published'] - h['frames_sent']})")
print(f"  link: frames {h['frames_sent']}, on time {h['on_time']}, late {h['late']}, lost {h['lost']}, "
      f"duplicate {h['duplicate']}, out of order {h['out_of_order']}, FC reboots {h['reboots']}, "
      f"jitter {h['jitter_ns'] / 1e3:.1f} us; hil_server CPU {100.0 * h['cpu_seconds'] / max(h['wall_seconds'], 1e-9):.2f} % of one core")
t = r.get("tracking")
if t:
    print(f"Tracking (5-75 s): RMS_q {t['rms_q'][0]:.4f} {t['rms_q'][1]:.4f} {t['rms_q'][2]:.4f} mean {t['rms_q_mean']:.4f}; "
          f"mu {t['mu'][0]:.4f} {t['mu'][1]:.4f} {t['mu'][2]:.4f} mean {t['mu_mean']:.4f}; "
          f"ground contact in flight: {'YES' if t['ground_contact_in_flight'] else 'no'}")
PY
exit "$rc"
