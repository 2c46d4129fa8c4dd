#!/usr/bin/python3
"""Summarise the campaigns of scripts/experimental_mc.sh against the paper's Tables 3 and 4.

Usage (Debian's python3, which has matplotlib and numpy):
    /usr/bin/python3 scripts/experimental_mc.py --cases out/experimental_mc/cases.txt --samples N --png FILE

cases.txt has one line per campaign, "name|path of its mc_samples.csv|its extra options". Prints,
per controller and case, the p5, p50 and p95 of the flights' mean RMS_q (62) and mu (63), the
percentile rank of the paper's value among the flights (the share of flights below it: 100 % means
the real flight was worse than every simulated one) and how many flights touched the ground; draws
the p5-p95 bands beside the paper's values into FILE.
"""

import argparse
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

# Tables 3 and 4 of the paper (experimental flight), mean over the axes / the inputs.
PAPER = {"BNC": (0.0220, 0.0095), "NDI": (0.0150, 0.0104), "INDI": (0.0285, 0.0020)}
CONTROLLERS = ["BNC", "NDI", "INDI"]


def read_samples(path):
    rows = {}
    try:
        with open(path, newline="") as f:
            lines = [line for line in f if not line.startswith("#")]
    except OSError as e:
        sys.exit(f"experimental_mc.py: {path}: {e.strerror}")
    for r in csv.DictReader(lines):
        rows.setdefault(r["controller"], []).append(
            (float(r["rms_q"]), float(r["mu"]), r["touched_ground"] == "1"))
    return rows


def rank(values, x):
    return 100.0 * np.mean(np.asarray(values) < x)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", required=True)
    ap.add_argument("--samples", type=int, required=True)
    ap.add_argument("--png", required=True)
    a = ap.parse_args()
    cases = []
    with open(a.cases) as f:
        for line in f:
            name, path, _ = line.rstrip("\n").split("|")
            cases.append((name, read_samples(path)))

    print(f"Experimental maneuver (5.3), exp gains (5.4), {a.samples} flights per case and controller; "
          "metrics over 13 s <= t <= 23 s;")
    print("p5/p50/p95 over the flights (those that touched the ground included); 'paper at': share of "
          "flights below the paper's value (Tables 3 and 4)")
    bands = {}
    for c in CONTROLLERS:
        pq, pm = PAPER[c]
        print(f"\n{c}: paper RMS_q {pq:.4f}, mu {pm:.4f}")
        print(f"  {'case':<22} {'RMS_q p5':>8} {'p50':>7} {'p95':>7} {'paper at':>8}   "
              f"{'mu p5':>7} {'p50':>7} {'p95':>7} {'paper at':>8}   ground")
        for name, rows in cases:
            s = rows.get(c, [])
            if not s:
                continue
            q = np.array([x[0] for x in s])
            m = np.array([x[1] for x in s])
            g = sum(x[2] for x in s)
            qp = np.nanpercentile(q, [5, 50, 95])
            mp = np.nanpercentile(m, [5, 50, 95])
            bands.setdefault(c, []).append((name, qp, mp))
            print(f"  {name:<22} {qp[0]:8.4f} {qp[1]:7.4f} {qp[2]:7.4f} {rank(q, pq):7.0f}%   "
                  f"{mp[0]:7.4f} {mp[1]:7.4f} {mp[2]:7.4f} {rank(m, pm):7.0f}%   {g}/{len(s)}")

    fig, axes = plt.subplots(2, 3, figsize=(14, 7), sharey=True)
    for j, c in enumerate(CONTROLLERS):
        for i, (label, idx) in enumerate((("mean RMS_q (62)", 1), ("mean mu (63)", 2))):
            ax = axes[i][j]
            for k, b in enumerate(bands.get(c, [])):
                lo, med, hi = b[idx]
                ax.plot([lo, hi], [k, k], color="tab:blue", lw=3)
                ax.plot([med], [k], "o", color="tab:blue")
            ax.axvline(PAPER[c][idx - 1], color="tab:red", ls="--", label="paper (Tables 3, 4)")
            ax.set_xscale("log")
            ax.set_title(f"{c}: {label}")
            ax.grid(True, which="both", alpha=0.3)
            if j == 0:
                ax.set_yticks(range(len(cases)))
                ax.set_yticklabels([n for n, _ in cases])
            if i == 0 and j == 0:
                ax.legend(loc="lower right", fontsize=8)
    axes[0][0].invert_yaxis()
    fig.suptitle(f"Experimental maneuver, exp gains: p5-p95 (dot: p50) of {a.samples} flights per case")
    fig.tight_layout()
    fig.savefig(a.png, dpi=90)
    print(f"\nwrote {a.png}")


if __name__ == "__main__":
    main()
