#!/usr/bin/env bash
# Full check, as CI runs it (.ci/run):
#   1. scripts/setup.sh         packages, configure, build
#   2. scripts/firmware_size.sh Cortex-M0+ cross-compile and size budget
#   3. ctest                    every test, 2 in parallel, 900 s cap each
# Extra arguments go to ctest (e.g. -R Madgwick, -L unit, --repeat until-fail:3).
# Exit status: ctest's if it failed, else 1 if the firmware check failed, else 0.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

bash "$ROOT/scripts/setup.sh"

fw_status=0
bash "$ROOT/scripts/firmware_size.sh" || fw_status=$?
(( fw_status == 0 )) || echo "[test] firmware size check FAILED (status $fw_status); running the tests anyway" >&2

ctest_status=0
ctest --test-dir "$ROOT/build" --output-on-failure -j2 --timeout 900 "$@" || ctest_status=$?

if (( ctest_status != 0 )); then
  also=""
  (( fw_status == 0 )) || also="; the firmware size check FAILED too"
  echo "[test] ctest FAILED (status $ctest_status)$also" >&2
  exit "$ctest_status"
fi
if (( fw_status != 0 )); then
  echo "[test] tests passed but the firmware size check FAILED" >&2
  exit 1
fi
echo "[test] all passed" >&2
