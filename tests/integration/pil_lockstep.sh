#!/usr/bin/env bash
# Processor in the loop (controllers/pil/README.md): each controller flies
# the benchmark maneuver in lockstep through the real xvert_hil_server with
# the firmware image, cross-compiled for the Cortex-M0 and run by
# qemu-system-arm -M microbit behind xvert_pil_bridge, computing every
# command; and again with the x86 emulator (xvert_fc_emulator). Then the
# image's recorded downlinks are replayed, open loop, through the emulator
# and each reply is compared with the image's, field by field.
#
# Asserts, per controller: both flights complete (every step, no lockstep
# timeout, every frame answered); the replay answers every frame and the
# emulator's commands and estimates equal the image's bit for bit; and so
# the two closed-loop flights are the same flight: identical ground truth,
# the same mean RMS_q and mu to the last digit. Bit-identity is what the
# code allows: the portable code uses +, -, *, / and sqrt only (no other
# libm function), IEEE 754 rounds each of them correctly on both sides
# (SSE2 on x86-64; libgcc's soft-float routines and newlib's sqrtf on the
# Cortex-M0), and neither build contracts a*b+c into an FMA (x86-64's
# baseline has none, ARMv6-M has no FPU). A difference here is a real
# divergence (an optimisation that changes float semantics, a libm call
# that is not correctly rounded, undefined behaviour), not noise.
#
# Both flights wait up to 30 s for each command (--lockstep-timeout-ms;
# frames counted lost after 3 s): lockstep is exact only if every command
# arrives before the timeout, and on this shared 2-core VM, at a load
# average of 20 to 33, single frames took seconds: with QEMU at normal
# priority up to 2.6 s (the 1 s default timed out), and with a 5 s timeout
# both the PIL and the x86 flight timed out on a few frames. QEMU and the
# bridge run SCHED_FIFO 10 where the system allows it (--fc-fifo): a PIL
# flight then takes 64 to 74 s at a load of 5 to 9 and 295 s at 20 to 33,
# the x86 one 12 to 30 s (measured, controllers/pil/README.md); the two
# flights of a controller run at once. A flight
# still running after 900 s is stopped (SIGINT to all its processes) and
# fails.
#
# Skips (77) without qemu-system-arm, arm-none-eabi-g++ or the bridge.
# Usage: pil_lockstep.sh BUILD SRC [DURATION_S] (default 0: the whole 85 s maneuver)
set -uo pipefail
BUILD=$1
SRC=$2
DURATION=${3:-0}
command -v qemu-system-arm >/dev/null 2>&1 || { echo "SKIP: qemu-system-arm not installed (Debian qemu-system-arm; scripts/setup.sh installs it)"; exit 77; }
command -v arm-none-eabi-g++ >/dev/null 2>&1 || { echo "SKIP: arm-none-eabi-g++ not installed (gcc-arm-none-eabi)"; exit 77; }
for b in controllers/xvert_pil_bridge controllers/xvert_fc_replay controllers/xvert_fc_emulator; do
  [ -x "$BUILD/$b" ] || { echo "SKIP: $BUILD/$b not built"; exit 77; }
done
OUT=$(mktemp -d)
EMU_PID=""
trap '[ -n "$EMU_PID" ] && kill -INT "$EMU_PID" 2>/dev/null; rm -rf "$OUT"' EXIT
status=0
FIFO=()
chrt -f 10 true 2>/dev/null && FIFO=(--fc-fifo 10)
# The images first (their build time is not a flight's).
bash "$SRC/scripts/pil_image.sh" --build "$BUILD" >"$OUT/pil_image.txt" 2>&1 || { cat "$OUT/pil_image.txt"; exit 1; }
sed 's/^/  /' "$OUT/pil_image.txt"
# fly FC CONTROLLER: one lockstep flight, its exit status and wall time into $OUT/C-FC.rc.
fly() {
  local fc=$1 c=$2 t0 t1 rc
  local extra=(--lockstep-timeout-ms 30000 --lost-ms 3000)
  [ "$fc" = pil ] && extra+=(--pil-record "$OUT/$c.rec" "${FIFO[@]}")
  t0=$(date +%s.%N)
  timeout -s INT -k 30 900 bash "$SRC/scripts/hitl_loop.sh" --fc "$fc" --mode lockstep --controller "$c" --duration "$DURATION" --quiet \
    --out "$OUT/$c-$fc" "${extra[@]}" >"$OUT/$c-$fc.txt" 2>&1
  rc=$?
  t1=$(date +%s.%N)
  echo "$rc $(/usr/bin/python3 -c "print(f'{$t1 - $t0:.1f}')")" >"$OUT/$c-$fc.rc"
}
for c in BNC NDI INDI; do
  # The two flights of a controller at once (each has its own ports and
  # DDS partition, and lockstep makes each exact whatever the load): the
  # x86 flight fits inside the PIL one, which keeps a core to itself.
  fly pil "$c" &
  pil_job=$!
  fly emulator "$c"
  wait "$pil_job"
  for fc in pil emulator; do
    [ "$(cut -d' ' -f1 "$OUT/$c-$fc.rc")" = 77 ] && { cat "$OUT/$c-$fc.txt"; exit 77; }
  done
  # Open loop: the image's downlinks through the emulator.
  port=$((46300 + 2 * ($$ % 400)))
  "$BUILD/controllers/xvert_fc_emulator" --bind 127.0.0.1 --port "$port" --server 127.0.0.1 --controller "$c" \
    --gains "$SRC/config/gains/hitl.yaml" --quiet >"$OUT/$c-replay-emu.txt" 2>&1 &
  EMU_PID=$!
  sleep 0.3
  "$BUILD/controllers/xvert_fc_replay" "$OUT/$c.rec" --fc "127.0.0.1:$port" --json "$OUT/$c-replay.json" >"$OUT/$c-replay.txt" 2>&1
  replay_rc=$?
  kill -INT "$EMU_PID" 2>/dev/null; wait "$EMU_PID" 2>/dev/null; EMU_PID=""
  cmp -s "$OUT/$c-pil/truth.csv" "$OUT/$c-emulator/truth.csv" && same_truth=1 || same_truth=0
  /usr/bin/python3 - "$OUT" "$c" "$DURATION" "$replay_rc" "$same_truth" <<'PY' || status=1
