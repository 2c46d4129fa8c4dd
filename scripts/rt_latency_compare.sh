#!/usr/bin/env bash
# Wake-up latency of the simulator's real-time loop beside cyclictest's, in
# one go, with the same period (5 ms), SCHED_FIFO priority, CPU and duration:
# first cyclictest (rt-tests), then xvert_rt_sim in SIL real-time mode. Prints
# both distributions and the ratio of rt_sim's p99 to cyclictest's p99
# (target: at most 1.2).
#   scripts/rt_latency_compare.sh [duration_s=60] [cpu=1] [priority=80] [--out DIR]
# --out DIR keeps both distributions there (cyclictest.hist, cyclictest.txt,
# rt_sim_wakeup.json) for scripts/report.py's wake-up plot.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
KEEP=""
ARGS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --out) KEEP=$2; shift 2 ;;
    *) ARGS+=("$1"); shift ;;
  esac
done
set -- "${ARGS[@]+"${ARGS[@]}"}"
D=${1:-60}
CPU=${2:-1}
PRIO=${3:-80}
bash "$ROOT/scripts/setup.sh" >&2
if [ "$(id -u)" -ne 0 ]; then
  echo "rt_latency_compare: needs root for SCHED_FIFO and mlockall; not run" >&2
  exit 77
fi
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT

echo "[compare] cyclictest -m -p $PRIO -i 5000 -a $CPU -t 1 -D ${D}s (histogram, 1 us bins)" >&2
cyclictest -m -p "$PRIO" -i 5000 -a "$CPU" -t 1 -D "${D}s" -q -h 100000 --histfile="$OUT/cyclic.hist" >"$OUT/cyclic.txt"
echo "[compare] xvert_rt_sim --mode sil --duration $D --priority $PRIO --cpu $CPU" >&2
"$ROOT/build/rt_sim/xvert_rt_sim" --mode sil --duration "$D" --priority "$PRIO" --cpu "$CPU" --quiet \
  --partition "latency_compare_$$" --report-json "$OUT/rt.json" >"$OUT/rt.txt"
if [ -n "$KEEP" ]; then
  mkdir -p "$KEEP"
  cp "$OUT/cyclic.hist" "$KEEP/cyclictest.hist"
  cp "$OUT/cyclic.txt" "$KEEP/cyclictest.txt"
  cp "$OUT/rt.json" "$KEEP/rt_sim_wakeup.json"
fi

/usr/bin/python3 - "$OUT/cyclic.hist" "$OUT/rt.json" "$D" "$CPU" "$PRIO" <<'PY'
import json, sys
hist_path, rt_path, d, cpu, prio = sys.argv[1:6]
# cyclictest histogram: "<us> <count>" rows for one thread; overflows noted.
bins, overflow, max_us = [], 0, None
for line in open(hist_path):
    if line.startswith('#'):
        if 'Histogram Overflows' in line:
            overflow = int(line.split(':')[1].split()[0])
        if line.startswith('# Max Latencies'):
            max_us = int(line.split(':')[1].split()[0])
        continue
    parts = line.split()
    if len(parts) >= 2:
        bins.append((int(parts[0]), int(parts[1])))
n = sum(c for _, c in bins) + overflow
def pct(p):
    target, acc = p / 100.0 * n, 0
    for us, c in bins:
        acc += c
        if acc >= target:
            return float(us)
    return float(max_us)
cyc = {'n': n, 'min': float(next(us for us, c in bins if c)), 'p50': pct(50), 'p90': pct(90), 'p99': pct(99),
       'p99.9': pct(99.9), 'max': float(max_us)}
r = json.load(open(rt_path))
w = r['wakeup_latency']
rt = {'n': w['count'], 'min': w['min_ns'] / 1e3, 'p50': w['p50_ns'] / 1e3, 'p90': w['p90_ns'] / 1e3,
      'p99': w['p99_ns'] / 1e3, 'p99.9': w['p999_ns'] / 1e3, 'max': w['max_ns'] / 1e3}
print(f"Wake-up latency, period 5 ms, SCHED_FIFO {prio}, cpu {cpu}, {d} s each, run one after the other")
print(f"kernel {r['metadata'].get('kernel_release', '?')}, preemption {r['metadata'].get('preemption', '?')}; "
      f"rt_sim real-time granted: {r['realtime']}")
print(f"  {'[us]':<12}{'n':>8}{'min':>9}{'p50':>9}{'p90':>9}{'p99':>9}{'p99.9':>9}{'max':>10}")
for name, s in (('cyclictest', cyc), ('rt_sim', rt)):
    print(f"  {name:<12}{s['n']:>8}{s['min']:>9.1f}{s['p50']:>9.1f}{s['p90']:>9.1f}{s['p99']:>9.1f}"
          f"{s['p99.9']:>9.1f}{s['max']:>10.1f}")
ratio = rt['p99'] / cyc['p99'] if cyc['p99'] > 0 else float('inf')
print(f"  ratio rt_sim p99 / cyclictest p99 = {ratio:.2f} (target <= 1.2); "
      f"rt_sim overruns {r['overruns']}, missed deadlines {r['missed_deadlines']}")
PY
