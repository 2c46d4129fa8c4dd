#!/usr/bin/env bash
# Measure, re-tune, verify: the paper's 4.4.2 step as one command.
#
#   1. measure: the real HITL loop (scripts/hitl_loop.sh) with a link
#      impairment between hil_server and the FC; hil_server writes its
#      latency log
#   2. re-tune: xvert_hil_tune turns the log into the delay the plant feels
#      and searches each controller's gains from the paper's simulation set,
#      in the batch closed loop with that delay replayed
#   3. verify: the real loop again, same impairment, with the simulation
#      gains and with the tuned ones; the objective of both, beside the
#      batch's
#
#   scripts/retune.sh [--controllers BNC,NDI,INDI] [--impair "xvert_udp_impair options"]
#                     [--measure-s S (30)] [--seeds N (4)] [--max-evals N (250)]
#                     [--out DIR (out/retune)] [--no-verify]
# Default impairment: 9.5 ms each way, normal jitter of 1 ms on the
# downlink, 0.5 % of the replies lost: a round trip of about 20 ms.
# Exit status 0 when every tuned set beats the simulation set by at least
# 30 % on the objective, in the batch replay and in the real loop.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${BUILD:-$ROOT/build}"
CONTROLLERS=BNC,NDI,INDI
IMPAIR="--down-delay-ms 9.5 --up-delay-ms 9.5 --down-jitter normal --down-jitter-ms 1 --up-loss 0.005"
MEASURE_S=30 SEEDS=4 MAX_EVALS=250 OUT="$ROOT/out/retune" VERIFY=1
while [ $# -gt 0 ]; do
  case "$1" in
    --controllers) CONTROLLERS=$2; shift 2 ;;
    --impair) IMPAIR=$2; shift 2 ;;
    --measure-s) MEASURE_S=$2; shift 2 ;;
    --seeds) SEEDS=$2; shift 2 ;;
    --max-evals) MAX_EVALS=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --no-verify) VERIFY=0; shift ;;
    *) echo "retune: unknown option '$1'" >&2; exit 2 ;;
  esac
done
mkdir -p "$OUT"
SIM_GAINS="$ROOT/config/gains/sim.yaml"
TUNE="$BUILD/hil_server/xvert_hil_tune"
[ -x "$TUNE" ] || { echo "retune: $TUNE not built (bash scripts/setup.sh)" >&2; exit 2; }
say() { echo "[retune] $*" >&2; }

# 1. Measure (HITL gains: they fly a 20 ms loop with BNC, so the vehicle
# stays in the air while the link is measured).
say "measuring the link: ${MEASURE_S} s of the HITL loop, impairment: $IMPAIR"
bash "$ROOT/scripts/hitl_loop.sh" --controller BNC --duration "$MEASURE_S" --impair "$IMPAIR" --out "$OUT/measure" \
  --quiet >"$OUT/measure.txt" 2>&1 || { cat "$OUT/measure.txt"; echo "retune: the measurement run failed" >&2; exit 1; }
"$TUNE" delay --latency-log "$OUT/measure/latency_log.csv" --server-report "$OUT/measure/hil_server.json" \
  | tee "$OUT/delay.txt"

# 2. Re-tune each controller from the simulation gains.
IFS=, read -r -a CTRLS <<<"$CONTROLLERS"
for c in "${CTRLS[@]}"; do
  say "tuning $c (seeds $SEEDS, at most $MAX_EVALS evaluations)"
  "$TUNE" tune --controller "$c" --gains "$SIM_GAINS" --latency-log "$OUT/measure/latency_log.csv" \
    --server-report "$OUT/measure/hil_server.json" --seeds "$SEEDS" --max-evals "$MAX_EVALS" \
    --out "$OUT/tuned_$c.yaml" --header-out "$OUT/xvert_fc_params_$c.hpp" --report "$OUT/tune_$c.md" \
    --summary-json "$OUT/tune_$c.json" >"$OUT/tune_$c.txt" || { cat "$OUT/tune_$c.txt"; exit 1; }
  cat "$OUT/tune_$c.txt"
done

