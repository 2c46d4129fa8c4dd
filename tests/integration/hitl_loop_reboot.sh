#!/usr/bin/env bash
# An FC reboot in the middle of a run (real time): the emulated FC reboots
# after 600 replies and stays deaf for 50 ms while it boots. The server
# notices the new boot id, resynchronises without a restart, the run goes
# on to the end, and the frames lost while the FC booted are counted.
set -uo pipefail
BUILD=$1
SRC=$2
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
# Lost only after 1 s: a stall of this virtual machine cannot pass for a loss.
bash "$SRC/scripts/hitl_loop.sh" --controller INDI --duration 8 --reboot-after 600 --reboot-downtime-ms 50 --lost-ms 1000 \
  --quiet --out "$OUT/r" >"$OUT/r.txt" 2>&1 || { echo "FAIL: run"; tail -20 "$OUT/r.txt"; exit 1; }
/usr/bin/python3 - "$OUT/r" <<'PY'
import json, sys
out = sys.argv[1]
h = json.load(open(f"{out}/hil_server.json")); e = json.load(open(f"{out}/fc_emulator.json"))
r = json.load(open(f"{out}/rt_sim.json"))
print(f"FC boots {e['boots']}, server reboots {h['reboots']}, frames {h['frames_sent']}, lost {h['lost']}, "
      f"dropped while booting {e['dropped_booting']}, steps {r['steps']}")
ok = h["reboots"] == e["boots"] - 1 and h["reboots"] >= 1
ok = ok and h["lost"] == e["dropped_booting"] and h["lost"] > 0
ok = ok and r["steps"] == 1600 and h["on_time"] + h["late"] + h["lost"] + h["outstanding"] == h["frames_sent"]
print("PASS" if ok else "FAIL")
sys.exit(0 if ok else 1)
PY
