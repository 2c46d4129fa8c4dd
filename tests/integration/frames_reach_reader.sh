#!/usr/bin/env bash
# rt_sim runs as a real process in SIL real-time mode for 5 s at 200 Hz; a
# separate reader process (xvert_listen, the project's own, with the
# generated types) must receive every frame: count within 1 % of 1000 and
# sequence numbers without gaps (xvert_listen --expect-count checks both).
# Then too few readers: rt_sim waiting for 2 frame readers with only one
# there exits 2 after --wait-timeout, naming the one that matched (without
# DDS Security, so that 5 s is ample for the match on a loaded host).
# Then a reader that comes late, with DDS Security: rt_sim waits for one
# frame reader and, with none after --rejoin-after 3 s, joins the domain
# again as a new participant; the reader, started 4 s in, must get every
# frame of its 2 s run (from the participant made again), and the report's
# count of rejoins must equal the lines rt_sim printed for them.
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

"$BUILD/rt_sim/xvert_rt_sim" --mode sil --duration 2 --partition "${PART}_late" --wait-readers 1 --rejoin-after 3 \
  --quiet --report-json "$OUT/late.json" >"$OUT/late.txt" 2>"$OUT/late.err" &
SIM=$!
sleep 4
"$BUILD/hil_server/xvert_listen" --topic frames --partition "${PART}_late" --qos "$SRC/config/dds/xvert_qos.xml" \
  --duration 90 --expect-count 400 >"$OUT/listen_late.txt" 2>&1 &
LISTEN=$!
late=0
wait "$SIM" || late=$?
# Not --until-unmatched: the reader may match a participant that is about
# to be made again, and must not stop when that one leaves.
sleep 0.5
kill -INT "$LISTEN"
rc=0
wait "$LISTEN" || rc=$?
cat "$OUT/late.err" "$OUT/listen_late.txt"
[ "$late" -eq 0 ] || { echo "FAIL: rt_sim with a late reader exited $late"; cat "$OUT/late.txt"; exit 1; }
[ "$rc" -eq 0 ] || { echo "FAIL: the late reader did not get every frame"; exit 1; }
lines=$(grep -c 'fewer than 1 frame readers matched after 3 s (matched: none; .*): joining the domain again as a new participant$' "$OUT/late.err" || true)
rejoins=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["dds_rejoins"])' "$OUT/late.json")
echo "rt_sim joined the domain again $rejoins time(s), and said so $lines time(s)"
[ "$lines" -ge 1 ] && [ "$rejoins" -eq "$lines" ] ||
  { echo "FAIL: $lines rejoin lines, $rejoins rejoins in the report (want the same, at least 1)"; exit 1; }
grep -q "DDS participant made again $rejoins" "$OUT/late.txt" || { echo "FAIL: the report does not say so"; exit 1; }
echo "PASS: every frame reached the reader; with one reader of two, rt_sim named it; a late reader got every frame of the participant made again"
