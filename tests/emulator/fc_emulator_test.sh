#!/usr/bin/env bash
# xvert_fc_emulator on the FC link, driven by xvert_fc_probe (which encodes
# frames with the real codec, drivers/include/xvert/link/protocol.hpp), on
# 127.0.0.1 with a port the kernel picks:
#   1. every valid frame gets exactly one reply, echoing run_id, seq and
#      send time; boot_id constant and non-zero; loop_counter +1 per reply;
#      fc_proc_ns > 0 and its p99 under 5 ms (each reply under 50 ms: the
#      emulator runs SCHED_OTHER here, and a busy host deschedules it for
#      more than a 5 ms period now and then, 5.1 ms seen in a loop beside a
#      build); a new run_id resets the controller; malformed
#      datagrams (one kind per DecodeError reason: truncated, oversized, bad
#      magic, version, type, CRC, reserved bits, NaN, out of range) get no
#      reply and are counted by reason in the stats JSON;
#   2. --proc-delay-us 2000 gives fc_proc_ns >= 2 ms;
#   3. --reboot-after 50: reply 51 has a new boot_id, loop_counter 0 and
#      the estimator_reset flag;
#   4. a datagram from a source other than --server is counted as rejected,
#      never decoded nor answered; --duration ends the run by itself;
#   5. xvert_gen_fc_params writes a header that compiles (host, and the
#      Cortex-M0+ when arm-none-eabi-g++ is there) and configures a
#      controller identical, output for output, to the host's;
#   6. a gains file whose dt_s is not the rig's loop period (the gains at
#      100 Hz on the 200 Hz rig, and the 200 Hz gains on a 100 Hz rig) is
#      refused with one line on stderr and exit status 2, before any socket.
# Usage: fc_emulator_test.sh BUILD_DIR [SOURCE_DIR]
# Exit 0 on pass, 1 with a one-line reason on failure, 77 (skip) when the
# binaries are not built.
set -uo pipefail
BUILD=${1:?usage: fc_emulator_test.sh BUILD_DIR [SOURCE_DIR]}
SRC=${2:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}
EMU="$BUILD/controllers/xvert_fc_emulator"
PROBE="$BUILD/controllers/xvert_fc_probe"
GEN="$BUILD/controllers/xvert_gen_fc_params"
PY=/usr/bin/python3
[ -x "$PY" ] || PY=python3

for b in "$EMU" "$PROBE" "$GEN"; do
  [ -x "$b" ] || { echo "SKIP: $b not built"; exit 77; }
done

OUT=$(mktemp -d)
EPID=""
cleanup() {
  [ -n "$EPID" ] && kill -KILL "$EPID" 2>/dev/null
  rm -rf "$OUT"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  exit 1
}

# start NAME ARGS...: starts the emulator on a kernel-chosen port of
# 127.0.0.1 and sets EPID and PORT (read from its start-up line).
start() {
  local name=$1
  shift
  "$EMU" --bind 127.0.0.1 --port 0 --stats-json "$OUT/$name.json" "$@" >"$OUT/$name.out" 2>"$OUT/$name.err" &
  EPID=$!
  PORT=""
  for _ in $(seq 100); do
    PORT=$(sed -n 's/.*listening on 127\.0\.0\.1:\([0-9]*\),.*/\1/p' "$OUT/$name.out")
    [ -n "$PORT" ] && return 0
    kill -0 "$EPID" 2>/dev/null || fail "$name: emulator exited at start-up: $(head -c 300 "$OUT/$name.err")"
    sleep 0.05
  done
  fail "$name: no start-up line from the emulator within 5 s"
}

# stop NAME: SIGINT, then the exit status must be 0 and the summary printed.
stop() {
  local name=$1 rc
  kill -INT "$EPID"
  wait "$EPID"
  rc=$?
  EPID=""
  [ "$rc" -eq 0 ] || fail "$name: emulator exited $rc after SIGINT: $(head -c 300 "$OUT/$name.err")"
  grep -q '^xvert_fc_emulator: .* datagrams, .* replies, .* dropped.*proc p50 .* p99 ' "$OUT/$name.out" ||
    fail "$name: no summary line on exit"
}

