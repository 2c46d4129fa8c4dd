#!/usr/bin/env bash
# Re-tuning at a sub-step delay, checked: is each tuned set best at its own
# delay? Two delays (a realistic short one, the link plus the FC's own
# compute time, and a longer one), one controller, in the batch loop with
# commands taking effect at their arrival:
#
#   1. tune at each delay from the paper's simulation set (xvert_hil_tune
#      tune; BOBYQA, a local search)
#   2. tune at each delay again, from its own first result and with the
#      other delay's as a further start (--also-start): a local search that
#      ends in a worse optimum at one delay is given the other's, so that
#      each delay gets the best set either search found
#   3. fly both final sets at both delays, with the tuning's seeds and with
#      held-out seeds it never saw, and sweep each set's delay margin in
#      0.25 ms steps (and the HITL set's)
# Each tuning stops at its evaluation budget (no time budget), so the
# results do not depend on the machine's load: a rerun prints the same.
#
#   scripts/retune_substep.sh [--controller INDI] [--short "constant:1.5"]
#       [--short-fc "constant:1.0"] [--long "constant:4.5"] [--max-evals 250]
#       [--seeds 4] [--held-out-seed 101] [--out DIR (out/retune_substep)]
# Delay specs as xvert_hil_tune --delay / --fc-compute take them.
# Prints the gains, the objective table and the margins; exit status 0 when
# each final set is best at its own delay on the tuning's seeds, 1 if not,
# 2 on bad usage or a failed step.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${BUILD:-$ROOT/build}"
CTRL=INDI SHORT="constant:1.5" SHORT_FC="constant:1.0" LONG="constant:4.5" MAX_EVALS=250 SEEDS=4 HELD=101
OUT="$ROOT/out/retune_substep"
while [ $# -gt 0 ]; do
  case "$1" in
    --controller) CTRL=$2; shift 2 ;;
    --short) SHORT=$2; shift 2 ;;
    --short-fc) SHORT_FC=$2; shift 2 ;;
    --long) LONG=$2; shift 2 ;;
    --max-evals) MAX_EVALS=$2; shift 2 ;;
    --seeds) SEEDS=$2; shift 2 ;;
    --held-out-seed) HELD=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    *) echo "retune_substep: unknown option '$1'" >&2; exit 2 ;;
  esac
done
TUNE="$BUILD/hil_server/xvert_hil_tune"
[ -x "$TUNE" ] || { echo "retune_substep: $TUNE not built (bash scripts/setup.sh)" >&2; exit 2; }
mkdir -p "$OUT"
SIM="$ROOT/config/gains/sim.yaml" HITL="$ROOT/config/gains/hitl.yaml"
# The two delays as option lists: the short one carries the FC's compute time.
short_opts=(--delay "$SHORT" --fc-compute "$SHORT_FC")
long_opts=(--delay "$LONG")

tune() {  # NAME START [ALSO] -- delay options
  local name=$1 start=$2 also=$3; shift 3
  local extra=()
  [ -n "$also" ] && extra=(--also-start "$also")
  echo "[retune_substep] tune $name: $* (start $(basename "$start")${also:+, also $(basename "$also")})" >&2
  "$TUNE" tune --controller "$CTRL" --gains "$start" "${extra[@]}" "$@" --seeds "$SEEDS" --max-evals "$MAX_EVALS" --max-seconds 3000 \
    --out "$OUT/$name.yaml" --summary-json "$OUT/$name.json" --quiet >"$OUT/$name.txt" 2>&1 ||
    { echo "retune_substep: tuning $name failed:" >&2; tail -5 "$OUT/$name.txt" >&2; exit 2; }
}
replay() {  # GAINS SEED -- delay options: prints the objective
  local g=$1 seed=$2; shift 2
  "$TUNE" replay --controller "$CTRL" --gains "$g" --seeds "$SEEDS" --seed "$seed" "$@" 2>/dev/null |
    sed -n 's/^replay result: mean RMS_q \([0-9.]*\), mean mu \([0-9.]*\), objective \([0-9.]*\),.*/\3 \1 \2/p'
}

t0=$(date +%s)
tune short1 "$SIM" "" "${short_opts[@]}"
tune long1 "$SIM" "" "${long_opts[@]}"
tune short "$OUT/short1.yaml" "$OUT/long1.yaml" "${short_opts[@]}"
tune long "$OUT/long1.yaml" "$OUT/short1.yaml" "${long_opts[@]}"
t1=$(date +%s)
# Names that say which delay each final set is for (the margin table prints them).
sed -i "s/^name: .*/name: short_tuned_$CTRL/" "$OUT/short.yaml"
sed -i "s/^name: .*/name: long_tuned_$CTRL/" "$OUT/long.yaml"

