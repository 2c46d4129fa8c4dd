#!/usr/bin/env bash
# A stranger simulator (tests/tools/command_intruder.cpp --write frames)
# publishes sensor frames of its own at 200 Hz in the rig's partition, for
# the real hil_server (with the FC emulator behind it) to answer. With DDS
# Security (the rig's default; hil_server/README.md, "DDS Security"):
#   1. a stranger without credentials: the server takes none of its frames
#      (frames_taken 0, nothing sent to the FC, no command published);
#   2. a stranger with the monitor's credentials: its frame writer is
#      refused where it is made ("denied", exit 3);
# and, so that the test could fail, the control:
#   3. the same stranger as 1 against a server with --no-security: the
#      server takes its frames and sends them to the FC.
set -uo pipefail
BUILD=$1
SRC=$2
OUT=$(mktemp -d)
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill -INT "$p" 2>/dev/null; done
  wait 2>/dev/null
  rm -rf "$OUT"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }
INTRUDER="$BUILD/tests/xvert_test_intruder"
SECDIR="${XVERT_SECURITY_DIR:-$SRC/build/security}"
[ -f "$SECDIR/monitor.pem" ] || { echo "SKIP: no DDS Security files in $SECDIR (scripts/security_setup.sh)"; exit 77; }
source "$SRC/tests/integration/rig_lib.sh"
PORT=$((47000 + $$ % 500 * 2))
rig_fc $((PORT + 1))

# run NAME SERVER-OPTIONS...: the server for 12 s beside an 8 s stranger
# that starts once the server is up (discovery takes seconds on a loaded
# host); its report in $OUT/NAME.json.
run() {
  local name=$1
  shift
  local part="it_strframes_${name}_$$"
  rig_server "$PORT" "$part" --duration 12 --report-json "$OUT/$name.json" "$@"
  local server=$SERVER
  sleep 1.5
  "$INTRUDER" --partition "$part" --write frames --duration 8 >"$OUT/$name.txt" 2>"$OUT/$name.err"
  wait "$server"
  [ -s "$OUT/$name.json" ] || { cat "$OUT/hil_server.err"; fail "$name: the server wrote no report"; }
  n=$(sed -n 's/^frames 0 written \([0-9]*\)$/\1/p' "$OUT/$name.txt")
  [ -n "$n" ] && [ "$n" -gt 800 ] || { cat "$OUT/$name.txt"; fail "$name: the stranger wrote ${n:-no} frames"; }
  taken=$(field "$OUT/$name.json" '["frames_taken"]')
  sent=$(field "$OUT/$name.json" '["frames_sent"]')
  published=$(field "$OUT/$name.json" '["commands_published"]')
  echo "$name: the stranger wrote $n frames; the server took $taken, sent $sent to the FC, published $published commands"
}

run secure
[ "$taken" -eq 0 ] && [ "$sent" -eq 0 ] && [ "$published" -eq 0 ] ||
  fail "the secure server took $taken frames of a stranger without credentials"

part="it_strframes_monitor_$$"
timeout 60 "$INTRUDER" --partition "$part" --write frames --duration 1 --security-dir "$SECDIR" --role monitor >"$OUT/monitor.txt" 2>"$OUT/monitor.err"
rc=$?
[ "$rc" -eq 3 ] && grep -q 'denied: xvert_sensor_frame$' "$OUT/monitor.txt" ||
  { cat "$OUT/monitor.txt"; fail "a frame writer with the monitor's credentials was not refused (exit $rc)"; }
echo "monitor credentials: $(grep -o 'denied: .*' "$OUT/monitor.txt")"

run open --no-security
[ "$taken" -gt 100 ] && [ "$sent" -gt 100 ] ||
  fail "control: the server without security took $taken frames and sent $sent: the stranger never reached it"
echo "PASS: a stranger's frames are answered only by a server without security"
