#!/usr/bin/env bash
# A stranger on the rig's DDS domain (tests/tools/command_intruder.cpp)
# reads the public frames and answers each with a command of its own, as a
# server would: a plausible full roll, NaN, out of range. rt_sim refuses
# every one of them (foreign_writer: not the server's writer) and the plant
# flies exactly as without the stranger: the lockstep loop through the real
# hil_server and FC emulator is deterministic, so the ground truth must be
# bit-identical to the same run alone. Three strangers:
#   1. in the rig's partition (plausible roll)
#   2. in partition '*' (NaN), which matches every partition
#   3. from another network namespace over UDP only (out of range; root)
# Each stranger's written count bounds what rt_sim reports it refused.
#
# Two layers, one run each (the third argument):
#   secure (default)  the rig's DDS Security (hil_server/README.md, "DDS
#                     Security"): the strangers have no credentials, so they
#                     get no frames either; they write commands blind, every
#                     5 ms. The command topic is access-controlled and
#                     encrypted, so their command writers are not even
#                     matched: rt_sim receives only the server's commands
#                     and refuses none (a command of theirs that reached it
#                     would be refused and counted: the count tells);
#                     and a fourth stranger with the monitor's real
#                     credentials cannot make a command writer at all
#                     ("denied", exit 3).
#   open              --no-security: the strangers' commands reach rt_sim
#                     and its command gate refuses each one (foreign_writer).
set -uo pipefail
BUILD=$1
SRC=$2
LAYER=${3:-secure}
case "$LAYER" in
  secure) SEC=() BLIND=(--blind) ;;
  open) SEC=(--no-security) BLIND=() ;;
  *) echo "usage: $0 BUILD SRC [secure|open]"; exit 2 ;;
esac
OUT=$(mktemp -d)
NS="" VH=""
INTRUDERS=()
cleanup() {
  for p in "${INTRUDERS[@]}"; do kill -INT "$p" 2>/dev/null; done
  wait 2>/dev/null
  [ -n "$NS" ] && ip netns del "$NS" 2>/dev/null
  [ -n "$VH" ] && ip link del "$VH" 2>/dev/null
  rm -rf "$OUT"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }
INTRUDER="$BUILD/tests/xvert_test_intruder"
source "$SRC/tests/integration/rig_lib.sh"

loop() {  # out-dir partition frame-readers
  bash "$SRC/scripts/hitl_loop.sh" --build "$BUILD" --mode lockstep --controller INDI --duration 8 --seed 3 \
    --partition "$2" --wait-readers "$3" --out "$OUT/$1" --quiet "${SEC[@]}" >"$OUT/$1.txt" 2>&1 ||
    { cat "$OUT/$1.txt"; fail "the $1 loop failed"; }
}
written() { sed -n 's/^frames \([0-9]*\) written \([0-9]*\)$/\2/p' "$1"; }

loop alone "it_stranger_alone_$$" 1
rows=$(($(wc -l <"$OUT/alone/truth.csv") - 1))
[ "$rows" -eq 1600 ] || fail "expected 1600 steps of ground truth alone, got $rows"

PART="it_stranger_$$"
if [ "$LAYER" = secure ]; then
  SECDIR="${XVERT_SECURITY_DIR:-$SRC/build/security}"
  timeout 60 "$INTRUDER" --partition "$PART" --duration 1 --security-dir "$SECDIR" --role monitor >"$OUT/monitor.txt" 2>&1
  rc=$?
  [ "$rc" -eq 3 ] && grep -q 'denied: xvert_actuator_command$' "$OUT/monitor.txt" ||
    { cat "$OUT/monitor.txt"; fail "a command writer with the monitor's credentials was not refused (exit $rc)"; }
  echo "monitor credentials: $(grep -o 'denied: .*' "$OUT/monitor.txt")"
fi
"$INTRUDER" --partition "$PART" --values roll --duration 60 "${BLIND[@]}" >"$OUT/roll.txt" 2>&1 &
INTRUDERS+=($!)
"$INTRUDER" --partition '*' --values nan --duration 60 "${BLIND[@]}" >"$OUT/nan.txt" 2>&1 &
INTRUDERS+=($!)
if [ "$(id -u)" -eq 0 ] && ip netns add "xvst$$" 2>/dev/null; then
  NS="xvst$$" VH="xvsh$$"
  ip link add "$VH" type veth peer name "xvsf$$" && ip link set "xvsf$$" netns "$NS" || fail "veth"
  ip addr add 10.213.9.1/24 dev "$VH" && ip link set "$VH" up || fail "veth address"
  ip -n "$NS" addr add 10.213.9.2/24 dev "xvsf$$" && ip -n "$NS" link set "xvsf$$" up && ip -n "$NS" link set lo up ||
    fail "veth address in the namespace"
  ip netns exec "$NS" "$INTRUDER" --partition "$PART" --values range --udp-only --peer 10.213.9.1 --duration 60 "${BLIND[@]}" \
    >"$OUT/range.txt" 2>&1 &
  INTRUDERS+=($!)
