#!/usr/bin/python3
"""Plot a Monte Carlo campaign of xvert_batch (--dispersions FILE --samples N).

Usage (Debian's python3, which has matplotlib and numpy):
    /usr/bin/python3 scripts/plot_mc.py --out DIR mc_samples.csv mc_sensitivity.csv

mc_samples.csv has one row per flight (controller, sample, its metrics, its plant's dispersed
values); mc_sensitivity.csv one row per (parameter, controller, metric) with Spearman's rho
(rt_sim/apps/batch_campaign.cpp). Writes into DIR:

    mc_distribution.png  the empirical distribution (CDF) of RMS_q and mu per controller
    mc_sensitivity.png   Spearman's rho of RMS_q and mu with the values of the parameters that matter
                         most, and with their distance from the nominal

One line is printed per file written. A missing or malformed CSV ends the script with exit
status 1 and a one-line error on stderr naming the file.
"""

import argparse
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

COLOURS = {"BNC": "tab:blue", "NDI": "tab:orange", "INDI": "tab:green"}


def fail(msg):
    print(f"plot_mc.py: {msg}", file=sys.stderr)
    sys.exit(1)


def read_rows(path, needed):
    try:
        with open(path, newline="") as f:
            lines = [l for l in f if not l.startswith("#")]
    except OSError as e:
        fail(f"{path}: {e.strerror}")
    rows = list(csv.DictReader(lines))
    if not rows:
        fail(f"{path}: no rows")
    missing = [c for c in needed if c not in rows[0]]
    if missing:
        fail(f"{path}: missing column(s) {', '.join(missing)}")
    return rows


def number(path, row, key):
    try:
        return float(row[key])
    except (TypeError, ValueError):
        fail(f"{path}: column {key}: not a number: {row[key]!r}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("samples_csv")
    ap.add_argument("sensitivity_csv")
    ap.add_argument("--top", type=int, default=12, help="parameters shown in the sensitivity plot")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)

    rows = read_rows(a.samples_csv, ["controller", "rms_q", "mu", "touched_ground"])
    ctrls = list(dict.fromkeys(r["controller"] for r in rows))
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for metric, ax, label in (("rms_q", axes[0], "RMS_q (mean of 3 axes)"), ("mu", axes[1], "mu (mean of 3 inputs)")):
        for c in ctrls:
            v = np.array([number(a.samples_csv, r, metric) for r in rows if r["controller"] == c])
            v = np.sort(np.where(np.isfinite(v), v, np.inf))
            touched = sum(int(r["touched_ground"]) for r in rows if r["controller"] == c)
            p = (np.arange(len(v)) + 1) / len(v)
            ax.step(v[np.isfinite(v)], p[np.isfinite(v)], where="post", color=COLOURS.get(c),
                    label=f"{c} (touched ground {touched}/{len(v)})")
        ax.set_xscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel("fraction of plants")
        ax.axhline(0.95, color="grey", lw=0.6, ls=":")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    fig.suptitle(f"Monte Carlo: {len(rows) // max(1, len(ctrls))} dispersed plants per controller", fontsize=10)
    fig.tight_layout()
    path = os.path.join(a.out, "mc_distribution.png")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    print(f"wrote {path}")

    sens = read_rows(a.sensitivity_csv, ["parameter", "controller", "metric", "rho", "rho_abs_deviation"])
    params = list(dict.fromkeys(r["parameter"] for r in sens))
    rho = {}
    for r in sens:
        rho[(r["parameter"], r["controller"], r["metric"], "rho")] = number(a.sensitivity_csv, r, "rho")
        rho[(r["parameter"], r["controller"], r["metric"], "abs")] = number(a.sensitivity_csv, r, "rho_abs_deviation")

    def strength(p):
        vals = [abs(rho.get((p, c, m, w), 0.0)) for c in ctrls for m in ("rms_q", "mu") for w in ("rho", "abs")]
        vals = [x for x in vals if not math.isnan(x)]
        return max(vals) if vals else 0.0

    top = sorted(params, key=strength, reverse=True)[: a.top]
    n = len(rows) // max(1, len(ctrls))
    level = 1.96 / math.sqrt(max(1, n - 1))
    fig, axes = plt.subplots(1, 4, figsize=(15, 0.35 * len(top) + 1.6), sharey=True)
    y = np.arange(len(top))
    h = 0.8 / max(1, len(ctrls))
    panels = (("rms_q", "rho", "RMS_q: rho with the value"), ("rms_q", "abs", "RMS_q: rho with |value - nominal|"),
              ("mu", "rho", "mu: rho with the value"), ("mu", "abs", "mu: rho with |value - nominal|"))
    for (metric, which, title), ax in zip(panels, axes):
        for i, c in enumerate(ctrls):
            v = [rho.get((p, c, metric, which), float("nan")) for p in top]
            ax.barh(y + (i - (len(ctrls) - 1) / 2) * h, v, height=h, color=COLOURS.get(c), label=c)
        for x in (-level, level):
            ax.axvline(x, color="grey", lw=0.6, ls=":")
        ax.axvline(0, color="black", lw=0.6)
        ax.set_xlim(-1, 1)
        ax.set_title(title, fontsize=9)
        ax.grid(True, axis="x", alpha=0.3)
    axes[0].set_yticks(y)
    axes[0].set_yticklabels(top, fontsize=8)
    axes[0].invert_yaxis()
    axes[-1].legend(fontsize=8, loc="lower right")
    fig.suptitle(f"Spearman rank correlation, {n} plants (dotted: the 5 % level of no correlation)", fontsize=10)
    fig.tight_layout()
    path = os.path.join(a.out, "mc_sensitivity.png")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
