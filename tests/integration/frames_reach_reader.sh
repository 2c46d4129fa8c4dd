#!/usr/bin/env bash
# rt_sim runs as a real process in SIL real-time mode for 5 s at 200 Hz; a
# separate reader process (xvert_listen, the project's own, with the
# generated types) must receive every frame: count within 1 % of 1000 and
# sequence numbers without gaps (xvert_listen --expect-count checks both).
set -euo pipefail
BUILD=$1
SRC=$2
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
PART="it_frames_$$"

"$BUILD/hil_server/xvert_listen" --topic frames --partition "$PART" --qos "$SRC/config/dds/xvert_qos.xml" \
  --duration 30 --until-unmatched --expect-count 1000 >"$OUT/listen.txt" 2>&1 &
LISTEN=$!
"$BUILD/rt_sim/xvert_rt_sim" --mode sil --duration 5 --partition "$PART" --wait-readers 1 --quiet \
  --report-json "$OUT/report.json" >"$OUT/rt_sim.txt"
rc=0
wait "$LISTEN" || rc=$?
cat "$OUT/rt_sim.txt" "$OUT/listen.txt"
exit "$rc"