else
  echo "NOTE: not root or no network namespaces: the stranger from another namespace is left out"
fi
# rt_sim starts once the server and every stranger read its frames; with
# security the strangers read none: the server alone, the strangers
# writing all along.
if [ "$LAYER" = secure ]; then
  sleep 2
  loop attacked "$PART" 1
else
  loop attacked "$PART" $((1 + ${#INTRUDERS[@]}))
fi
for p in "${INTRUDERS[@]}"; do kill -INT "$p" 2>/dev/null; done
wait 2>/dev/null
INTRUDERS=()

total=0
for s in roll nan range; do
  [ -f "$OUT/$s.txt" ] || continue
  n=$(written "$OUT/$s.txt")
  [ -n "$n" ] || { cat "$OUT/$s.txt"; fail "the $s stranger did not report"; }
  [ "$n" -gt 100 ] || { cat "$OUT/$s.txt"; fail "the $s stranger wrote only $n commands: it never really joined"; }
  # (The stranger in partition '*' is left out: it also sees the frames of
  # any other rig on the domain that runs without security.)
  if [ "$LAYER" = secure ] && [ "$s" != nan ]; then
    seen=$(sed -n 's/^frames \([0-9]*\) written [0-9]*$/\1/p' "$OUT/$s.txt")
    [ "$seen" -eq 0 ] || fail "the $s stranger without credentials read $seen frames of a secure rig"
  fi
  echo "stranger $s: $(cat "$OUT/$s.txt")"
  total=$((total + n))
done
R="$OUT/attacked/rt_sim.json"
refused=$(field "$R" '["commands_refused"]["foreign_writer"]')
others=$(field "$R" '["commands_refused"]["total"] - d["commands_refused"]["foreign_writer"]')
received=$(field "$R" '["commands_received"]')
echo "rt_sim's loop received $received commands, refused $refused as foreign_writer (the strangers wrote $total); other reasons $others"
grep 'commands refused' "$OUT/attacked/rt_sim.txt"
[ "$others" -eq 0 ] || fail "commands of the real server were refused"
[ "$(field "$R" '["lockstep_timeouts"]')" -eq 0 ] || fail "lockstep timeouts with the strangers"
# Exactly: every command the loop received was the server's answer to one
# of the 1600 frames (no timeout: each one came) or refused. Not every
# stranger's command reaches the loop (rt_sim's reliable command reader
# keeps the last 8 samples: four writers answering each frame in bursts
# overwrite some before they are taken, and those answering the last frames
# arrive after the loop ended), so the strangers' written count only bounds
# the refusals from above.
[ $((received - refused)) -eq "$rows" ] || fail "received $received - refused $refused != the server's $rows answers"
if [ "$LAYER" = secure ]; then
  # Not matched: not one of the strangers' commands came to the loop.
  [ "$refused" -eq 0 ] && [ "$received" -eq "$rows" ] ||
    fail "with security, $refused strangers' commands reached rt_sim (received $received for $rows frames)"
else
  [ "$refused" -gt 0 ] && [ "$refused" -le "$total" ] || fail "refused $refused of the strangers' $total"
fi
cmp -s "$OUT/alone/truth.csv" "$OUT/attacked/truth.csv" ||
  { first=$(cmp "$OUT/alone/truth.csv" "$OUT/attacked/truth.csv" | sed -n 's/.* line \([0-9]*\)$/\1/p')
    echo "first difference at line $first of truth.csv (header, then one row per step):"
    echo "  alone:    $(sed -n "${first}p" "$OUT/alone/truth.csv" | cut -c1-200)"
    echo "  attacked: $(sed -n "${first}p" "$OUT/attacked/truth.csv" | cut -c1-200)"
    grep -E 'writer|lockstep|refused' "$OUT/attacked/rt_sim.txt" | head -5
    fail "the strangers changed the flight"; }
grep -qi nan "$OUT/attacked/truth.csv" && fail "NaN in the ground truth"
echo "PASS ($LAYER): $rows steps bit-identical with and without the strangers; of their $total commands $refused reached rt_sim and were refused"
