#!/usr/bin/env bash
# End to end with real processes over UDP: all three controllers fly the
# whole benchmark maneuver through xvert_hil_server and xvert_fc_emulator
# (lockstep: deterministic and fast), each with mean RMS_q under 0.03 and no
# ground contact between take-off and landing, and every frame sent to the
# FC is accounted for (answered or lost). A flight still running after 300 s
# (about 10 s alone, 90 s at a load of 10 to 11) is stopped and fails, with
# the stacks of its processes taken at 200 s (XVERT_HANG_DUMP_S).
set -uo pipefail
BUILD=$1
SRC=$2
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
status=0
for c in BNC NDI INDI; do
  XVERT_HANG_DUMP_S=200 timeout -s INT -k 10 300 bash "$SRC/scripts/hitl_loop.sh" --mode lockstep --controller "$c" \
    --quiet --out "$OUT/$c" >"$OUT/$c.txt" 2>&1
  rc=$?
  [ -s "$OUT/$c/hang_stacks.txt" ] && { echo "--- $c: stacks taken at 200 s"; cat "$OUT/$c/hang_stacks.txt"; }
  line=$(grep '^Tracking' "$OUT/$c.txt")
  /usr/bin/python3 - "$OUT/$c" "$c" "$rc" <<'PY' || status=1
import json, sys
out, c, rc = sys.argv[1], sys.argv[2], int(sys.argv[3])
r = json.load(open(f"{out}/rt_sim.json")); h = json.load(open(f"{out}/hil_server.json"))
t = r.get("tracking")
ok = rc == 0 and t is not None
problems = []
if rc != 0: problems.append(f"hitl_loop exit {rc}")
if t is None: problems.append("no tracking metrics")
else:
    if not t["rms_q_mean"] < 0.03: problems.append(f"mean RMS_q {t['rms_q_mean']:.4f} >= 0.03")
    if t["ground_contact_in_flight"]: problems.append("ground contact in flight")
if h["on_time"] + h["late"] + h["lost"] + h["outstanding"] != h["frames_sent"]:
    problems.append("frames not accounted for")
if r["steps"] != 17001: problems.append(f"{r['steps']} steps, expected 17001")
if r["lockstep_timeouts"] != 0: problems.append(f"{r['lockstep_timeouts']} lockstep timeouts")
if problems:
    print(f"FAIL {c}: " + "; ".join(problems)); sys.exit(1)
print(f"PASS {c}: mean RMS_q {t['rms_q_mean']:.4f}, mean mu {t['mu_mean']:.4f}, frames {h['frames_sent']} "
      f"(on time {h['on_time']}, late {h['late']}, lost {h['lost']})")
PY
  [ "$status" -eq 0 ] || tail -30 "$OUT/$c.txt"
done
exit "$status"
