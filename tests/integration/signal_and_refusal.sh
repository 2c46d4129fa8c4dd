#!/usr/bin/env bash
# 1. SIGINT ends a run cleanly: exit 0, the report says "interrupted", the
#    JSON report is written, and the ground-truth log holds exactly the steps
#    the report counts (nothing queued is lost).
# 2. A bad DDS partition (a wildcard, empty, whitespace, too long; on the
#    command line or in the rig file) is refused by every process that takes
#    one (rt_sim, hil_server, the monitor, listen, dds_ping): exit status 2
#    and one line on stderr naming the value, before any DDS traffic.
# 3. A run refused SCHED_FIFO and mlockall (an unprivileged user) says so on
#    one line, carries on as SCHED_OTHER, and its report marks it as not
#    real-time. Part 3 needs root (to become another user) and setpriv.
set -uo pipefail
BUILD=$1
SIM="$BUILD/rt_sim/xvert_rt_sim"
OUT=$(mktemp -d)
chmod 777 "$OUT"
trap 'rm -rf "$OUT"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$SIM" --mode sil --duration 60 --partition "it_sig_$$" --quiet --truth-csv "$OUT/truth.csv" \
  --report-json "$OUT/sig.json" >"$OUT/sig.txt" 2>"$OUT/sig.err" &
PID=$!
# SIGINT 2 s after the loop started (its start-up, DDS Security's
# handshake included, takes a variable time on a loaded machine): the
# first ground-truth row is on disk once the first step ran.
for _ in $(seq 600); do
  [ "$(wc -l <"$OUT/truth.csv" 2>/dev/null || echo 0)" -ge 2 ] && break
  kill -0 "$PID" 2>/dev/null || break
  sleep 0.1
done
sleep 2
kill -INT "$PID"
wait "$PID"; rc=$?
cat "$OUT/sig.txt"
[ "$rc" -eq 0 ] || fail "exit $rc after SIGINT: $(cat "$OUT/sig.err")"
grep -q '"interrupted": true' "$OUT/sig.json" || fail "report not marked interrupted"
steps=$(sed -n 's/^  "steps": \([0-9]*\),$/\1/p' "$OUT/sig.json")
rows=$(($(wc -l <"$OUT/truth.csv") - 1))
[ -n "$steps" ] && [ "$steps" -gt 200 ] && [ "$steps" -lt 12000 ] || fail "implausible step count '$steps' 2 s after the first step"
[ "$rows" -eq "$steps" ] || fail "ground truth has $rows rows for $steps steps"
echo "PASS: SIGINT after $steps steps, $rows ground-truth rows, report written"

# 2. Bad partitions.
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
refuse() {  # WHAT EXPECTED-TEXT COMMAND...: exit 2 and exactly one stderr line holding the text
  local what=$1 text=$2 rc
  shift 2
  timeout 30 "$@" >"$OUT/refuse.out" 2>"$OUT/refuse.err"
  rc=$?
  [ "$rc" -eq 2 ] || fail "$what: exit status $rc, expected 2: $(head -c 300 "$OUT/refuse.err")"
  [ "$(wc -l <"$OUT/refuse.err")" -eq 1 ] || fail "$what: expected one line on stderr, got: $(head -c 400 "$OUT/refuse.err")"
  grep -qF -- "$text" "$OUT/refuse.err" || fail "$what: the error does not say \"$text\": $(cat "$OUT/refuse.err")"
}
long=$(printf 'p%.0s' $(seq 65))
n=0
for app in "rt_sim/xvert_rt_sim --mode sil --duration 1 --quiet" "hil_server/xvert_hil_server --duration 1 --quiet" \
           "hil_server/xvert_hil_monitor --duration 1" "hil_server/xvert_listen --topic frames --duration 1" \
           "hil_server/xvert_dds_ping --duration 1"; do
  read -r -a cmd <<<"$app"
  cmd[0]="$BUILD/${cmd[0]}"
  [ -x "${cmd[0]}" ] || fail "${cmd[0]} not built"
  name=$(basename "${cmd[0]}")
  refuse "$name --partition 'rig*'" "'rig*' contains '*'" "${cmd[@]}" --partition 'rig*'
  refuse "$name --partition 'rig?'" "'rig?' contains '?'" "${cmd[@]}" --partition 'rig?'
  refuse "$name --partition ''" "'' is empty" "${cmd[@]}" --partition ''
  refuse "$name --partition 'rig 0'" "'rig 0' contains whitespace" "${cmd[@]}" --partition 'rig 0'
  refuse "$name --partition <65 bytes>" "at most 64" "${cmd[@]}" --partition "$long"
  n=$((n + 5))
