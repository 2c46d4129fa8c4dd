#!/usr/bin/env bash
# Side-by-side benchmark of the batch flight: a baseline commit's sim_bench
# against the current tree's, run in the same session, interleaved (base,
# current, base, current, ...), so that the load of a shared machine falls on
# both alike. Prints per benchmark the median x real time (simulated seconds
# per CPU second) of each and their ratio.
#
#   scripts/bench_compare.sh [BASE_COMMIT] [ROUNDS] [REPETITIONS]
#
# BASE_COMMIT (default 973752e) is exported with git archive into
# build/bench_base/ and only its sim_bench is built there (build/bench_base/build;
# the same layout as the tree's, so that ccache, when configured through
# XVERT_CMAKE_ARGS as for scripts/setup.sh, finds the unchanged files). The
# current tree's sim_bench is built in build/. ROUNDS (default 3) alternations
# of REPETITIONS (default 3) repetitions each. BENCH_FILTER overrides the
# benchmark filter (default: the batch flights and one model evaluation).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BASE="${1:-973752e}"
ROUNDS="${2:-3}"
REPS="${3:-3}"
FILTER="${BENCH_FILTER:-BM_BatchFlight|BM_ModelDerivative}"
BASE_SRC="$ROOT/build/bench_base"
BASE_BUILD="$BASE_SRC/build"
OUT="$ROOT/build/bench_compare"
log() { echo "[bench_compare] $*" >&2; }

read -r -a extra <<<"${XVERT_CMAKE_ARGS:-}"
configure() {  # source dir, build dir
  if [[ ! -f "$2/build.ninja" ]]; then
    cmake --no-warn-unused-cli -S "$1" -B "$2" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DPython3_EXECUTABLE=/usr/bin/python3 "${extra[@]}" >"$OUT/configure_$(basename "$1").log" 2>&1 ||
      { log "configure of $1 failed: $OUT/configure_$(basename "$1").log"; exit 1; }
  fi
}

mkdir -p "$OUT"
base_rev="$(git -C "$ROOT" rev-parse --verify "$BASE^{commit}")"
if [[ ! -f "$BASE_SRC/.bench_base_rev" || "$(cat "$BASE_SRC/.bench_base_rev")" != "$base_rev" ]]; then
  log "exporting $BASE ($base_rev) into $BASE_SRC"
  rm -rf "$BASE_SRC"
  mkdir -p "$BASE_SRC"
  git -C "$ROOT" archive "$base_rev" | tar -x -C "$BASE_SRC"
  echo "$base_rev" >"$BASE_SRC/.bench_base_rev"
fi
log "building the baseline's sim_bench"
configure "$BASE_SRC" "$BASE_BUILD"
nice -n 10 cmake --build "$BASE_BUILD" -j"$(nproc)" --target sim_bench >"$OUT/build_base.log" 2>&1 ||
  { log "baseline build failed: $OUT/build_base.log"; exit 1; }
log "building the current tree's sim_bench"
configure "$ROOT" "$ROOT/build"
nice -n 10 cmake --build "$ROOT/build" -j"$(nproc)" --target sim_bench >"$OUT/build_current.log" 2>&1 ||
  { log "current build failed: $OUT/build_current.log"; exit 1; }

rm -f "$OUT"/run_*.json
for ((r = 1; r <= ROUNDS; ++r)); do
  for side in base current; do
    bin="$ROOT/build/tests/sim_bench"
    [[ "$side" == base ]] && bin="$BASE_BUILD/tests/sim_bench"
    log "round $r/$ROUNDS: $side"
    "$bin" --benchmark_filter="$FILTER" --benchmark_repetitions="$REPS" \
      --benchmark_out="$OUT/run_${side}_$r.json" --benchmark_out_format=json >/dev/null 2>&1
  done
done

head="$(git -C "$ROOT" rev-parse --short HEAD)"
[[ -n "$(git -C "$ROOT" status --porcelain --untracked-files=no)" ]] && head="$head + uncommitted changes"
/usr/bin/python3 - "$OUT" "$base_rev" "$head" "$ROUNDS" "$REPS" <<'EOF'
import glob, json, statistics, sys
out, base_rev, head, rounds, reps = sys.argv[1:]
runs = {"base": {}, "current": {}}
for side in runs:
    for f in sorted(glob.glob(f"{out}/run_{side}_*.json")):
        for b in json.load(open(f))["benchmarks"]:
            if b.get("run_type") != "iteration":
                continue
            name = b.get("run_name", b["name"])
            v = b["x_real_time"] if "x_real_time" in b else 1e9 / b["cpu_time"] if b["time_unit"] == "ns" else None
            runs[side].setdefault(name, []).append((v, b.get("label", "")))
print(f"baseline {base_rev[:7]} vs current {head}, {rounds} rounds x {reps} "
      f"repetitions each, interleaved; median over the {int(rounds) * int(reps)} runs")
print(f"  {'benchmark':<26} {'label':<27} {'before':>10} {'after':>10} {'ratio':>7}")
for name in runs["base"]:
    if name not in runs["current"]:
        continue
    b = statistics.median(v for v, _ in runs["base"][name])
    c = statistics.median(v for v, _ in runs["current"][name])
    label = runs["current"][name][0][1]
    if "Flight" in name:
        print(f"  {name:<26} {label:<27} {b:>9.0f}x {c:>9.0f}x {c / b:>6.2f}x")
    else:
        print(f"  {name:<26} {'(model evaluations / s)':<27} {b / 1e6:>8.2f}M {c / 1e6:>8.2f}M {c / b:>6.2f}x")
EOF
