#!/usr/bin/env bash
# Builds the project and runs the simulation benchmarks (Google Benchmark):
# one model evaluation, one full 200 Hz step per controller, and the 85 s
# batch flight per controller with its real-time factor (x_real_time).
#   scripts/bench.sh [benchmark options...]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh" >&2
exec "$ROOT/build/tests/sim_bench" "$@"
