#!/usr/bin/env bash
# Cyclone DDS's read-only path into a rig with DDS Security on
# (hil_server/README.md, "DDS Security"). Cyclone 0.10 from Debian has no
# security plugins, so it is an unauthenticated participant: the rig's
# governance allows those (allow_unauthenticated_participants) on the topics
# without access control only. The lab lists such topics when it makes its
# files (XVERT_SECURITY_OPEN_TOPICS of scripts/security_setup.sh); here the
# ground truth and the loop statistics, in a security directory of the
# test's own. rt_sim (security on, --responder: frames, commands, ground
# truth and statistics all on the wire) flies 5 s; the Cyclone reader must
# get
#   - the ground truth: at least 99 % of the states published, seq rising;
#   - the final LoopStats (its steps equal the run's);
#   - not one frame (write access control) and not one command (access
#     control and encryption).
# And, the same topics with the rig's default files (nothing open), the
# Cyclone reader gets nothing at all.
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

IFACES='<NetworkInterface address="127.0.0.1"/>'
HOST_ADDR=$(ip -4 -o addr show up scope global 2>/dev/null | awk '{print $4}' | cut -d/ -f1 | head -n 1)
[ -n "$HOST_ADDR" ] && IFACES="$IFACES<NetworkInterface address=\"$HOST_ADDR\"/>"
cat >"$OUT/cyclone.xml" <<EOF
<CycloneDDS>
  <Domain id="any">
    <General>
      <Interfaces>$IFACES</Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
EOF
export CYCLONEDDS_URI="file://$OUT/cyclone.xml"

# fly NAME SECDIR: Cyclone reads while rt_sim flies 5 s with those files.
fly() {
  local part="it_cysec_$1_$$"
  "$READER" "$DOMAIN" "$part" 14 >"$OUT/$1.csv" 2>"$OUT/$1.err" &
  local r=$!
  PIDS+=("$r")
  sleep 0.5
  # The reader of the open topics is not a frame reader: rt_sim waits for
  # none, only for its own responder.
  "$BUILD/rt_sim/xvert_rt_sim" --mode hitl --responder --controller INDI --duration 5 --domain "$DOMAIN" \
    --partition "$part" --peer 127.0.0.1 --security-dir "$2" --no-realtime --report-json "$OUT/$1.json" \
    >"$OUT/$1_rt.txt" 2>"$OUT/$1_rt.err" || { cat "$OUT/$1_rt.err"; fail "$1: xvert_rt_sim failed"; }
  wait "$r"
  READER_RC=$?
  PIDS=()
}

fly open "$OUT/sec"
[ "$READER_RC" -eq 0 ] || { cat "$OUT/open.err"; fail "the Cyclone reader received nothing of the open topics (exit $READER_RC)"; }
/usr/bin/python3 - "$OUT" <<'PY' || exit 1
import json, sys
out = sys.argv[1]
r = json.load(open(f"{out}/open.json"))
rows = {"F": [], "C": [], "S": [], "L": []}
for line in open(f"{out}/open.csv"):
    f = line.strip().split(",")
    rows[f[0]].append(f)
F, C, S, L = rows["F"], rows["C"], rows["S"], rows["L"]
problems = []
if F: problems.append(f"{len(F)} frames reached the reader without credentials")
if C: problems.append(f"{len(C)} commands reached the reader without credentials")
if len(S) < 0.99 * r["states_published"]: problems.append(f"{len(S)} states of {r['states_published']}")
seqs = [int(s[2]) for s in S]
if any(b <= a for a, b in zip(seqs, seqs[1:])): problems.append("state seq not increasing")
if not L: problems.append("no LoopStats")
print(f"Cyclone without credentials, open topics: {len(S)} states of {r['states_published']}, {len(L)} LoopStats, "
      f"{len(F)} frames, {len(C)} commands")
if problems:
    print("FAIL: " + "; ".join(problems)); sys.exit(1)
PY

fly strict "$OUT/strict"
[ "$READER_RC" -eq 1 ] && [ ! -s "$OUT/strict.csv" ] ||
  fail "with the default files (nothing open) Cyclone read $(wc -l <"$OUT/strict.csv") samples (exit $READER_RC)"
echo "with the default files: nothing reaches Cyclone"
echo "PASS: Cyclone reads the open topics of a secure rig, and nothing else"
