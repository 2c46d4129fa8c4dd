#!/usr/bin/env bash
# What a reader without credentials gets from a rig with DDS Security on
# (hil_server/README.md, "DDS Security"): Cyclone DDS 0.10 from Debian has
# no security plugins, so it is an unauthenticated participant.
#   1. the rig's default files: Cyclone gets nothing at all;
#   2. files with the ground truth and the loop statistics left without
#      access control (XVERT_SECURITY_OPEN_TOPICS of
#      scripts/security_setup.sh): never a frame or a command; the states
#      and statistics only where Fast DDS honours
#      allow_unauthenticated_participants (Fast DDS 2.10 on; Debian's 2.9.1
#      does not, and then nothing arrives either: said, not failed);
#   3. the control, so that 1 could fail: the same reader and rig with
#      --no-security receive the frames.
# So Cyclone's read path into this rig is a rig run with --no-security
# (interop.cyclone_reads_fast_dds).
set -uo pipefail
BUILD=$1
SRC=$2
READER=$3
[ -x "$BUILD/rt_sim/xvert_rt_sim" ] || { echo "SKIP: $BUILD/rt_sim/xvert_rt_sim is not built"; exit 77; }
[ -x "$READER" ] || { echo "SKIP: $READER is not built"; exit 77; }
command -v openssl >/dev/null || { echo "SKIP: no openssl to make the security files"; exit 77; }
OUT=$(mktemp -d)
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill -INT "$p" 2>/dev/null; done
  for p in "${PIDS[@]}"; do wait "$p" 2>/dev/null; done
  rm -rf "$OUT"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }
DOMAIN=18
XVERT_SECURITY_OPEN_TOPICS="xvert_vehicle_state xvert_loop_stats" bash "$SRC/scripts/security_setup.sh" "$OUT/sec" \
  2>"$OUT/setup.err" || { cat "$OUT/setup.err"; fail "security_setup.sh"; }
bash "$SRC/scripts/security_setup.sh" "$OUT/strict" 2>"$OUT/setup2.err" || { cat "$OUT/setup2.err"; fail "security_setup.sh"; }

source "$SRC/tests/interop/cyclone_config.sh"
cyclone_config "$OUT"

# fly NAME SECDIR: Cyclone reads while rt_sim flies 5 s with those files.
fly() {
  local part="it_cysec_$1_$$"
  "$READER" "$DOMAIN" "$part" 14 >"$OUT/$1.csv" 2>"$OUT/$1.err" &
  local r=$!
  PIDS+=("$r")
  sleep 0.5
  # rt_sim waits for no reader (with security Cyclone matches none), only
  # for its own responder; the reader outlasts the flight.
  "$BUILD/rt_sim/xvert_rt_sim" --mode hitl --responder --controller INDI --duration 5 --domain "$DOMAIN" \
    --partition "$part" --peer 127.0.0.1 $([ -n "$2" ] && echo "--security-dir $2" || echo --no-security) \
    --no-realtime --report-json "$OUT/$1.json" \
    >"$OUT/$1_rt.txt" 2>"$OUT/$1_rt.err" || { cat "$OUT/$1_rt.err"; fail "$1: xvert_rt_sim failed"; }
  wait "$r"
  READER_RC=$?
  PIDS=()
}

fly strict "$OUT/strict"
[ "$READER_RC" -eq 1 ] && [ ! -s "$OUT/strict.csv" ] ||
  fail "with the default files Cyclone read $(wc -l <"$OUT/strict.csv") samples (exit $READER_RC)"
echo "1. the rig's default files: nothing reaches Cyclone"

fly open "$OUT/sec"
/usr/bin/python3 - "$OUT" <<'PY' || exit 1
import json, sys
out = sys.argv[1]
r = json.load(open(f"{out}/open.json"))
rows = {"F": [], "C": [], "S": [], "L": []}
for line in open(f"{out}/open.csv"):
    f = line.strip().split(",")
    rows[f[0]].append(f)
F, C, S, L = rows["F"], rows["C"], rows["S"], rows["L"]
if F or C:
    print(f"FAIL: {len(F)} frames and {len(C)} commands reached a reader without credentials"); sys.exit(1)
if S or L:
    if len(S) < 0.99 * r["states_published"] or not L:
        print(f"FAIL: the open topics came only in part: {len(S)} states of {r['states_published']}, {len(L)} LoopStats")
        sys.exit(1)
    print(f"2. open topics: {len(S)} states of {r['states_published']} and {len(L)} LoopStats, no frame, no command")
else:
    print("2. open topics: nothing reaches Cyclone either (NOTE: this Fast DDS does not honour "
          "allow_unauthenticated_participants; no frame, no command)")
PY

fly control ""
[ "$READER_RC" -eq 0 ] && grep -q '^F,' "$OUT/control.csv" ||
  { cat "$OUT/control.err"; fail "control: without security Cyclone received no frame (exit $READER_RC)"; }
echo "3. control, --no-security: Cyclone received $(grep -c '^F,' "$OUT/control.csv") frames"
echo "PASS: a reader without credentials gets no frame and no command from a secure rig"
