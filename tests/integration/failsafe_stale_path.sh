#!/usr/bin/env bash
# The failsafe where the plant is: a real-time HITL loop (rt_sim, hil_server,
# FC emulator) with --failsafe hover, whose server is first stopped
# (SIGSTOP, 2 s) and later killed (SIGKILL) and restarted 3 s afterwards.
# rt_sim must say each time, live, that the command path is stale and that
# it is back; count the episodes; time them (the longest covers the kill,
# its restart and its rediscovery); pin the restarted server's writer in
# the dead one's place (exactly one change); and refuse nothing of the real
# servers. Real time on a noisy machine: spontaneous stale episodes (two
# periods without a command) may add to the count, so it is a lower bound;
# the durations have a margin of a second above and a tenth below.
set -uo pipefail
BUILD=$1
SRC=$2
source "$SRC/tests/integration/rig_lib.sh"
rig_temp  # OUT, PIDS and their cleanup
fail() { echo "FAIL: $*"; cat "$OUT/rt_sim.err" 2>/dev/null | tail -20; exit 1; }
PART="it_failsafe_$$_$RANDOM"
BASE=$((46000 + 3 * ($$ % 300)))

rig_fc $((BASE + 1))
N=0
server() {
  N=$((N + 1))
  rig_server "$BASE" "$PART" --no-shm --report-json "$OUT/server$N.json"
}
server
# UDP only: in one run of about twenty with shared memory, rt_sim aborted
# (exit 134) just after the server's SIGKILL, not reproduced since; Fast
# DDS's shared-memory segments of a killed peer are the suspect (an abort
# on a dead owner's mutex was seen in the lab tests). Not root-caused; this
# test is about the failsafe.
"$BUILD/rt_sim/xvert_rt_sim" --mode hitl --no-shm --controller INDI --gains "$RIG_GAINS" --duration 20 --partition "$PART" \
  --wait-readers 1 --failsafe hover --stale-after-periods 2 --quiet --report-json "$OUT/rt_sim.json" \
  >"$OUT/rt_sim.txt" 2>"$OUT/rt_sim.err" &
SIM=$!
sleep 5
kill -STOP "$SERVER"
sleep 2
kill -CONT "$SERVER"
sleep 3
kill -KILL "$SERVER"
wait "$SERVER" 2>/dev/null
sleep 3
server
wait "$SIM"
rc=$?
sleep 0.3
kill -INT "$SERVER"
wait "$SERVER"
cat "$OUT/rt_sim.txt"
grep -E 'STALE|back|REFUSED' "$OUT/rt_sim.err" | head -20
[ "$rc" -eq 0 ] || fail "rt_sim exited $rc"
R="$OUT/rt_sim.json"
events=$(field "$R" '["failsafe"]["stale_events"]')
longest=$(field "$R" '["failsafe"]["longest_ms"]')
periods=$(field "$R" '["failsafe"]["stale_periods"]')
changes=$(field "$R" '["command_writer_changes"]')
refused=$(field "$R" '["commands_refused"]["total"]')
echo "stale events $events, longest $longest ms, stale periods $periods, server writer changes $changes, refused $refused"
[ "$events" -ge 2 ] || fail "expected at least 2 stale episodes (SIGSTOP, SIGKILL), got $events"
# At most: stopped 2 s, then the 3 s it runs, dead 3 s, and the new
# server's start-up (DDS Security's handshake), a few seconds under load:
# where the stopped server does not get going again within its 3 s (seen
# at a load of 12 on 2 cores) the two episodes are one.
/usr/bin/python3 -c "import sys; l=float(sys.argv[1]); sys.exit(0 if 2900 <= l <= 12000 else 1)" "$longest" ||
  fail "the longest stale episode ($longest ms) should cover the 3 s restart"
# 2 s stopped + 3 s dead, 200 periods a second, less a tenth for timing.
[ "$periods" -ge 900 ] || fail "only $periods periods stale for 5 s of a silent server"
[ "$changes" -eq 1 ] || fail "expected the restarted server pinned once, got $changes changes"
[ "$refused" -eq 0 ] || fail "$refused commands of the real servers refused"
grep -q 'COMMAND PATH STALE' "$OUT/rt_sim.err" || fail "no live stale message"
grep -q 'command path back' "$OUT/rt_sim.err" || fail "no live message when the path came back"
[ "$(field "$R" '["failsafe"]["action"]')" = hover ] || fail "the failsafe's action is not in the report"
# The restarted server joined the run where it was: no frame before it is
# counted missed (a gap of the old server's is not the new one's); the gap
# itself is rt_sim's stale periods above.
joined=$(field "$OUT/server2.json" '["joined_at_seq"]')
missed2=$(field "$OUT/server2.json" '["frames_missed"]')
echo "restarted server: joined at frame $joined, missed $missed2"
# The kill made the second stale episode; the new server started 3 s after
# it (less a tenth for timing), on rt_sim's clock of 200 frames a second
# (rt_sim's t = 0 comes after its readers matched, which with DDS Security
# takes a handshake: the script's own clock would not do).
# The kill's episode: it ended at the first "back" line whose longest
# episode so far covers the 3 s restart, and began that long before (the
# STALE lines are rate-limited under load: the one before may come later
# than the episode's start).
kill_t=$(/usr/bin/python3 - "$OUT/rt_sim.err" <<'PY'
import re, sys
for line in open(sys.argv[1]):
    m = re.search(r"t ([0-9.]+) s: command path back \(longest stale episode so far ([0-9]+) ms\)", line)
    if m and int(m.group(2)) >= 2900:
        print(f"{float(m.group(1)) - int(m.group(2)) / 1000:.3f}")
        break
PY
)
[ -n "$kill_t" ] || fail "no stale episode of 2.9 s or more in the live lines (the kill's)"
earliest=$(/usr/bin/python3 -c "import sys; print(int(float(sys.argv[1]) * 200 + 0.9 * 3 * 200))" "$kill_t")
[ "$joined" -ge "$earliest" ] ||
  fail "the restarted server joined at frame $joined, before it was started (the kill's episode began at t $kill_t s: frame $earliest at the earliest)"
# (Counting from seq 0 it would say at least $joined; what it does count
# are the best-effort hop's own gaps while it ran, which load can make
# hundreds on this machine.)
[ "$missed2" -lt $((joined / 2)) ] || fail "the restarted server counts $missed2 frames missed"
echo "PASS: both server outages found stale, timed (longest $longest ms) and survived by the loop"