# json NAME EXPR: a value from the stats JSON (EXPR is Python on `s`).
json() {
  "$PY" -c 'import json, sys; s = json.load(open(sys.argv[1])); print(eval(sys.argv[2]))' "$OUT/$1.json" "$2" ||
    fail "$1: cannot read $2 from the stats JSON"
}

# probe NAME ARGS...: runs the probe against PORT; its FAIL line fails the test.
probe() {
  local name=$1 line
  shift
  line=$("$PROBE" --address 127.0.0.1 --port "$PORT" "$@" 2>&1 | tail -n 1)
  case "$line" in
    "fc_probe: PASS"*) echo "$name: $line" ;;
    *) fail "$name: ${line:-the probe printed nothing}" ;;
  esac
}

# 1. Replies, echoes, counters, run reset, malformed datagrams.
start basic --controller INDI
probe basic --frames 200 --malformed 3 --expect-fresh-boot --new-run-at 120 --max-proc-us 50000
stop basic
sed -n 's/^/basic: /p' "$OUT/basic.out" | tail -n 1
[ "$(json basic 's["valid"]')" = 200 ] || fail "basic: valid frames $(json basic 's["valid"]'), expected 200"
[ "$(json basic 's["replies"]')" = 200 ] || fail "basic: replies $(json basic 's["replies"]'), expected 200"
[ "$(json basic 's["datagrams"]')" = 227 ] || fail "basic: datagrams $(json basic 's["datagrams"]'), expected 227"
[ "$(json basic 's["boots"]')" = 1 ] || fail "basic: boots $(json basic 's["boots"]'), expected 1"
[ "$(json basic 's["run_resets"]')" = 2 ] || fail "basic: run resets $(json basic 's["run_resets"]'), expected 2"
for reason in too_short too_long bad_magic bad_version bad_type bad_checksum reserved_not_zero non_finite_float out_of_range; do
  n=$(json basic "s['drops'].get('$reason')")
  [ "$n" = 3 ] || fail "basic: drops.$reason = $n in the stats JSON, expected 3"
done
[ "$(json basic 's["dropped"]')" = 27 ] || fail "basic: dropped $(json basic 's["dropped"]'), expected 27"
[ "$(json basic 's["boot_id"] != 0 and s["boot_id"] == s["first_boot_id"]')" = True ] || fail "basic: boot_id changed or 0"
p99=$(json basic 's["proc_ns"]["p99"]')
[ "$p99" -gt 0 ] && [ "$p99" -lt 5000000 ] || fail "basic: fc_proc p99 $p99 ns not in (0, 5 ms)"

# 2. Processing delay.
start delay --controller NDI --proc-delay-us 2000 --proc-jitter-us 200 --seed 3
probe delay --frames 40 --min-proc-us 2000 --max-proc-us 50000 --expect-fresh-boot
stop delay
[ "$(json delay 's["proc_ns"]["min"] >= 2000000')" = True ] || fail "delay: fc_proc min $(json delay 's["proc_ns"]["min"]') ns < 2 ms"

# 3. Simulated reboot.
start reboot --controller BNC --reboot-after 50
probe reboot --frames 60 --expect-reboot-after 50 --expect-fresh-boot
stop reboot
[ "$(json reboot 's["boots"]')" = 2 ] || fail "reboot: boots $(json reboot 's["boots"]'), expected 2"
[ "$(json reboot 's["boot_id"] != s["first_boot_id"]')" = True ] || fail "reboot: boot_id unchanged in the stats JSON"

# 4. Source filter and --duration.
start source --server 127.0.0.2 --duration 1.5
"$PY" -c 'import socket, sys; s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", 0)); s.sendto(bytes(96), ("127.0.0.1", int(sys.argv[1])))' "$PORT" ||
  fail "source: cannot send"
