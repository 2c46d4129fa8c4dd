#!/usr/bin/env bash
# Lockstep with the in-process DDS command loop (--responder: the portable
# flight controller answers every frame over real DDS) is deterministic:
# two runs with the same seed give bit-identical ground truth, with no
# lockstep timeout; a run with another seed differs.
set -euo pipefail
BUILD=$1
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
run() {  # seed output
  "$BUILD/rt_sim/xvert_rt_sim" --mode lockstep --responder --controller INDI --duration 20 --seed "$1" \
    --partition "it_lockstep_$$_$2" --lockstep-timeout-ms 5000 --quiet --truth-csv "$OUT/$2.csv" \
    --report-json "$OUT/$2.json" >"$OUT/$2.txt"
  grep -q '"lockstep_timeouts": 0,' "$OUT/$2.json" || { echo "FAIL: lockstep timeouts in run $2"; cat "$OUT/$2.txt"; exit 1; }
}
run 5 a
run 5 b
run 6 c
rows=$(($(wc -l <"$OUT/a.csv") - 1))
[ "$rows" -eq 4000 ] || { echo "FAIL: expected 4000 steps of ground truth, got $rows"; exit 1; }
cmp -s "$OUT/a.csv" "$OUT/b.csv" || { echo "FAIL: same seed, different trajectories"; diff "$OUT/a.csv" "$OUT/b.csv" | head -5; exit 1; }
if cmp -s "$OUT/a.csv" "$OUT/c.csv"; then echo "FAIL: another seed gave the same trajectory"; exit 1; fi
echo "PASS: $rows steps bit-identical for seed 5 twice, different for seed 6"
cat "$OUT/a.txt"

# The whole benchmark maneuver in lockstep through the DDS loop flies exactly
# the batch closed loop's flight: the same Table 1 row to the last digit.
"$BUILD/rt_sim/xvert_rt_sim" --mode lockstep --responder --controller INDI --seed 1 \
  --partition "it_lockstep_full_$$" --lockstep-timeout-ms 5000 --quiet >"$OUT/full.txt"
dds=$(sed -n 's/^  tracking (5-75 s): RMS_q \([0-9. ]*\) mean \([0-9.]*\); mu \([0-9. ]*\) mean \([0-9.]*\);.*/\1 \2 \3 \4/p' "$OUT/full.txt" | tr -s ' ')
"$BUILD/rt_sim/xvert_batch" --controllers INDI --seed 1 --no-plots --out "$OUT/batch" >"$OUT/batch.txt"
batch=$(sed -n 's/^  INDI ours *//p' "$OUT/batch.txt" | tr -s ' ')
[ -n "$dds" ] && [ "$dds" = "$batch" ] || { echo "FAIL: lockstep over DDS '$dds' differs from batch '$batch'"; exit 1; }
echo "PASS: lockstep over DDS reproduces the batch flight: $dds"
