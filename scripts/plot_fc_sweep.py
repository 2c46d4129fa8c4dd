#!/usr/bin/python3
"""Plot FC-model mismatch sweeps of xvert_batch (--sweep-fc-scale PARAM:LO:HI:N).

Usage (Debian's python3, which has matplotlib and numpy):
    /usr/bin/python3 scripts/plot_fc_sweep.py --out DIR fc_sweep_g.csv [fc_sweep_inertia.csv ...]

Each CSV has one row per (controller, factor): the mean and p95 of RMS_q and mu over the plants
flown at that factor on the FC's model entry (rt_sim/apps/batch_campaign.cpp). Writes
DIR/fc_sweep_PARAM.png (one CSV) or DIR/fc_sweep.png (several): one row of panels per CSV, RMS_q
and mu against the factor, log-log.

One line is printed per file written. A missing or malformed CSV ends the script with exit
status 1 and a one-line error on stderr naming the file.
"""

import argparse
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLOURS = {"BNC": "tab:blue", "NDI": "tab:orange", "INDI": "tab:green"}
NEEDED = ["controller", "param", "factor", "n", "rms_q_mean", "rms_q_p95", "mu_mean", "mu_p95",
          "touched_ground_fraction"]


def fail(msg):
    print(f"plot_fc_sweep.py: {msg}", file=sys.stderr)
    sys.exit(1)


def read(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(l for l in f if not l.startswith("#")))
    except OSError as e:
        fail(f"{path}: {e.strerror}")
    if not rows:
        fail(f"{path}: no rows")
    missing = [c for c in NEEDED if c not in rows[0]]
    if missing:
        fail(f"{path}: missing column(s) {', '.join(missing)}")
    try:
        for r in rows:
            for k in NEEDED[2:]:
                r[k] = float(r[k])
    except ValueError as e:
        fail(f"{path}: {e}")
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("csvs", nargs="+")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    sweeps = [read(p) for p in a.csvs]
    fig, axes = plt.subplots(len(sweeps), 2, figsize=(10, 3.4 * len(sweeps)), squeeze=False)
    for row, rows in zip(axes, sweeps):
        param = rows[0]["param"]
        n = int(rows[0]["n"])
        for metric, ax in (("rms_q", row[0]), ("mu", row[1])):
            for c in dict.fromkeys(r["controller"] for r in rows):
                rs = [r for r in rows if r["controller"] == c]
                x = [r["factor"] for r in rs]
                ax.plot(x, [r[f"{metric}_mean"] for r in rs], "o-", color=COLOURS.get(c), label=f"{c} mean")
                if n > 1:
                    ax.plot(x, [r[f"{metric}_p95"] for r in rs], "--", color=COLOURS.get(c), lw=0.9,
                            label=f"{c} p95")
                crashed = [(r["factor"], r[f"{metric}_mean"]) for r in rs if r["touched_ground_fraction"] > 0]
                if crashed:
                    ax.plot(*zip(*crashed), "x", color="red", ms=9, mew=2)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.axvline(1.0, color="grey", lw=0.6, ls=":")
            ax.set_xlabel(f"FC's {param} / plant's (red x: some flights touched the ground)")
            ax.set_ylabel(metric)
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=7)
        row[0].set_title(f"FC's {param} scaled, {n} plant{'s' if n > 1 else ''} per point", fontsize=9)
    fig.tight_layout()
    name = f"fc_sweep_{sweeps[0][0]['param']}.png" if len(sweeps) == 1 else "fc_sweep.png"
    path = os.path.join(a.out, name)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
