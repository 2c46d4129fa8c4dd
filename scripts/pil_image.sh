#!/usr/bin/env bash
# Builds the processor-in-the-loop images (controllers/pil/README.md): the
# portable flight code (controllers/src/*.cpp), the FC-link codec, the COBS
# framing and controllers/pil/{startup,pil_fc}.cpp, cross-compiled with the
# firmware's flags (scripts/firmware_flags.sh: -mcpu=cortex-m0plus -mthumb
# -Os, soft float, newlib nano; the Cortex-M0 of the nRF51 runs ARMv6-M code
# built for the M0+) and linked with controllers/pil/microbit.ld, one ELF per
# controller with the parameters xvert_gen_fc_params writes for it.
#
# Usage: scripts/pil_image.sh [--build DIR] [--gains FILE] [--controllers BNC,NDI,INDI] [--out DIR]
#   --build        CMake build folder with xvert_gen_fc_params (default build/; built there if missing)
#   --gains        gain preset compiled in (default config/gains/hitl.yaml)
#   --out          outputs (default BUILD/pil): <C>/xvert_pil_fc.elf, .map, xvert_fc_params.hpp;
#                  obj/ (the objects shared by the controllers)
# An image newer than every input (sources, headers, flags, linker script,
# gains, vehicle) and built with the same preset is kept. Prints one line
# per image with its flash and RAM.
# Exit: 0, 1 on an error, 77 if the cross compiler is missing.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="$ROOT/build"
GAINS="$ROOT/config/gains/hitl.yaml"
VEHICLE="$ROOT/config/xvert.yaml"
CONTROLLERS="BNC,NDI,INDI"
OUT=""
CXX="${ARM_CXX:-arm-none-eabi-g++}"
die() { echo "[pil_image] error: $*" >&2; exit 1; }
while (( $# > 0 )); do
  case "$1" in
    --build) BUILD="${2:?}"; shift 2 ;;
    --gains) GAINS="${2:?}"; shift 2 ;;
    --controllers) CONTROLLERS="${2:?}"; shift 2 ;;
    --out) OUT="${2:?}"; shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown argument '$1' (see --help)" ;;
  esac
done
OUT="${OUT:-$BUILD/pil}"
[[ -f "$GAINS" ]] || die "no gain preset $GAINS"
command -v "$CXX" >/dev/null 2>&1 || { echo "SKIP: $CXX not found (gcc-arm-none-eabi; scripts/setup.sh installs it)"; exit 77; }
# shellcheck source=firmware_flags.sh
source "$ROOT/scripts/firmware_flags.sh"
PIL="$ROOT/controllers/pil"
LD_SCRIPT="$PIL/microbit.ld"
LDFLAGS=(-mcpu=cortex-m0plus -mthumb -specs=nano.specs -specs=nosys.specs -Wl,--gc-sections -nostartfiles -T"$LD_SCRIPT")

GEN="$BUILD/controllers/xvert_gen_fc_params"
if [[ ! -x "$GEN" ]]; then
  [[ -f "$BUILD/CMakeCache.txt" ]] || die "no CMake build in $BUILD (scripts/setup.sh first)"
  echo "[pil_image] building xvert_gen_fc_params in $BUILD" >&2
  nice -n 10 cmake --build "$BUILD" --target xvert_gen_fc_params >/dev/null || die "cannot build xvert_gen_fc_params"
fi

shopt -s nullglob
SOURCES=("$ROOT"/controllers/src/*.cpp "$PIL/startup.cpp" "$PIL/pil_fc.cpp")
INPUTS=("${SOURCES[@]}" "$PIL"/*.hpp "$LD_SCRIPT" "$ROOT"/controllers/include/xvert/ctrl/*.hpp
        "$ROOT"/controllers/exchange/include/xvert/fc/*.hpp "$ROOT"/drivers/include/xvert/link/protocol.hpp
        "$ROOT"/drivers/include/xvert/link/cobs.hpp "$ROOT/scripts/firmware_flags.sh" "${BASH_SOURCE[0]}"
        "$GAINS" "$VEHICLE" "$GEN")
shopt -u nullglob
IFS=',' read -r -a KINDS <<<"$CONTROLLERS"
mkdir -p "$OUT"
size_line() {  # controller, elf
  local text data bss
  read -r text data bss _ < <(arm-none-eabi-size "$2" | tail -n 1)
  echo "[pil_image] $1: $2: flash $((text + data)) B of 262144 B, ram $((data + bss)) B + 2048 B stack of 16384 B"
}
# Which images are stale (an input newer, or another preset).
WANT="gains $GAINS vehicle $VEHICLE"
STALE=()
for k in "${KINDS[@]}"; do
  elf="$OUT/$k/xvert_pil_fc.elf"
  stale=1
  if [[ -f "$elf" && -f "$OUT/$k/inputs.txt" && "$(cat "$OUT/$k/inputs.txt")" == "$WANT" ]]; then
    stale=0
    for f in "${INPUTS[@]}"; do [[ "$f" -nt "$elf" ]] && { stale=1; break; }; done
  fi
  (( stale )) && STALE+=("$k")
done
if (( ${#STALE[@]} > 0 )); then
  # The portable objects once (the parameters reach pil_fc.cpp only), then
  # pil_fc.cpp once per controller.
  rm -rf "$OUT/obj"
  mkdir -p "$OUT/obj"
  objs=()
  pids=()
  for src in "${SOURCES[@]}"; do
    [[ "$src" == "$PIL/pil_fc.cpp" ]] && continue
    obj="$OUT/obj/$(basename "$src" .cpp).o"
    objs+=("$obj")
    nice -n 10 "$CXX" "${FW_CXXFLAGS[@]}" -c "$src" -o "$obj" >"$obj.log" 2>&1 &
    pids+=($!)
  done
  for k in "${STALE[@]}"; do
    dir="$OUT/$k"
    rm -rf "$dir"
    mkdir -p "$dir"
    "$GEN" --controller "$k" --gains "$GAINS" --vehicle "$VEHICLE" --out "$dir/xvert_fc_params.hpp" >"$dir/gen.log" 2>&1 \
      || { cat "$dir/gen.log" >&2; die "xvert_gen_fc_params failed for $k"; }
    nice -n 10 "$CXX" "${FW_CXXFLAGS[@]}" -I"$dir" -c "$PIL/pil_fc.cpp" -o "$dir/pil_fc.o" >"$dir/pil_fc.log" 2>&1 &
    pids+=($!)
  done
  failed=0
  for p in "${pids[@]}"; do wait "$p" || failed=1; done
  (( failed == 0 )) || { cat "$OUT"/obj/*.log "$OUT"/*/pil_fc.log >&2 2>/dev/null; die "cross-compilation failed"; }
  for k in "${STALE[@]}"; do
    dir="$OUT/$k"
    "$CXX" "${LDFLAGS[@]}" -Wl,-Map="$dir/xvert_pil_fc.map" "${objs[@]}" "$dir/pil_fc.o" "${FW_LIBS[@]}" \
      -o "$dir/xvert_pil_fc.elf" >"$dir/link.log" 2>&1 || { cat "$dir/link.log" >&2; die "link failed for $k"; }
    echo "$WANT" >"$dir/inputs.txt"
  done
fi
for k in "${KINDS[@]}"; do
  note="built"
  [[ " ${STALE[*]-} " == *" $k "* ]] || note="up to date"
  echo "$(size_line "$k" "$OUT/$k/xvert_pil_fc.elf") ($note)"
done
