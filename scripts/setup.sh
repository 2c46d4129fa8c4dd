#!/usr/bin/env bash
# Prepares a fresh Debian bookworm machine and builds the project.
#
#   bash scripts/setup.sh        (or: source scripts/setup.sh)
#
# 1. Installs the Debian packages the project needs, only if one is missing
#    (one apt-get update, one apt-get install; no prompts, no stdin needed).
# 2. Configures build/ with CMake + Ninja (Release) when build/ has no cache,
#    no build.ninja, or the configure flags changed since the last configure.
# 3. Makes the DDS Security files (scripts/security_setup.sh) if missing.
# 4. Builds everything with -j$(nproc).
#
# Idempotent: a second run installs nothing and only lets Ninja check that the
# build is up to date. Progress lines go to stderr, prefixed "[setup]".
# Environment:
#   XVERT_BUILD_TYPE    CMake build type (default Release)
#   XVERT_CMAKE_ARGS    extra configure flags, word-split (e.g. "-DXVERT_WERROR=OFF")
#   XVERT_SKIP_BUILD=1  install packages only
#
# Python: the python3 first on PATH may be a pyenv one without matplotlib;
# the project uses Debian's /usr/bin/python3 (python3-matplotlib, python3-numpy),
# and CMake is pointed at it (Python3_EXECUTABLE).

# Sourced: run in a child bash so that set -e and exit never touch the caller.
if (return 0 2>/dev/null); then
  bash "${BASH_SOURCE[0]}" "$@"
  return $?
fi

set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="$ROOT/build"

log() { echo "[setup] $*" >&2; }
die() { echo "[setup] error: $*" >&2; exit 1; }

# ---------------------------------------------------------------------------
# 1. Debian packages (bookworm names).
PACKAGES=(
  # toolchain and build
  build-essential cmake ninja-build pkg-config
  # libraries
  libeigen3-dev libyaml-cpp-dev libcli11-dev libspdlog-dev
  libgtest-dev googletest libgmock-dev libbenchmark-dev libnlopt-cxx-dev
  # DDS: Fast DDS 2.9 and its IDL code generator
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  # a second DDS implementation for the interoperability test: Cyclone DDS
  # (library, headers, CMake package; idlc is in cyclonedds-tools)
  cyclonedds-dev cyclonedds-tools
  # rig tools: cyclictest, candump/canplayer, ip (netns/veth)
  rt-tests can-utils iproute2
  # Cortex-M0+ cross toolchain (scripts/firmware_size.sh)
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib
  # processor in the loop: the firmware on QEMU's microbit machine (nRF51822, Cortex-M0;
  # scripts/hitl_loop.sh --fc pil, controllers/pil)
  qemu-system-arm
  # Cortex-M0+ cycle model (scripts/firmware_cycles.sh: emulator, ELF reader, disassembler)
  python3-unicorn python3-pyelftools python3-capstone
  # plots (Debian /usr/bin/python3)
  python3-matplotlib python3-numpy
  # clang and its sanitizer runtimes
  clang llvm libclang-rt-14-dev
  # the Foxglove WebSocket bridge (xvert_foxglove_bridge): WebSocket++ over
  # standalone Asio, nlohmann JSON (node/npm for its tests: see tests/interop/mcap)
  libwebsocketpp-dev libasio-dev nlohmann-json3-dev
  # Monte Carlo campaigns and robust tuning over many processes and hosts
  # (mpirun; rt_sim/ranks): Open MPI
  openmpi-bin libopenmpi-dev
  # DDS Security: the rig's CA, identities and signed permissions (scripts/security_setup.sh)
  openssl
)

missing=()
for pkg in "${PACKAGES[@]}"; do
  status="$(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null || true)"
  [[ "$status" == "install ok installed" ]] || missing+=("$pkg")
done

if (( ${#missing[@]} > 0 )); then
  log "installing ${#missing[@]} missing packages: ${missing[*]}"
  SUDO=()
  if (( EUID != 0 )); then
    command -v sudo >/dev/null 2>&1 || die "not root and no sudo: install ${missing[*]} by hand"
    SUDO=(sudo -n)
  fi
  # Wait for a dpkg lock held by someone else instead of failing at once.
  APT_OPTS=(-o DPkg::Lock::Timeout=600 -o Dpkg::Use-Pty=0 -q)
  "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get "${APT_OPTS[@]}" update </dev/null >&2
  "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get "${APT_OPTS[@]}" install -y --no-install-recommends \
    -o Dpkg::Options::=--force-confdef -o Dpkg::Options::=--force-confold \
    "${missing[@]}" </dev/null >&2
  /usr/bin/python3 -c 'import matplotlib, numpy' 2>/dev/null \
    || die "/usr/bin/python3 cannot import matplotlib and numpy after the install"
  log "packages installed"
fi

# DDS Security files (config/rig.yaml security.directory, default build/security):
# made once, kept after; a lab's own directory is named by XVERT_SECURITY_DIR.
bash "$ROOT/scripts/security_setup.sh" || die "scripts/security_setup.sh failed"

if [[ "${XVERT_SKIP_BUILD:-0}" == "1" ]]; then
  log "XVERT_SKIP_BUILD=1: not building"
  exit 0
fi

# ---------------------------------------------------------------------------
# 2. Configure (only when needed).
CONFIGURE_ARGS=(-G Ninja "-DCMAKE_BUILD_TYPE=${XVERT_BUILD_TYPE:-Release}"
                -DPython3_EXECUTABLE=/usr/bin/python3)
if [[ -n "${XVERT_CMAKE_ARGS:-}" ]]; then
  read -r -a extra <<<"$XVERT_CMAKE_ARGS"
  CONFIGURE_ARGS+=("${extra[@]}")
fi
STAMP="$BUILD/.setup-configure-args"
want="$(printf '%s\n' "${CONFIGURE_ARGS[@]}")"

reason=""
if [[ ! -f "$BUILD/CMakeCache.txt" ]]; then
  reason="no CMakeCache.txt"
elif [[ ! -f "$BUILD/build.ninja" ]]; then
  reason="no build.ninja (last configure failed?)"
elif [[ ! -f "$STAMP" || "$(cat "$STAMP")" != "$want" ]]; then
  reason="configure flags changed"
fi

if [[ -n "$reason" ]]; then
  # A cache made with another generator cannot be reused: cmake refuses it.
  if [[ -f "$BUILD/CMakeCache.txt" ]] && ! grep -qx 'CMAKE_GENERATOR:INTERNAL=Ninja' "$BUILD/CMakeCache.txt"; then
    log "build/ was configured with another generator: removing its CMake cache"
    rm -rf "$BUILD/CMakeCache.txt" "$BUILD/CMakeFiles"
  fi
  log "configuring build/ ($reason): cmake ${CONFIGURE_ARGS[*]}"
  rm -f "$STAMP"
  cmake --no-warn-unused-cli -S "$ROOT" -B "$BUILD" "${CONFIGURE_ARGS[@]}" >&2 || die "cmake configure failed (see above)"
  printf '%s\n' "$want" >"$STAMP"
fi

# ---------------------------------------------------------------------------
# 3. Build.
log "building build/ with $(nproc) jobs"
cmake --build "$BUILD" -j"$(nproc)" >&2 || die "build failed (see above)"
log "build ok"
