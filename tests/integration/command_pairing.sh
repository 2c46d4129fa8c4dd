#!/usr/bin/env bash
# The first command of a run waits for the server's command writer to pair
# with the simulator's command reader (hil_server/src/command_publisher.hpp).
# A simulator (tests/tools/command_intruder.cpp --write frames) publishes
# frames at 200 Hz to the real hil_server, with the FC emulator behind it,
# and makes its command reader only 1 s after its frames reached the
# server: a simulator whose reader pairs late, as one does through a
# Discovery Server or while DDS Security exchanges its crypto tokens. Without
# DDS Security (the pairing is the point, not the credentials). Asserts:
#   - the server says the run's first command waited, at least 0.5 s;
#   - the simulator got a command for the first frame the server answered
#     (the first answered row of the latency log): none was written before
#     the pairing, where it would have been lost;
#   - no run is counted as unpaired.
set -uo pipefail
BUILD=$1
SRC=$2
INTRUDER="$BUILD/tests/xvert_test_intruder"
for b in "$INTRUDER" "$BUILD/hil_server/xvert_hil_server" "$BUILD/controllers/xvert_fc_emulator"; do
  [ -x "$b" ] || { echo "SKIP: $b is not built"; exit 77; }
done
source "$SRC/tests/integration/rig_lib.sh"
rig_temp
fail() { echo "FAIL: $*"; cat "$OUT/hil_server.err" "$OUT/hil_server.txt"; exit 1; }
PORT=$((48000 + $$ % 500 * 2))
PART="it_pairing_$$"
rig_fc $((PORT + 1))
rig_server "$PORT" "$PART" --no-security --duration 9 --latency-log "$OUT/latency.csv" --report-json "$OUT/server.json"
sleep 1
"$INTRUDER" --partition "$PART" --write frames --read-commands-after 1.0 --duration 5 >"$OUT/sim.txt" 2>"$OUT/sim.err"
wait "$SERVER"
[ -s "$OUT/server.json" ] || fail "the server wrote no report"
cat "$OUT/sim.txt"
read -r got first < <(sed -n 's/^commands \([0-9]*\) first for frame \(-\?[0-9]*\)$/\1 \2/p' "$OUT/sim.txt")
[ -n "${got:-}" ] || fail "the simulator printed no command count"
waited=$(sed -n 's/.*run 4242: the first command waited \([0-9]*\) ms.*/\1/p' "$OUT/hil_server.txt" "$OUT/hil_server.err" | head -1)
echo "server: the first command waited ${waited:-no} ms"
[ -n "$waited" ] && [ "$waited" -ge 500 ] || fail "the first command waited ${waited:-no} ms, not at least 500"
# The first answered frame: the lowest seq of a row that is not a loss.
answered=$(/usr/bin/python3 - "$OUT/latency.csv" <<'PY'
import csv, sys
rows = [r for r in csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith("#"))]
seqs = [int(r["seq"]) for r in rows if r["class"] != "lost" and int(r["run_id"]) == 4242]
print(min(seqs) if seqs else -1)
PY
)
echo "server: first frame answered $answered; simulator: $got commands, the first for frame $first"
[ "$answered" -ge 0 ] || fail "the server answered no frame"
[ "$got" -gt 200 ] || fail "the simulator got $got commands"
[ "$first" = "$answered" ] || fail "the simulator's first command is for frame $first, not the first answered, $answered"
unpaired=$(field "$OUT/server.json" '["unpaired_runs"]')
[ "$unpaired" = 0 ] || fail "$unpaired runs counted as unpaired"
echo "PASS: the run's first command waited $waited ms for the pairing, and reached the simulator"
