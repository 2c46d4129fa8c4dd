#!/usr/bin/env bash
# The server's missing-reply policy acts at the frame whose reply is due
# late, not at the loss threshold: a real-time HITL loop with --policy hover
# whose FC emulator is stopped (SIGSTOP) for 1 s. From the first frame
# without a reply, the server sends its fallback (COMMAND_FAILSAFE) one
# period after each frame, so that rt_sim gets a new command every period:
# its command path never goes stale for long: the longest episode stays
# under 90 ms (at the loss threshold it would last 100 ms and more; a noisy
# machine's own stalls stay below), and about one fallback per frame of the
# stop is sent (at least 150 of its 200; at most one per late or lost frame).
set -uo pipefail
BUILD=$1
SRC=$2
source "$SRC/tests/integration/rig_lib.sh"
rig_temp  # OUT, PIDS and their cleanup
fail() { echo "FAIL: $*"; exit 1; }
PART="it_policy_$$_$RANDOM"
BASE=$((44000 + 3 * ($$ % 300)))
rig_fc $((BASE + 1))
rig_server "$BASE" "$PART" --policy hover --report-json "$OUT/hil_server.json"
"$BUILD/rt_sim/xvert_rt_sim" --mode hitl --controller INDI --gains "$RIG_GAINS" --duration 8 --partition "$PART" \
  --wait-readers 1 --quiet --report-json "$OUT/rt_sim.json" >"$OUT/rt_sim.txt" 2>"$OUT/rt_sim.err" &
SIM=$!
sleep 4
kill -STOP "$FC"
sleep 1
kill -CONT "$FC"
wait "$SIM"
rc=$?
sleep 0.3
kill -INT "$SERVER"
wait "$SERVER"
[ "$rc" -eq 0 ] || { cat "$OUT/rt_sim.err" | tail; fail "rt_sim exited $rc"; }
H="$OUT/hil_server.json" R="$OUT/rt_sim.json"
fs=$(field "$H" '["failsafe_commands"]')
longest=$(field "$R" '["failsafe"]["longest_ms"]')
echo "server fallbacks $fs; rt_sim stale events $(field "$R" '["failsafe"]["stale_events"]'), longest $longest ms"
[ "$fs" -ge 150 ] || fail "only $fs fallback commands for a 1 s stop of the FC (200 frames)"
# One fallback per frame still unanswered at its late deadline: never more
# than the frames that were late or lost, never fewer than the lost ones
# (a reply that comes just after the deadline may be taken before the scan).
late=$(field "$H" '["late"]') lost=$(field "$H" '["lost"]')
echo "server: late $late, lost $lost"
[ "$fs" -ge "$lost" ] && [ "$fs" -le $((late + lost)) ] || fail "$fs fallbacks for $late late and $lost lost frames"
/usr/bin/python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) < 90 else 1)" "$longest" ||
  fail "the command path was stale for $longest ms: the fallback came at the loss threshold, not a period late"
echo "PASS: the fallback follows each unanswered frame a period later"
