#!/usr/bin/env bash
# Robust re-tuning against nominal re-tuning, judged on airframes neither
# tuning saw. For each controller, both from the paper's HITL set, under the
# same delay (the link plus the FC's own compute time), commands taking
# effect at their arrival:
#
#   nominal  xvert_hil_tune tune on the nominal plant (Appendix A), --seeds
#            noise seeds: the objective mean RMS_q + mean mu
#   robust   xvert_hil_tune tune --dispersions on --samples plants drawn
#            from config/dispersions/xvert.yaml (plant seed 1), one noise
#            seed each, the FC's model nominal: the objective the flights'
#            mean + --risk-weight * p90 (common random numbers: the same
#            airframes in every evaluation)
#
# Both draw their airframes, then set aside those that need more than
# --max-hover-throttle (0.95) of the throttle just to hover (xvert_trim
# --dispersions lists them): with under 5 % to spare for the climb and
# for attitude control no gain set takes them off, and they are counted,
# not flown (0: fly every airframe drawn).
#
# then both sets, and the start, are flown on --held-out plants of another
# plant seed (101) and on the nominal plant with held-out noise seeds
# (101..): the mean, p90 and p95 of the flight objective (crashes scored 1
# to 2); the p95 of RMS_q over the airframes that climbed; the fractions
# that crashed in flight and that never climbed; and the nominal plant's
# objective. Each tuning stops at its evaluation budget
# or where the search converges, never at a time budget, so a rerun prints
# the same digits.
#
#   scripts/retune_robust.sh [--controllers "INDI NDI"] [--delay constant:1.5]
#       [--fc-compute constant:1.0] [--samples 16] [--held-out 200]
#       [--max-evals 150] [--seeds 4] [--risk-weight 0.5] [--max-hover-throttle 0.95]
#       [--out DIR (out/retune_robust)]
# Exit status 0 when, for every controller, the robust set's held-out mean
# and p90 are at most the nominal set's; 1 if not; 2 on bad usage or a
# failed step.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${BUILD:-$ROOT/build}"
CTRLS="INDI NDI" DELAY="constant:1.5" FC="constant:1.0" SAMPLES=16 HELD=200 MAX_EVALS=150 SEEDS=4 RISK=0.5 HOVER=0.95
OUT="$ROOT/out/retune_robust"
while [ $# -gt 0 ]; do
  case "$1" in
    --controllers) CTRLS=$2; shift 2 ;;
    --delay) DELAY=$2; shift 2 ;;
    --fc-compute) FC=$2; shift 2 ;;
    --samples) SAMPLES=$2; shift 2 ;;
    --held-out) HELD=$2; shift 2 ;;
    --max-evals) MAX_EVALS=$2; shift 2 ;;
    --seeds) SEEDS=$2; shift 2 ;;
    --risk-weight) RISK=$2; shift 2 ;;
    --max-hover-throttle) HOVER=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    *) echo "retune_robust: unknown option '$1'" >&2; exit 2 ;;
  esac
done
TUNE="$BUILD/hil_server/xvert_hil_tune"
[ -x "$TUNE" ] || { echo "retune_robust: $TUNE not built (bash scripts/setup.sh)" >&2; exit 2; }
mkdir -p "$OUT"
HITL="$ROOT/config/gains/hitl.yaml" DISP="$ROOT/config/dispersions/xvert.yaml"
path_opts=(--delay "$DELAY" --fc-compute "$FC")
# Dispersed airframes drift in heading (an uncalibrated gyro bias): mean
# RMS_q near 0.05 with any gains, so "flown" takes a wider bound there.
robust_opts=(--dispersions "$DISP" --risk-weight "$RISK" --max-crash-fraction 0.5 --flown-rms-q 0.2
             --max-hover-throttle "$HOVER")

tune() {  # NAME CONTROLLER -- options
  local name=$1 ctrl=$2; shift 2
  local t0=$SECONDS
  echo "[retune_robust] tune $name" >&2
  "$TUNE" tune --controller "$ctrl" --gains "$HITL" "${path_opts[@]}" "$@" --max-evals "$MAX_EVALS" \
    --max-seconds 3000 --out "$OUT/$name.yaml" --summary-json "$OUT/$name.json" --quiet >"$OUT/$name.txt" 2>&1 ||
    { echo "retune_robust: tuning $name failed:" >&2; tail -5 "$OUT/$name.txt" >&2; exit 2; }
  echo "$((SECONDS - t0))" >"$OUT/$name.seconds"
}
replay() {  # OUTFILE CONTROLLER GAINS -- options
  local f=$1 ctrl=$2 gains=$3; shift 3
  "$TUNE" replay --controller "$ctrl" --gains "$gains" "${path_opts[@]}" "$@" >"$f" 2>&1
  grep -q "^replay result" "$f" || { echo "retune_robust: replay failed:" >&2; tail -5 "$f" >&2; exit 2; }
}

