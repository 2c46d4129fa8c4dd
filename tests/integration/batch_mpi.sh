#!/usr/bin/env bash
# A campaign and a tuning spread over MPI ranks give, bit for bit, what one
# process gives (rt_sim/ranks/include/xvert/ranks/world.hpp):
# 1. xvert_batch's Monte Carlo (2 controllers x 8 dispersed plants): the
#    three CSV files of one process and of `mpirun -np 2` are byte-identical,
#    and so is the printed table;
# 2. xvert_hil_tune tune (INDI, 4 seeds, 24 evaluations): the gains file
#    (but its comment lines, which hold the run time) and the summary's
#    objectives and gains are identical.
# Skipped (77) without mpirun, or with binaries built without MPI.
set -uo pipefail
BUILD=$1
SRC=$2
BATCH="$BUILD/rt_sim/xvert_batch"
TUNE="$BUILD/hil_server/xvert_hil_tune"
command -v mpirun >/dev/null || { echo "SKIP: no mpirun (Debian's openmpi-bin; scripts/setup.sh installs it)"; exit 77; }
for b in "$BATCH" "$TUNE"; do
  # Not `ldd | grep -q`: under pipefail, grep's early exit can make ldd's
  # SIGPIPE the pipeline's status.
  libs=$(ldd "$b" 2>&1)
  [[ "$libs" == *libmpi* ]] || { echo "SKIP: $(basename "$b") was built without MPI (libopenmpi-dev)"; exit 77; }
done
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
# As root (CI), in a container (no cross-memory attach), on 2 cores.
MPI=(mpirun --allow-run-as-root --oversubscribe --bind-to none -np 2
     --mca btl self,vader --mca btl_vader_single_copy_mechanism none --mca mpi_yield_when_idle 1)
"${MPI[@]}" true >"$OUT/mpi.txt" 2>&1 || { echo "SKIP: mpirun cannot start 2 ranks here: $(tail -2 "$OUT/mpi.txt")"; exit 77; }

# 1. Monte Carlo.
MC=(--controllers INDI,NDI --dispersions "$SRC/config/dispersions/xvert.yaml" --samples 8 --seed 5 --threads 1 --no-plots)
"$BATCH" "${MC[@]}" --out "$OUT/one" >"$OUT/one.txt" 2>&1 || fail "one process: $(tail -3 "$OUT/one.txt")"
"${MPI[@]}" "$BATCH" "${MC[@]}" --out "$OUT/two" >"$OUT/two.txt" 2>&1 || fail "mpirun -np 2: $(tail -3 "$OUT/two.txt")"
grep -q "on 2 MPI ranks" "$OUT/two.txt" || fail "the campaign did not run on 2 ranks: $(grep 'flights in' "$OUT/two.txt")"
grep -q "on 1 rank" "$OUT/one.txt" || fail "the single run did not say 1 rank"
for f in mc_samples.csv mc_summary.csv mc_sensitivity.csv; do
  cmp -s "$OUT/one/$f" "$OUT/two/$f" || fail "$f differs between 1 process and 2 ranks"
done
rows=$(grep -v -c -E "^(#|controller,)" "$OUT/one/mc_samples.csv")
[ "$rows" -eq 16 ] || fail "mc_samples.csv has $rows flights, expected 16"
table() { grep -E '^  (INDI|NDI) ' "$1"; }
[ "$(table "$OUT/one.txt" | wc -l)" -ge 2 ] || fail "no Monte Carlo table rows"
diff <(table "$OUT/one.txt") <(table "$OUT/two.txt") >/dev/null || fail "the printed tables differ"
echo "PASS: Monte Carlo, 16 flights: CSV files and table identical on 1 process and 2 MPI ranks"

# 2. Tuning.
TU=(tune --controller INDI --delay constant:4.5 --seeds 4 --max-evals 24 --threads 1 --quiet)
"$TUNE" "${TU[@]}" --out "$OUT/one.yaml" --summary-json "$OUT/one.json" >"$OUT/tone.txt" 2>&1 \
  || fail "tune, one process: $(tail -3 "$OUT/tone.txt")"
"${MPI[@]}" "$TUNE" "${TU[@]}" --out "$OUT/two.yaml" --summary-json "$OUT/two.json" >"$OUT/ttwo.txt" 2>&1 \
  || fail "tune, mpirun -np 2: $(tail -3 "$OUT/ttwo.txt")"
diff <(grep -v '^#' "$OUT/one.yaml") <(grep -v '^#' "$OUT/two.yaml") >/dev/null || fail "the tuned gains differ"
# Everything but the timing fields.
strip() { grep -v -E '"(seconds|evaluations_per_s)"' "$1"; }
diff <(strip "$OUT/one.json") <(strip "$OUT/two.json") >/dev/null || fail "the tuning summaries differ"
grep -q '"evaluations": 24' "$OUT/two.json" || fail "the 2-rank search did not stop at its 24-evaluation budget"
echo "PASS: tuning, 24 evaluations x 4 seeds: gains and objectives identical on 1 process and 2 MPI ranks"