declare -A OBJ
for set in short1 long1 short long; do
  for at in short long; do
    opts=("${short_opts[@]}"); [ "$at" = long ] && opts=("${long_opts[@]}")
    OBJ[$set,$at,tune]=$(replay "$OUT/$set.yaml" 1 "${opts[@]}")
    [ "$set" = short ] || [ "$set" = long ] && OBJ[$set,$at,held]=$(replay "$OUT/$set.yaml" "$HELD" "${opts[@]}")
  done
done
"$TUNE" margin --gains "$OUT/short.yaml" --gains "$OUT/long.yaml" --gains "$HITL" --controllers "$CTRL" \
  --seeds "$SEEDS" --step-ms 0.25 --max-ms 25 >"$OUT/margin.txt" 2>&1 ||
  { echo "retune_substep: margin sweep failed" >&2; tail -5 "$OUT/margin.txt" >&2; exit 2; }

/usr/bin/python3 - "$OUT" "$CTRL" "$SHORT + FC $SHORT_FC" "$LONG" "$SEEDS" "$HELD" "$((t1 - t0))" \
  "${OBJ[short1,short,tune]}" "${OBJ[short1,long,tune]}" "${OBJ[long1,short,tune]}" "${OBJ[long1,long,tune]}" \
  "${OBJ[short,short,tune]}" "${OBJ[short,long,tune]}" "${OBJ[long,short,tune]}" "${OBJ[long,long,tune]}" \
  "${OBJ[short,short,held]}" "${OBJ[short,long,held]}" "${OBJ[long,short,held]}" "${OBJ[long,long,held]}" <<'PY'
import json, sys
out, ctrl, short, long_, seeds, held, secs = sys.argv[1:8]
o = [tuple(map(float, a.split())) if a.strip() else (float("nan"),) * 3 for a in sys.argv[8:]]
p1 = {("short1", "short"): o[0], ("short1", "long"): o[1], ("long1", "short"): o[2], ("long1", "long"): o[3]}
fin = {("short", "short"): o[4], ("short", "long"): o[5], ("long", "short"): o[6], ("long", "long"): o[7]}
hld = {("short", "short"): o[8], ("short", "long"): o[9], ("long", "short"): o[10], ("long", "long"): o[11]}
print(f"Re-tuning {ctrl} at two delays, commands taking effect at their arrival; 4 tunings in {secs} s")
print(f"  short: {short}   long: {long_}")
print("\nTuned gains (pass 2: from pass 1, with the other delay's pass-1 set as a further start):")
for name in ("short1", "long1", "short", "long"):
    j = json.load(open(f"{out}/{name}.json"))
    cells = ", ".join(f"{k.split('.')[-1]} {v[1]:.4g}" for k, v in j["gains"].items())
    print(f"  {name:<7} ({j['evaluations']} evaluations, {j['seconds']:.0f} s) {cells}")
print(f"\nObjective (mean RMS_q + mean mu; {seeds} seeds):")
print(f"  {'':<26}{'at short':>12}{'at long':>12}")
for label, d, keys in (("pass 1, tuning seeds", p1, ("short1", "long1")), ("final, tuning seeds", fin, ("short", "long")),
                       (f"final, held-out seeds {held}..", hld, ("short", "long"))):
    print(f"  {label}")
    for k in keys:
        print(f"    {'tuned for ' + k.rstrip('1'):<22}{d[(k, 'short')][0]:>12.5f}{d[(k, 'long')][0]:>12.5f}")
def best_own(d, a, b):
    return d[(a, "short")][0] <= d[(b, "short")][0], d[(b, "long")][0] <= d[(a, "long")][0]
for label, d, a, b in (("pass 1", p1, "short1", "long1"), ("final", fin, "short", "long"), ("held-out", hld, "short", "long")):
    s, l = best_own(d, a, b)
    print(f"  {label:<9}: the short set best at the short delay: {'yes' if s else 'NO'}; "
          f"the long set best at the long delay: {'yes' if l else 'NO'}")
print("\nDelay margin (constant delay, 0.25 ms steps):")
for line in open(f"{out}/margin.txt"):
    if line.startswith(ctrl) or line.startswith("ctrl "): print("  " + line.rstrip())
s, l = best_own(fin, "short", "long")
sys.exit(0 if s and l else 1)
PY