wait "$EPID"
rc=$?
EPID=""
[ "$rc" -eq 0 ] || fail "source: emulator exited $rc at the end of --duration"
[ "$(json source 's["transport"]["rejected_source"]')" = 1 ] || fail "source: rejected_source $(json source 's["transport"]["rejected_source"]'), expected 1"
[ "$(json source 's["datagrams"]')" = 0 ] || fail "source: a datagram from the wrong source reached the decoder"
[ "$(json source 's["interrupted"]')" = False ] || fail "source: the --duration run is marked interrupted"
echo "source: datagram from 127.0.0.1 rejected (accepting 127.0.0.2 only); --duration 1.5 ended the run"

# 5. The firmware's generated parameter header.
"$GEN" --controller INDI --out "$OUT/xvert_fc_params.hpp" 2>"$OUT/gen.err" || fail "gen: $(head -n 1 "$OUT/gen.err")"
cat >"$OUT/params_check.cpp" <<'EOF'
// Generated header vs the host's MakeFlightControllerParams(): same members,
// bit for bit, and the same commands over 2 s of a wobbling hover.
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>

#include "xvert_fc_params.hpp"
#include "xvert/sim/experiment.hpp"

namespace ctrl = xvert::ctrl;
constexpr ctrl::FlightControllerParams kP = xvert::fc_params::kFlightControllerParams;
static_assert(kP.kind == ctrl::ControllerKind::kIndi);

int main() {
  xvert::sim::ExperimentConfig c = xvert::sim::DefaultExperimentConfig(XVERT_SOURCE_DIR);
  c.gains_path = std::string(XVERT_SOURCE_DIR) + "/config/gains/hitl.yaml";
  const auto e = xvert::sim::LoadExperiment(c);
  ctrl::FlightController a, b;
  if (const char* bad = a.Configure(kP)) { std::printf("header rejected by Configure(): %s\n", bad); return 1; }
  if (b.Configure(xvert::sim::MakeFlightControllerParams(e, kP.kind)) != nullptr) { std::puts("host params rejected"); return 1; }
  // Everything after `kind` and its padding is floats (sizes pinned by the generator).
  const std::size_t from = offsetof(ctrl::FlightControllerParams, dt_s);
  if (std::memcmp(reinterpret_cast<const char*>(&a.params()) + from, reinterpret_cast<const char*>(&b.params()) + from,
                  sizeof(ctrl::FlightControllerParams) - from) != 0) { std::puts("parameters differ"); return 1; }
  a.Reset({0.70710678f, 0.0f, 0.70710678f, 0.0f}, 1.0f);
  b.Reset({0.70710678f, 0.0f, 0.70710678f, 0.0f}, 1.0f);
  for (int k = 0; k < 400; ++k) {
    const float t = 0.005f * static_cast<float>(k);
    ctrl::Sensors z;
    z.acc_mps2 = {9.8065f, 0.1f * std::sin(t), 0.0f};
    z.gyr_radps = {0.2f * std::sin(2.0f * t), -0.1f * std::cos(t), 0.05f};
    z.sonar_m = 1.0f;
    ctrl::Reference r;
    r.pd_m = -1.0f;
    const auto oa = a.Step(z, r);
    const auto ob = b.Step(z, r);
    if (std::memcmp(&oa.actuators, &ob.actuators, sizeof oa.actuators) != 0 ||
        std::memcmp(&oa.estimate, &ob.estimate, sizeof oa.estimate) != 0) { std::printf("outputs differ at step %d\n", k); return 1; }
  }
  std::puts("identical parameters and commands");
  return 0;
}
EOF
libs=("$BUILD/rt_sim/libxvert_sim_config.a" "$BUILD/rt_sim/libxvert_sim.a" "$BUILD/controllers/config/libxvert_ctrl_config.a"
      "$BUILD/rt_sim/yaml/libxvert_yaml.a" "$BUILD/controllers/libxvert_ctrl.a")
