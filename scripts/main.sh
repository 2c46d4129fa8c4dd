#!/usr/bin/env bash
# Builds the project (scripts/setup.sh) and runs the batch simulator:
#   scripts/main.sh [xvert_batch options...]
# Results go to out/batch/. The build's output goes to stderr so that
# xvert_batch's stdout is its own.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="$ROOT/build/rt_sim/xvert_batch"

bash "$ROOT/scripts/setup.sh" >&2

if [[ ! -x "$BIN" ]]; then
  echo "[main] error: $BIN does not exist: the xvert_batch target (rt_sim/) has not been written or built yet" >&2
  exit 1
fi
mkdir -p "$ROOT/out/batch"
# Trim and control effectiveness beside the paper's (3.1-3.2), then the
# benchmark maneuver with the three controllers (Table 1, Figures 9-10).
"$ROOT/build/rt_sim/xvert_trim"
echo
exec "$BIN" --out "$ROOT/out/batch" "$@"
