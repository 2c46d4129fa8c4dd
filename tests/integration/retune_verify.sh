#!/usr/bin/env bash
# Measure, re-tune, verify, for real (scripts/retune.sh with BNC): the HITL
# loop through an impairment of about 20 ms round trip writes its latency
# log; xvert_hil_tune re-tunes BNC from the paper's simulation gains with
# that delay replayed in the batch loop; the real loop then flies the
# simulation and the tuned gains through the same impairment. Passes when the
# tuned set beats the simulation set by at least 30 % on the objective in
# the batch replay and again in the real loop (retune.sh's exit status), and
# the files a rig needs were written: the gains file, the firmware header,
# the report.
set -uo pipefail
BUILD=$1
SRC=$2
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
BUILD="$BUILD" bash "$SRC/scripts/retune.sh" --controllers BNC --measure-s 20 --seeds 2 --max-evals 60 --out "$OUT" \
  >"$OUT/retune.txt" 2>&1
rc=$?
cat "$OUT/retune.txt" | grep -v '^\[retune\]' | tail -25
[ "$rc" -eq 0 ] || { echo "FAIL: retune.sh exited $rc"; exit 1; }
for f in tuned_BNC.yaml xvert_fc_params_BNC.hpp tune_BNC.md; do
  [ -s "$OUT/$f" ] || { echo "FAIL: $f not written"; exit 1; }
done
grep -q 'kFlightControllerParams' "$OUT/xvert_fc_params_BNC.hpp" || { echo "FAIL: header without parameters"; exit 1; }
echo "PASS"
