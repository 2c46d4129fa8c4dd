# Sourced by the integration tests that start a real-time rig of their own
# (rt_sim, hil_server, the FC emulator) by hand, to stop, kill or starve
# one of its processes: what they would otherwise each write again.
# Expects BUILD and SRC, and OUT before its helpers run.

# rig_temp: makes OUT (a temporary folder) and PIDS (the processes the test
# starts); on exit each of them is continued (the test may have stopped
# it), interrupted and waited for, and OUT is removed. For the tests with
# no cleanup of their own.
rig_temp() {
  OUT=$(mktemp -d)
  PIDS=()
  trap 'for p in "${PIDS[@]}"; do kill -CONT "$p" 2>/dev/null; kill -INT "$p" 2>/dev/null; done; wait 2>/dev/null; rm -rf "$OUT"' EXIT
}

# field FILE EXPR: a value of a JSON report, e.g. field r.json '["failsafe"]["stale_events"]'.
field() { /usr/bin/python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval('d' + sys.argv[2]))" "$@"; }

# rows_in DIR FILE: "ROWS TORN" of DIR/FILE and its rotated copies, counted
# as the soak verdict counts them (scripts/soak_verdict.py, count_rows).
rows_in() {
  /usr/bin/python3 -c "import sys; sys.path.insert(0, sys.argv[1]); from soak_verdict import count_rows; print(*count_rows(sys.argv[2], sys.argv[3]))" \
    "$SRC/scripts" "$1" "$2"
}

RIG_GAINS="$SRC/config/gains/hitl.yaml"

# rig_fc PORT: the INDI emulator on 127.0.0.1:PORT, in the background; FC is its PID.
rig_fc() {
  "$BUILD/controllers/xvert_fc_emulator" --bind 127.0.0.1 --port "$1" --server 127.0.0.1 --controller INDI \
    --gains "$RIG_GAINS" --quiet >>"$OUT/fc.txt" 2>&1 &
  FC=$!
  PIDS+=("$FC")
}

# rig_server PORT PARTITION [options...]: hil_server bound to 127.0.0.1:PORT
# for the emulator at PORT + 1, in the background; SERVER is its PID.
rig_server() {
  local port=$1 part=$2
  shift 2
  "$BUILD/hil_server/xvert_hil_server" --fc "127.0.0.1:$((port + 1))" --bind "127.0.0.1:$port" --partition "$part" \
    "$@" --quiet >>"$OUT/hil_server.txt" 2>>"$OUT/hil_server.err" &
  SERVER=$!
  PIDS+=("$SERVER")
}