done
# From the rig file: the error names the file.
sed -e 's/^\( *partition:\) *[^ ]*/\1 "rig[0]"/' -e "s|^\( *qos_file:\) *[^ ]*|\1 $SRC/config/dds/xvert_qos.xml|" \
  "$SRC/config/rig.yaml" >"$OUT/rig_bad_partition.yaml"
grep -q 'partition: "rig\[0\]"' "$OUT/rig_bad_partition.yaml" || fail "could not write a rig file with a bad partition"
for app in rt_sim/xvert_rt_sim hil_server/xvert_hil_server hil_server/xvert_hil_monitor; do
  extra=()
  [ "$app" = rt_sim/xvert_rt_sim ] && extra=(--mode sil --duration 1 --quiet)
  [ "$app" = hil_server/xvert_hil_server ] && extra=(--duration 1 --quiet)
  [ "$app" = hil_server/xvert_hil_monitor ] && extra=(--duration 1)
  refuse "$(basename "$app") --rig (partition rig[0])" "rig_bad_partition.yaml: DDS partition 'rig[0]' contains '['" \
    "$BUILD/$app" --rig "$OUT/rig_bad_partition.yaml" "${extra[@]}"
  n=$((n + 1))
done
echo "PASS: $n bad partitions refused with one line and exit status 2 (rt_sim, hil_server, monitor, listen, dds_ping)"

if [ "$(id -u)" -ne 0 ] || ! command -v setpriv >/dev/null; then
  echo "SKIP (part 3): needs root and setpriv to run as an unprivileged user"
  exit 77
fi
# The unprivileged user may not be able to read the checkout or the build
# tree (a private home, a umask of 077): it runs a copy of the binary and of
# config/ in the world-readable $OUT, wherever the checkout lives.
SRC=$2
cp "$SIM" "$OUT/xvert_rt_sim"
cp -r "$SRC/config" "$OUT/config"
chmod -R a+rX "$OUT"
# Without DDS Security: the rig's private keys are root's alone (mode 600),
# as they should be, and this part is about what the system refuses.
setpriv --reuid=65534 --regid=65534 --clear-groups "$OUT/xvert_rt_sim" --mode sil --duration 1 --no-security \
  --partition "it_nobody_$$" --rig "$OUT/config/rig.yaml" --vehicle "$OUT/config/xvert.yaml" \
  --gains "$OUT/config/gains/sim.yaml" --maneuver "$OUT/config/maneuver_benchmark.yaml" \
  --quiet --report-json "$OUT/nobody.json" >"$OUT/nobody.txt" 2>"$OUT/nobody.err"
rc=$?
cat "$OUT/nobody.txt" "$OUT/nobody.err"
[ "$rc" -eq 0 ] || fail "unprivileged run exited $rc"
grep -q 'NO (not a real-time run)' "$OUT/nobody.txt" || fail "report does not mark the run as not real-time"
grep -q '"realtime": false' "$OUT/nobody.json" || fail "JSON does not mark the run as not real-time"
[ "$(grep -c 'not real-time:' "$OUT/nobody.err")" -eq 1 ] || fail "expected one 'not real-time:' line on stderr"
echo "PASS: refused real-time is reported and the run completes"
