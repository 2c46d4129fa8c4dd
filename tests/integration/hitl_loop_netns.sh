#!/usr/bin/env bash
# The loop with the flight-controller side in its own network namespace,
# joined to the server by a veth pair the script makes and removes: INDI
# flies the whole maneuver (lockstep) across it. Needs root: skipped (77)
# with the reason otherwise.
set -uo pipefail
BUILD=$1
SRC=$2
[ "$(id -u)" -eq 0 ] || { echo "SKIP: needs root for network namespaces"; exit 77; }
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
bash "$SRC/scripts/hitl_loop.sh" --mode lockstep --controller INDI --netns --quiet --out "$OUT/r" >"$OUT/r.txt" 2>&1
rc=$?
[ "$rc" -eq 77 ] && { echo "SKIP: $(tail -1 "$OUT/r.txt")"; exit 77; }
grep -E '^Tracking|link:' "$OUT/r.txt"
/usr/bin/python3 - "$OUT/r" "$rc" <<'PY'
import json, sys
out, rc = sys.argv[1], int(sys.argv[2])
r = json.load(open(f"{out}/rt_sim.json")); h = json.load(open(f"{out}/hil_server.json"))
t = r["tracking"]
assert rc == 0, f"exit {rc}"
assert t["rms_q_mean"] < 0.03 and not t["ground_contact_in_flight"], t
assert h["frames_sent"] == 17001 and h["lost"] == 0, h
print("PASS: flown across the veth pair")
PY
