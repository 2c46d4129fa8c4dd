#!/usr/bin/env bash
# A second DDS implementation reads the rig's topics: xvert_cyclone_reader
# (Eclipse Cyclone DDS, C types from idlc on idl/xvert_msgs.idl) subscribes
# while the real xvert_rt_sim (Fast DDS, the rig's QoS file, shared memory on
# as on the rig) flies 5 s in HITL mode with its in-process DDS responder,
# so that all of SensorFrame, ActuatorCommand, VehicleState and LoopStats
# are on the wire.
#
# Both on one host without multicast: Cyclone is given unicast peer
# 127.0.0.1 and the host's loopback plus its first global IPv4 address (Fast
# DDS announces the latter, not 127.0.0.1, when the host has one); rt_sim
# gets --peer 127.0.0.1. Cyclone cannot read Fast DDS's shared memory: the
# samples reach it over UDP, which the rig's participants always have.
#
# Asserts, against what rt_sim itself reports and writes (its truth CSV):
#   - frames: at least 99 % of those published, seq strictly increasing
#     from 0, one run_id (rt_sim's), sim_time_s = seq * 5 ms, unit q_ref
#     equal to the hover attitude before take-off, |acc| g at rest and
#     within 0.5 g to 2.5 g until take-off;
#   - ground truth: every VehicleState equal, bit for bit (17 significant
#     digits), to rt_sim's truth CSV row of the same seq: position,
#     attitude, contacts, applied command, command age (doubles after a
#     32-bit field: XCDR1 alignment); its time within 1 ns (the CSV has ms);
#   - commands (an enum field): source COMMAND_FC, frame_seq increasing,
#     tau_t the mean of the two throttles;
#   - LoopStats (reliable, transient local): the last one's steps equal the
#     run's;
#   - partitions: a second Cyclone reader in another partition gets nothing.
#
# Cyclone DDS 0.10 from Debian has no DDS Security plugins: a rig with
# security on (the default) lets it read only topics without access
# control (tests/interop/cyclone_secure.sh). This test is the whole
# interoperability, so rt_sim runs with --no-security.
set -uo pipefail
BUILD=$1
SRC=$2
READER=$3
[ -x "$BUILD/rt_sim/xvert_rt_sim" ] || { echo "SKIP: $BUILD/rt_sim/xvert_rt_sim is not built"; exit 77; }
[ -x "$READER" ] || { echo "SKIP: $READER is not built"; exit 77; }
OUT=$(mktemp -d)
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill -INT "$p" 2>/dev/null; done
  for p in "${PIDS[@]}"; do wait "$p" 2>/dev/null; done
  rm -rf "$OUT"
}
trap cleanup EXIT
DOMAIN=17
PART="it_cyclone_$$"

source "$SRC/tests/interop/cyclone_config.sh"
cyclone_config "$OUT"

"$READER" "$DOMAIN" "$PART" 40 >"$OUT/cyclone.csv" 2>"$OUT/cyclone.err" &
R1=$!
"$READER" "$DOMAIN" "${PART}_other" 12 >"$OUT/other.csv" 2>"$OUT/other.err" &
R2=$!
PIDS+=($R1 $R2)
sleep 0.5
"$BUILD/rt_sim/xvert_rt_sim" --mode hitl --responder --controller INDI --duration 5 --domain "$DOMAIN" \
  --partition "$PART" --peer 127.0.0.1 --no-security --wait-readers 1 --no-realtime --report-json "$OUT/rt_sim.json" \
  --truth-csv "$OUT/truth.csv" >"$OUT/rt_sim.txt" 2>"$OUT/rt_sim.err"
sim_rc=$?
wait "$R1"; r1_rc=$?
wait "$R2"; r2_rc=$?
PIDS=()
cat "$OUT/cyclone.err" "$OUT/other.err"
if [ "$sim_rc" -ne 0 ]; then
  echo "FAIL: xvert_rt_sim exit $sim_rc (no Cyclone reader matched?)"; cat "$OUT/rt_sim.err"; exit 1
fi
[ "$r1_rc" -eq 0 ] || { echo "FAIL: the Cyclone reader received nothing (exit $r1_rc)"; exit 1; }
[ "$r2_rc" -eq 1 ] || { echo "FAIL: the Cyclone reader in another partition exited $r2_rc (1 = received nothing)"; exit 1; }

/usr/bin/python3 - "$OUT" <<'PY'
import csv, json, math, re, sys
out = sys.argv[1]
r = json.load(open(f"{out}/rt_sim.json"))
m = re.search(r"run id (\d+)", open(f"{out}/rt_sim.err").read())
run_id = int(m.group(1)) if m else None
rows = {"F": [], "C": [], "S": [], "L": []}
for line in open(f"{out}/cyclone.csv"):
    f = line.strip().split(",")
    rows[f[0]].append(f)
