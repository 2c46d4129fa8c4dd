#!/usr/bin/env bash
# No silent data loss: a real-time HITL loop (rt_sim, hil_server, FC
# emulator) writes its ground truth and its latency log onto a 96 KiB tmpfs
# that fills within seconds. Each writer must say so live (once), count
# every row it could not write, leave a file whose every row is whole (the
# rows in the file equal the rows it reports on disk, each with the
# header's column count), put the counts in its JSON report and exit 4.
# Needs root to mount the tmpfs: skipped (77) with the reason otherwise.
set -uo pipefail
BUILD=$1
SRC=$2
if [ "$(id -u)" -ne 0 ]; then echo "SKIP: needs root to mount a small tmpfs"; exit 77; fi
OUT=$(mktemp -d)
DISK="$OUT/disk"
mkdir -p "$DISK"
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill -INT "$p" 2>/dev/null; done
  wait 2>/dev/null
  umount "$DISK" 2>/dev/null
  rm -rf "$OUT"
}
trap cleanup EXIT
if ! why=$(mount -t tmpfs -o size=96k tmpfs "$DISK" 2>&1); then echo "SKIP: mount tmpfs: $why"; exit 77; fi
fail() { echo "FAIL: $*"; tail -5 "$OUT"/*.err 2>/dev/null; exit 1; }
source "$SRC/tests/integration/rig_lib.sh"
PART="it_fulldisk_$$_$RANDOM"
BASE=$((45000 + 3 * ($$ % 300)))

rig_fc $((BASE + 1))
rig_server "$BASE" "$PART" --latency-log "$DISK/latency_log.csv" --report-json "$OUT/hil_server.json"
"$BUILD/rt_sim/xvert_rt_sim" --mode hitl --controller INDI --gains "$RIG_GAINS" --duration 8 --partition "$PART" \
  --wait-readers 1 --quiet --truth-csv "$DISK/truth.csv" --report-json "$OUT/rt_sim.json" \
  >"$OUT/rt_sim.txt" 2>"$OUT/rt_sim.err"
rc_sim=$?
sleep 0.5
kill -INT "$SERVER"
wait "$SERVER"
rc_server=$?
cat "$OUT/rt_sim.txt" | grep -E "ground-truth CSV|steps" ; grep "latency log" "$OUT/hil_server.txt"
grep -h "BEING LOST" "$OUT/rt_sim.err" "$OUT/hil_server.err"
[ "$rc_sim" -eq 4 ] || fail "rt_sim exited $rc_sim, not 4 (rows lost)"
[ "$rc_server" -eq 4 ] || fail "hil_server exited $rc_server, not 4 (rows lost)"
[ "$(grep -c 'ground-truth CSV: ROWS ARE BEING LOST' "$OUT/rt_sim.err")" -eq 1 ] || fail "rt_sim did not say it once, live"
[ "$(grep -c 'latency log: ROWS ARE BEING LOST' "$OUT/hil_server.err")" -eq 1 ] || fail "hil_server did not say it once, live"
read -r t_rows t_bad <<<"$(rows_in "$DISK" truth.csv)"
read -r l_rows l_bad <<<"$(rows_in "$DISK" latency_log.csv)"
R="$OUT/rt_sim.json" H="$OUT/hil_server.json"
echo "truth: file $t_rows rows ($t_bad torn); report written $(field "$R" '["truth_rows_written"]'), on disk $(field "$R" '["truth_rows_on_disk"]'), lost $(field "$R" '["truth_rows_lost"]') of $(field "$R" '["steps"]') steps"
echo "latency log: file $l_rows rows ($l_bad torn); report on disk $(field "$H" '["log_rows_on_disk"]'), lost $(field "$H" '["log_write_lost"]') of $(field "$H" '["frames_sent"]') frames"
[ "$t_bad" -eq 0 ] && [ "$l_bad" -eq 0 ] || fail "a torn row in a file"
[ "$t_rows" -eq "$(field "$R" '["truth_rows_on_disk"]')" ] || fail "truth rows in the file differ from the report"
[ "$l_rows" -eq "$(field "$H" '["log_rows_on_disk"]')" ] || fail "latency-log rows in the file differ from the report"
[ "$(field "$R" '["truth_rows_lost"]')" -gt 0 ] || fail "the disk was full but rt_sim lost no row?"
[ "$(field "$H" '["log_write_lost"]')" -gt 0 ] || fail "the disk was full but the server lost no row?"
# Every step's row is in the file, counted lost to a failed write, or
# counted dropped before it (the publisher queue, under load).
[ $(( $(field "$R" '["truth_rows_written"]') + $(field "$R" '["truth_rows_lost"]') + $(field "$R" '["states_dropped"]') )) \
  -eq "$(field "$R" '["steps"]')" ] || fail "truth rows written + lost + dropped != steps"
[ "$(field "$R" '["rows_lost"]')" = True ] && [ "$(field "$H" '["rows_lost"]')" = True ] || fail "rows_lost not in the JSON"
echo "PASS: a full disk is said live, counted row by row, leaves whole rows only and fails both runs"