for C in $CTRLS; do
  tune "${C}_nominal" "$C" --seeds "$SEEDS"
  tune "${C}_robust" "$C" --seeds 1 "${robust_opts[@]}" --samples "$SAMPLES" --dispersion-seed 1
  for set in start nominal robust; do
    g="$OUT/${C}_$set.yaml"
    [ "$set" = start ] && g="$HITL"
    replay "$OUT/${C}_${set}_held.txt" "$C" "$g" --seeds 1 "${robust_opts[@]}" --samples "$HELD" --dispersion-seed 101
    replay "$OUT/${C}_${set}_nominal_plant.txt" "$C" "$g" --seeds "$SEEDS" --seed 101
  done
done

/usr/bin/python3 - "$OUT" "$CTRLS" "$SAMPLES" "$HELD" "$SEEDS" "$RISK" "$DELAY" "$FC" "$HOVER" <<'PY'
import re, sys
out, ctrls, samples, held, seeds, risk, delay, fc, hover = sys.argv[1:]
def set_aside(f):
    m = re.search(r", (\d+) more drawn and set aside", open(f).read())
    return int(m.group(1)) if m else 0
def held_out(f):
    t = open(f).read()
    m = re.search(r"objective mean ([\d.]+), p90 ([\d.]+), p95 ([\d.]+); RMS_q p95 of the flights that took off "
                  r"([\d.infa]+); crashed in flight ([\d.]+) %, did not take off ([\d.]+) %", t)
    return [float(x) for x in m.groups()]
def nominal(f):
    m = re.search(r"mean RMS_q ([\d.]+), mean mu ([\d.]+), objective ([\d.]+), (\d+) of (\d+)", open(f).read())
    return float(m.group(3)), int(m.group(4))
print(f"Robust against nominal re-tuning: delay {delay} + FC compute {fc}, commands at arrival")
print(f"  nominal: tuned on the nominal plant, {seeds} seeds; robust: tuned on {samples} dispersed plants "
      f"(plant seed 1), mean + {risk} * p90")
print(f"  held out: {held} plants of plant seed 101 (one flight each), and the nominal plant with seeds 101..")
if float(hover) > 0:
    c0 = ctrls.split()[0]
    print(f"  airframes needing more than {hover} of the throttle to hover set aside, not flown: "
          f"{set_aside(f'{out}/{c0}_robust.yaml')} of {samples} for the tuning, "
          f"{set_aside(f'{out}/{c0}_start_held.txt')} of {held} held out")
print()
print(f"| controller | gains | tuning [s] | held-out mean | p90 | p95 | RMS_q p95 | crashed in flight | no take-off | nominal plant |")
print(f"|---|---|---|---|---|---|---|---|---|---|")
ok = wins95 = True
for c in ctrls.split():
    tail = {}
    for s in ("start", "nominal", "robust"):
        mean, p90, q95, rq95, crashed, grounded = held_out(f"{out}/{c}_{s}_held.txt")
        nom, nc = nominal(f"{out}/{c}_{s}_nominal_plant.txt")
        secs = "-" if s == "start" else open(f"{out}/{c}_{s}.seconds").read().strip()
        name = {"start": "HITL (start)", "nominal": "tuned, nominal", "robust": "tuned, robust"}[s]
        print(f"| {c} | {name} | {secs} | {mean:.5f} | {p90:.5f} | {q95:.5f} | {rq95:.5f} | {crashed:.1f} % | {grounded:.1f} % | "
              f"{nom:.5f}{' (crashed %d)' % nc if nc else ''} |")
        tail[s] = (mean, p90, q95)
    ok = ok and tail["robust"][0] <= tail["nominal"][0] and tail["robust"][1] <= tail["nominal"][1]
    wins95 = wins95 and tail["robust"][2] < tail["nominal"][2]
print()
print("robust mean and p90 at most the nominal set's for every controller:", "yes" if ok else "NO")
print("robust p95 below the nominal set's for every controller:", "yes" if wins95 else "no")
sys.exit(0 if ok else 1)
PY