other = open(f"{out}/other.csv").read()
truth = {int(t["seq"]): t for t in csv.DictReader(open(f"{out}/truth.csv"))}
problems = []
def check(ok, msg):
    if not ok: problems.append(msg)
check(run_id is not None, "no run id in rt_sim's log")
check(other == "", f"the reader in another partition got {len(other.splitlines())} samples")
F, C, S, L = rows["F"], rows["C"], rows["S"], rows["L"]
# Frames.
check(len(F) >= 0.99 * r["frames_published"], f"{len(F)} frames of {r['frames_published']}")
seqs = [int(f[2]) for f in F]
check(seqs and seqs[0] == 0 and all(b > a for a, b in zip(seqs, seqs[1:])), "frame seq not strictly increasing from 0")
check(all(int(f[1]) == run_id for f in F + C + S + L), "a sample with another run_id")
check(all(abs(float(f[3]) - int(f[2]) * 0.005) < 1e-9 for f in F), "frame sim_time_s != seq * 5 ms")
hover = (math.sqrt(0.5), 0.0, math.sqrt(0.5), 0.0)
for f in F:
    q = [float(x) for x in f[10:14]]
    if abs(sum(x * x for x in q) - 1.0) > 1e-6: problems.append(f"frame {f[2]}: q_ref not unit"); break
    if float(f[3]) < 4.9 and any(abs(a - b) > 1e-6 for a, b in zip(q, hover)):
        problems.append(f"frame {f[2]}: q_ref {q} is not the hover attitude before take-off"); break
    # On the ground the specific force is g, then the first throttle steps
    # load the landing gear: SIL peaks at 14.81 m/s^2 (1.51 g) at frame 4,
    # with any constant delay 14.83 to 14.88. Noise (0.05 m/s^2 per axis)
    # and HITL timing move it; 0.5 g to 2.5 g bounds it without grazing it.
    a = math.sqrt(sum(float(x) ** 2 for x in f[5:8]))
    if int(f[2]) == 0 and abs(a - 9.81) > 0.3:
        problems.append(f"frame 0: |acc| {a:.3f} is not g at rest"); break
    if float(f[3]) < 4.9 and not 4.9 < a < 24.5:
        problems.append(f"frame {f[2]}: |acc| {a:.3f} implausible before take-off"); break
# Ground truth, bit for bit.
check(len(S) >= 0.99 * r["states_published"], f"{len(S)} states of {r['states_published']}")
cols = ("pn_m", "pe_m", "pd_m", "q0", "q1", "q2", "q3")  # %.17g in both
bad = []
for s in S:
    t = truth.get(int(s[2]))
    if t is None or abs(float(s[3]) - float(t["sim_time_s"])) > 1e-9 \
       or any(float(s[4 + i]) != float(t[c]) for i, c in enumerate(cols)) \
       or int(s[11]) != int(t["contacts"]) or int(s[12]) != int(t["applied_cmd_seq"]) \
       or int(s[13]) != int(t["command_age_steps"]):
        bad.append(s[2])
check(not bad, f"{len(bad)} VehicleState samples differ from rt_sim's truth CSV (seq {bad[:3]})")
# Commands.
check(len(C) >= 0.98 * r["commands_received"], f"{len(C)} commands, rt_sim took {r['commands_received']}")
check(all(int(c[3]) == 1 for c in C), "a command whose source is not COMMAND_FC (1)")
cs = [int(c[2]) for c in C]
check(all(b > a for a, b in zip(cs, cs[1:])), "command frame_seq not increasing")
check(all(abs(float(c[7]) - 0.5 * (float(c[4]) + float(c[5]))) < 1e-6 and 0.0 <= float(c[4]) <= 1.0 for c in C),
      "a command whose tau_t is not the mean of its throttles")
# Loop statistics.
check(len(L) >= 1 and int(L[-1][2]) == r["steps"] and float(L[-1][3]) == 200.0,
      f"last LoopStats {L[-1] if L else None}, run steps {r['steps']}")
print(f"Cyclone DDS read from Fast DDS (domain 17): frames {len(F)}/{r['frames_published']}, "
      f"states {len(S)}/{r['states_published']} (all equal to the truth CSV: {not bad}), commands {len(C)}, "
      f"loop stats {len(L)} (last steps {L[-1][2] if L else None}), other partition 0 samples; run id {run_id}")
if problems:
    print("FAIL: " + "; ".join(problems)); sys.exit(1)
print("PASS")
PY