# 3. Verify in the real loop.
if [ "$VERIFY" -eq 1 ]; then
  for c in "${CTRLS[@]}"; do
    for set in sim tuned; do
      g="$SIM_GAINS"; [ "$set" = tuned ] && g="$OUT/tuned_$c.yaml"
      say "real HITL loop: $c with the $set gains (85 s)"
      bash "$ROOT/scripts/hitl_loop.sh" --controller "$c" --gains "$g" --impair "$IMPAIR" --out "$OUT/verify_${c}_$set" \
        --quiet >"$OUT/verify_${c}_$set.txt" 2>&1
      # A crash ends rt_sim's run normally: its report still holds the flight.
      [ -s "$OUT/verify_${c}_$set/rt_sim.json" ] || { cat "$OUT/verify_${c}_$set.txt"; echo "retune: verification run failed" >&2; exit 1; }
    done
  done
fi

/usr/bin/python3 - "$OUT" "$VERIFY" "${CTRLS[@]}" <<'PY'
import json, sys
out, verify, ctrls = sys.argv[1], sys.argv[2] == "1", sys.argv[3:]
def real(c, s):
    r = json.load(open(f"{out}/verify_{c}_{s}/rt_sim.json"))
    t = r.get("tracking")
    if not t:
        return None, "no metrics"
    if t["ground_contact_in_flight"]:
        # The batch objective of a crash is 1 + the fraction of the flight
        # left; the real loop's report does not say when: 1 is its lower bound.
        return 1.0, "crashed"
    w = tune[c]["weights"]
    return w["rms_q"] * t["rms_q_mean"] + w["mu"] * t["mu_mean"], f"RMS_q {t['rms_q_mean']:.4f}, mu {t['mu_mean']:.4f}"
tune = {c: json.load(open(f"{out}/tune_{c}.json")) for c in ctrls}
ok = True
print(f"\nRe-tuning for the measured delay (p50 {tune[ctrls[0]]['delay_p50_ms']:.2f} ms, "
      f"{100 * tune[ctrls[0]]['loss']:.2f} % lost); objective = {tune[ctrls[0]]['weights']['rms_q']:g} * mean RMS_q + "
      f"{tune[ctrls[0]]['weights']['mu']:g} * mean mu (a crash scores >= 1)\n")
print(f"{'':5} {'':16} {'batch, sim gains':>18} {'batch, tuned':>14} {'gain':>7} {'real, sim gains':>30} {'real, tuned':>30} {'gain':>7}")
for c in ctrls:
    t = tune[c]
    b0, b1 = t["start_delay"]["objective"], t["tuned_delay"]["objective"]
    gb = 100 * (b0 - b1) / b0
    row = f"{c:5} {'objective':16} {b0:18.4f} {b1:14.4f} {gb:6.1f}%"
    good = gb >= 30.0
    if verify:
        r0, d0 = real(c, "sim")
        r1, d1 = real(c, "tuned")
        if r0 is None or r1 is None:
            row += "  (real loop: no metrics)"
            good = False
        else:
            gr = 100 * (r0 - r1) / r0
            row += f" {r0:10.4f} ({d0:>17}) {r1:10.4f} ({d1:>17}) {gr:6.1f}%"
            good = good and gr >= 30.0 and d1 != "crashed"
    ok = ok and good
    print(row + ("" if good else "   < 30 %: NOT MET"))
print("\nzero delay (batch): " + "; ".join(
    f"{c} sim {tune[c]['start_zero_delay']['objective']:.4f} -> tuned {tune[c]['tuned_zero_delay']['objective']:.4f}"
    for c in ctrls))
print("tuning time: " + "; ".join(
    f"{c} {tune[c]['evaluations']} evaluations in {tune[c]['seconds']:.1f} s ({tune[c]['evaluations_per_s']:.2f}/s)"
    for c in ctrls))
print("tuned gains [sim -> tuned]:")
for c in ctrls:
    print(f"  {c}: " + ", ".join(f"{k} {v[0]:.4g} -> {v[1]:.4g}" for k, v in tune[c]["gains"].items()))
sys.exit(0 if ok else 1)
PY
