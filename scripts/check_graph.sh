#!/usr/bin/env bash
# Checks the library graph of the project against its documented order.
#
#   bash scripts/check_graph.sh [BUILD_DIR]     (default: build/)
#
# Runs `cmake --graphviz` on a scratch configure of the source tree (in
# BUILD_DIR/graph_check, so that the real build tree is never regenerated
# under a running build), prints each project library and what it links,
# and FAILS (exit 1) when
#   - a library links (PUBLIC, PRIVATE or INTERFACE) a project library that
#     is not below it in XVERT_LIBRARY_ORDER (so the graph is a DAG, leaves
#     first),
#   - a project library is missing from XVERT_LIBRARY_ORDER,
#   - a library reaches, directly or through others, a target it must not
#     (XVERT_FORBIDDEN: e.g. the plant model reaching YAML, DDS or xvert_rt).
# The same order is written at the top of the top-level CMakeLists.txt.
# Registered with ctest as graph.library_order.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="$(cd "${1:-$ROOT/build}" && pwd)"
SCRATCH="$BUILD/graph_check"

# Leaves first: a library may link only libraries listed before it.
XVERT_LIBRARY_ORDER=(
  xvert_rt            # rt_sim/rt: clocks, timer, SCHED_FIFO, SPSC queue, histogram, files, metadata
  xvert_yaml          # rt_sim/yaml: the strict YAML engine
  xvert_ranks         # rt_sim/ranks: the MPI ranks of a campaign (MPI optional)
  xvert_ctrl          # controllers: the portable flight code (also cross-compiled)
  xvert_ctrl_config   # controllers/config: the gains file
  xvert_link          # drivers: the FC-link wire protocol (header-only)
  xvert_udp           # drivers: UDP transport, impairment
  xvert_can           # drivers: SocketCAN transport, candump
  xvert_fc_link       # drivers: the two-sided server <-> FC message link (UDP or CAN)
  xvert_fc_exchange   # controllers/exchange: the FC's side of one exchange (header-only)
  xvert_msgs          # idl: the generated DDS types
  xvert_dds           # idl: the Fast DDS wrapper
  xvert_rig_config    # idl/rig: the rig file, its DDS settings
  xvert_sim           # rt_sim: the plant, sensors, maneuvers, closed loop (pure)
  xvert_sim_config    # rt_sim/config: vehicle and maneuver files, experiments
  xvert_rt_node       # rt_sim/node: the real-time simulator node
  xvert_hil           # hil_server: the DDS <-> FC-link bridge
  xvert_tune          # hil_server: latency logs, re-tuning
  xvert_monitor       # hil_server: the rig monitor's aggregation
  xvert_mcap          # hil_server: the MCAP writer (no DDS, no rig types)
  xvert_mcap_rec      # hil_server: the rig's MCAP recording
  xvert_foxglove_ws   # hil_server: the Foxglove WebSocket server (C++17, WebSocket++)
  xvert_alloc_counter # tests/support: allocation counting (tests only)
  xvert_cyclone_msgs  # tests/interop: Cyclone DDS types (tests only)
)
# "library: targets it must not reach, directly or transitively".
XVERT_FORBIDDEN=(
  "xvert_rt: xvert_yaml xvert_ctrl xvert_sim xvert_dds xvert_msgs fastrtps yaml-cpp"
  "xvert_yaml: xvert_rt xvert_ctrl xvert_sim xvert_dds fastrtps"
  "xvert_ranks: xvert_rt xvert_yaml xvert_ctrl xvert_sim xvert_dds fastrtps"
  "xvert_ctrl: xvert_rt xvert_yaml yaml-cpp xvert_sim xvert_dds fastrtps"
  "xvert_sim: xvert_rt xvert_yaml yaml-cpp xvert_ctrl_config xvert_dds xvert_msgs fastrtps"
  "xvert_ctrl_config: xvert_rt xvert_sim xvert_dds fastrtps"
)

mkdir -p "$SCRATCH"
cat >"$SCRATCH/CMakeGraphVizOptions.cmake" <<'OPTS'
set(GRAPHVIZ_EXECUTABLES FALSE)
set(GRAPHVIZ_GENERATE_PER_TARGET FALSE)
set(GRAPHVIZ_GENERATE_DEPENDERS FALSE)
OPTS
# No libFuzzer probe and no compiler launcher: only the graph is wanted.
if ! cmake -S "$ROOT" -B "$SCRATCH" -G Ninja -DXVERT_CLANG_HAS_LIBFUZZER=OFF \
       -DPython3_EXECUTABLE=/usr/bin/python3 --graphviz="$SCRATCH/graph.dot" >"$SCRATCH/configure.log" 2>&1; then
  echo "[graph] error: cmake configure failed (see $SCRATCH/configure.log):" >&2
  tail -20 "$SCRATCH/configure.log" >&2
  exit 1
fi

ORDER="$(printf '%s\n' "${XVERT_LIBRARY_ORDER[@]}")" FORBIDDEN="$(printf '%s\n' "${XVERT_FORBIDDEN[@]}")" \
/usr/bin/python3 - "$SCRATCH/graph.dot" <<'PY'
import os, re, sys

dot = open(sys.argv[1]).read()
order = [l.split('#')[0].strip() for l in os.environ["ORDER"].splitlines() if l.split('#')[0].strip()]
rank = {name: i for i, name in enumerate(order)}
forbidden = {}
for line in os.environ["FORBIDDEN"].splitlines():
    if ':' in line:
        lib, targets = line.split(':', 1)
        forbidden[lib.strip()] = targets.split()

labels = dict(re.findall(r'"(node\d+)"\s*\[\s*label\s*=\s*"([^"]+)"', dot))
links = {}
for a, b, style in re.findall(r'"(node\d+)"\s*->\s*"(node\d+)"\s*(?:\[\s*style\s*=\s*(\w+)\s*\])?', dot):
    kind = {"dashed": "INTERFACE", "dotted": "PRIVATE"}.get(style, "PUBLIC")
    links.setdefault(labels[a], []).append((labels[b], kind))

project = sorted({n for n in labels.values() if n.startswith("xvert_")} | set(rank) & set(labels.values()),
                 key=lambda n: rank.get(n, len(order)))
errors = []
for lib in project:
    if lib not in rank:
        errors.append(f"{lib}: not in the documented order (scripts/check_graph.sh, CMakeLists.txt)")

print("[graph] project libraries, leaves first (PUBLIC / PRIVATE / INTERFACE links):")
for lib in project:
    deps = links.get(lib, [])
    text = ", ".join(f"{d}" + ("" if k == "PUBLIC" else f" ({k.lower()})") for d, k in deps) or "-"
    print(f"  {lib:20s} -> {text}")
    for d, _ in deps:
        if d in rank and lib in rank and rank[d] >= rank[lib]:
            errors.append(f"{lib} links {d}, which is not below it in the documented order")

def reach(lib):
    seen, todo = set(), [lib]
    while todo:
        for d, _ in links.get(todo.pop(), []):
            if d not in seen:
                seen.add(d)
                todo.append(d)
    return seen

for lib, bad in forbidden.items():
    if lib not in labels.values():
        errors.append(f"{lib}: no such library in the graph")
        continue
    for b in sorted(set(bad) & reach(lib)):
        errors.append(f"{lib} reaches {b}, which it must not")

if errors:
    for e in errors:
        print(f"[graph] FAIL: {e}", file=sys.stderr)
    sys.exit(1)
print(f"[graph] ok: {len(project)} libraries, every link points down the documented order")
PY
