#!/usr/bin/env bash
# rt_sim runs as a real process in SIL real-time mode for 5 s at 200 Hz; a
# separate reader process (xvert_listen, the project's own, with the
# generated types) must receive every frame: count within 1 % of 1000 and
# sequence numbers without gaps (xvert_listen --expect-count checks both).
# Then too few readers: rt_sim waiting for 2 frame readers with only one
# there exits 2 after --wait-timeout, naming the one that matched (without
# DDS Security, so that 5 s is ample for the match on a loaded host).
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
[ "$rc" -eq 0 ] || exit "$rc"

"$BUILD/hil_server/xvert_listen" --topic frames --partition "${PART}_few" --no-security --duration 30 \
  >"$OUT/listen_few.txt" 2>&1 &
LISTEN=$!
few=0
"$BUILD/rt_sim/xvert_rt_sim" --mode sil --duration 1 --partition "${PART}_few" --no-security --wait-readers 2 --wait-timeout 5 --quiet \
  >"$OUT/few.txt" 2>&1 || few=$?
kill -TERM "$LISTEN"
wait "$LISTEN" || true
cat "$OUT/few.txt"
[ "$few" -eq 2 ] || { echo "FAIL: rt_sim with one of two readers exited $few, not 2"; exit 1; }
grep -q 'fewer than 2 frame readers matched within 5 s (matched: xvert_listen [0-9a-f]\{24\}; discovered, not matched: none)$' "$OUT/few.txt" ||
  { echo "FAIL: the error does not name the one reader that matched"; exit 1; }
echo "PASS: every frame reached the reader; with one reader of two, rt_sim named it"
