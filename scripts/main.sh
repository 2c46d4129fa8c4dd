#!/usr/bin/env bash
# The main job: builds the project (scripts/setup.sh), then
#   1. prints the hover trim and the control effectiveness beside the paper's,
#   2. flies the benchmark maneuver in SIL with BNC, NDI and INDI and prints
#      Table 1 beside the paper's (out/batch: CSV and the figures),
#   3. runs the whole HITL loop on loopback in real time: xvert_rt_sim,
#      xvert_hil_server and xvert_fc_emulator, the benchmark maneuver with one
#      controller, and ends with the latency report and the tracking metrics
#      (out/hitl: reports, latency log, ground truth; PNG plots in out/hitl/report).
#   scripts/main.sh [--controller BNC|NDI|INDI] [--sil-only]
# The build's output goes to stderr so that stdout is the results.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CONTROLLER=INDI
SIL_ONLY=0
while [ $# -gt 0 ]; do
  case "$1" in
    --controller) CONTROLLER=$2; shift 2 ;;
    --sil-only) SIL_ONLY=1; shift ;;
    *) echo "main.sh: unknown option '$1' (--controller BNC|NDI|INDI, --sil-only)" >&2; exit 2 ;;
  esac
done

bash "$ROOT/scripts/setup.sh" >&2
mkdir -p "$ROOT/out/batch" "$ROOT/out/hitl"
"$ROOT/build/rt_sim/xvert_trim"
echo
"$ROOT/build/rt_sim/xvert_batch" --out "$ROOT/out/batch"
[ "$SIL_ONLY" -eq 1 ] && exit 0
echo
echo "HITL loop on loopback, real time: xvert_rt_sim + xvert_hil_server + xvert_fc_emulator ($CONTROLLER, HITL gains of 4.4.2), 85 s"
bash "$ROOT/scripts/hitl_loop.sh" --controller "$CONTROLLER" --out "$ROOT/out/hitl"
/usr/bin/python3 "$ROOT/scripts/report.py" "$ROOT/out/hitl" --out "$ROOT/out/hitl/report"  # PNG plots of that run