import json, sys
out, c, duration, replay_rc, same_truth = sys.argv[1], sys.argv[2], float(sys.argv[3]), int(sys.argv[4]), sys.argv[5] == "1"
problems, res = [], {}
for fc in ("pil", "emulator"):
    rc, secs = open(f"{out}/{c}-{fc}.rc").read().split()
    d = f"{out}/{c}-{fc}"
    try:
        r = json.load(open(f"{d}/rt_sim.json")); h = json.load(open(f"{d}/hil_server.json"))
    except (OSError, ValueError) as e:
        print(f"FAIL {c}: {fc} flight left no reports ({e})"); print(open(f"{out}/{c}-{fc}.txt").read()[-3000:]); sys.exit(1)
    res[fc] = (r, h, float(secs))
    steps = 17001 if duration == 0 else int(round(duration * 200)) + 1
    if int(rc) != 0: problems.append(f"{fc}: hitl_loop exit {rc}")
    if r["steps"] != steps: problems.append(f"{fc}: {r['steps']} steps, expected {steps}")
    if r["lockstep_timeouts"] != 0: problems.append(f"{fc}: {r['lockstep_timeouts']} lockstep timeouts")
    if h["on_time"] + h["late"] != h["frames_sent"] or h["lost"] != 0:
        problems.append(f"{fc}: frames {h['frames_sent']}, answered {h['on_time'] + h['late']}, lost {h['lost']}")
    if r.get("tracking") is None: problems.append(f"{fc}: no tracking metrics")
b = json.load(open(f"{out}/{c}-pil/pil_bridge.json"))
if b["replies"] != b["datagrams"] or b["bad_frames"] != 0:
    problems.append(f"bridge: {b['datagrams']} datagrams, {b['replies']} replies, {b['bad_frames']} bad frames")
try:
    rp = json.load(open(f"{out}/{c}-replay.json"))
except (OSError, ValueError):
    rp = None
if rp is None: problems.append(f"replay: no result (exit {replay_rc})")
else:
    if rp["compared"] != b["replies"] or rp["unanswered"] != 0:
        problems.append(f"replay: {rp['compared']} of {b['replies']} replies compared, {rp['unanswered']} unanswered")
    if rp["max_abs_diff"] != 0 or rp["identical"] != rp["compared"]:
        worst = max(rp["fields"].items(), key=lambda kv: kv[1]["max_abs_diff"])
        problems.append(f"replay: {rp['compared'] - rp['identical']} replies differ, max |diff| {rp['max_abs_diff']:.3g} "
                        f"({worst[0]} at seq {worst[1]['at_seq']})")
if "pil" in res and "emulator" in res and res["pil"][0].get("tracking") and res["emulator"][0].get("tracking"):
    tp, te = res["pil"][0]["tracking"], res["emulator"][0]["tracking"]
    if not same_truth: problems.append("the two flights' ground truth differs")
    if (tp["rms_q_mean"], tp["mu_mean"]) != (te["rms_q_mean"], te["mu_mean"]):
        problems.append(f"metrics differ: PIL RMS_q {tp['rms_q_mean']!r} mu {tp['mu_mean']!r}, "
                        f"x86 RMS_q {te['rms_q_mean']!r} mu {te['mu_mean']!r}")
    fcp = res["pil"][1]["fc_time"]
    print(f"{c}: PIL  mean RMS_q {tp['rms_q_mean']:.6f} mu {tp['mu_mean']:.6f}, flight {res['pil'][2]:.1f} s, "
          f"FC time (QEMU) p50 {fcp['p50_ns'] / 1e3:.0f} us max {fcp['max_ns'] / 1e3:.0f} us, bridge round trip "
          f"p50 {b['bridge_rtt_ns']['p50'] / 1e3:.0f} us p99 {b['bridge_rtt_ns']['p99'] / 1e3:.0f} us")
    print(f"{c}: x86  mean RMS_q {te['rms_q_mean']:.6f} mu {te['mu_mean']:.6f}, flight {res['emulator'][2]:.1f} s")
if rp is not None:
    print(f"{c}: open-loop replay: {rp['compared']} replies, {rp['identical']} bit-identical, max |diff| {rp['max_abs_diff']:.3g}")
if problems:
    print(f"FAIL {c}: " + "; ".join(problems)); sys.exit(1)
print(f"PASS {c}: the ARM image and the x86 emulator command the same flight, bit for bit")
PY
  if [ "$status" -ne 0 ]; then
    for fc in pil emulator; do echo "--- $c $fc"; tail -25 "$OUT/$c-$fc.txt"; done
    cat "$OUT/$c-replay.txt"
  fi
done
exit "$status"