if [ -f "${libs[0]}" ] && [ -f "${libs[1]}" ] && command -v g++ >/dev/null; then
  g++ -std=c++20 -O1 -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Werror \
    -DXVERT_SOURCE_DIR="\"$SRC\"" -I"$OUT" -I"$SRC/controllers/include" -I"$SRC/controllers/config/include" \
    -I"$SRC/rt_sim/include" -I"$SRC/rt_sim/config/include" -I"$SRC/rt_sim/yaml/include" -I/usr/include/eigen3 \
    "$OUT/params_check.cpp" "${libs[@]}" -lyaml-cpp -o "$OUT/params_check" 2>"$OUT/params_check.err" ||
    fail "gen: the generated header does not compile on the host: $(grep -m1 error "$OUT/params_check.err")"
  line=$("$OUT/params_check") || fail "gen: $line"
  echo "gen: $line"
else
  echo "gen: host comparison skipped (no ${libs[0]} or g++)"
fi
if command -v arm-none-eabi-g++ >/dev/null; then
  printf '#include "xvert_fc_params.hpp"\nstatic_assert(xvert::fc_params::kFlightControllerParams.dt_s > 0.0f);\n' |
    arm-none-eabi-g++ -std=gnu++20 -mcpu=cortex-m0plus -mthumb -fno-exceptions -fno-rtti -Wall -Wextra -Wdouble-promotion \
      -Werror -I"$OUT" -I"$SRC/controllers/include" -fsyntax-only -x c++ - 2>"$OUT/arm.err" ||
    fail "gen: the generated header does not compile for the Cortex-M0+: $(grep -m1 error "$OUT/arm.err")"
  echo "gen: the header compiles for the Cortex-M0+ (arm-none-eabi-g++ -std=gnu++20)"
fi

# 6. The gains' loop rate must be the rig's.
sed 's/^dt_s: .*/dt_s: 0.01                    # 100 Hz/' "$SRC/config/gains/hitl.yaml" >"$OUT/gains_100hz.yaml"
grep -q '^dt_s: 0.01 ' "$OUT/gains_100hz.yaml" || fail "rate: could not write a 100 Hz gains file"
sed -e 's/^\( *rate_hz:\) *[0-9.]*/\1 100/' -e "s|^\( *qos_file:\) *[^ ]*|\1 $SRC/config/dds/xvert_qos.xml|" \
  "$SRC/config/rig.yaml" >"$OUT/rig_100hz.yaml"
grep -q '^ *rate_hz: 100 ' "$OUT/rig_100hz.yaml" || fail "rate: could not write a 100 Hz rig file"
refused() {  # NAME EXPECTED-WORDS ARGS...: exit 2 and one line with those words
  local name=$1 words=$2 rc lines
  shift 2
  timeout 20 "$EMU" --bind 127.0.0.1 --port 0 "$@" >"$OUT/$name.out" 2>"$OUT/$name.err"
  rc=$?
  [ "$rc" -eq 2 ] || fail "$name: exit status $rc, expected 2 (stderr: $(head -c 300 "$OUT/$name.err"))"
  lines=$(wc -l <"$OUT/$name.err")
  [ "$lines" -eq 1 ] || fail "$name: $lines lines on stderr, expected one: $(head -c 300 "$OUT/$name.err")"
  for w in $words; do
    grep -qF -- "$w" "$OUT/$name.err" || fail "$name: the error does not name '$w': $(cat "$OUT/$name.err")"
  done
  [ -s "$OUT/$name.out" ] && fail "$name: printed a start-up line although refused: $(head -c 200 "$OUT/$name.out")"
  echo "$name: $(cat "$OUT/$name.err")"
}
refused rate_gains "gains_100hz.yaml dt_s 100 200" --gains "$OUT/gains_100hz.yaml"
refused rate_rig "hitl.yaml dt_s 200 100 rig_100hz.yaml" --rig "$OUT/rig_100hz.yaml"

echo "PASS: fc_emulator on the FC link (replies, echoes, counters, drops by reason, delay, reboot, source filter, generated params, loop rate)"
exit 0
