#!/usr/bin/python3
"""The delay-margin figure: mean RMS_q and mean mu against a constant command
delay, one column per controller, one line per gain set, from the CSV of
`xvert_hil_tune margin --csv`. Points not flown (ground contact in flight, or
mean RMS_q over the threshold) are not joined: they are marked with an x on
the top edge, and each set's margin (the largest delay up to which every
point was flown) is a dashed vertical line.

    /usr/bin/python3 scripts/plot_margin.py margin.csv margin.png [--title T]
"""
import argparse
import csv
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("csv")
    ap.add_argument("png")
    ap.add_argument("--title", default="Delay margin (batch closed loop, constant command delay)")
    a = ap.parse_args()

    data = defaultdict(lambda: defaultdict(list))  # controller -> gains -> rows
    with open(a.csv) as f:
        for r in csv.DictReader(f):
            data[r["controller"]][r["gains"]].append(
                (float(r["delay_ms"]), float(r["rms_q_mean"]), float(r["mu_mean"]), r["flown"] == "1"))
    ctrls = [c for c in ("BNC", "NDI", "INDI") if c in data]
    if not ctrls:
        raise SystemExit(f"{a.csv}: no rows")
    fig, axes = plt.subplots(2, len(ctrls), figsize=(4.2 * len(ctrls), 6.2), squeeze=False, sharex=True)
    styles = {"sim": ("tab:blue", "-"), "hitl": ("tab:orange", "-")}
    for j, c in enumerate(ctrls):
        for k, (gains, rows) in enumerate(sorted(data[c].items())):
            rows.sort()
            color, ls = styles.get(gains, ("tab:green", "-"))
            margin = None
            for d, _, _, flown in rows:
                if not flown:
                    break
                margin = d
            at_end = margin is not None and margin >= rows[-1][0]
            label = f"{gains} (margin {'none' if margin is None else ('>= ' if at_end else '') + f'{margin:g} ms'})"
            for i, (col, ylab) in enumerate(((1, "mean RMS_q"), (2, "mean mu"))):
                ax = axes[i][j]
                xs = [r[0] if r[3] else float("nan") for r in rows]
                ys = [r[col] if r[3] else float("nan") for r in rows]
                ax.plot(xs, ys, ls, color=color, marker="o", ms=3, label=label if i == 0 else None)
                if margin is not None and margin < rows[-1][0]:
                    ax.axvline(margin, color=color, ls="--", lw=0.8)
                ax.set_ylabel(ylab)
                ax.grid(True, alpha=0.3)
        for i in range(2):
            ax = axes[i][j]
            ax.set_ylim(bottom=0)
            for k, (gains, rows) in enumerate(sorted(data[c].items())):
                color, _ = styles.get(gains, ("tab:green", "-"))
                crashed = [r[0] for r in rows if not r[3]]
                # x in data units, y in axes units: on the top edge.
                ax.plot(crashed, [0.97 - 0.04 * k] * len(crashed), "x", color=color, transform=ax.get_xaxis_transform())
        axes[0][j].set_title(c)
        axes[0][j].legend(fontsize=7, loc="upper left")
        axes[1][j].set_xlabel("command delay [ms]")
    fig.suptitle(a.title + "\nx on the top edge: not flown (ground contact in flight or RMS_q over the threshold)",
                 fontsize=9)
    fig.subplots_adjust(left=0.07, right=0.98, top=0.88, bottom=0.09, wspace=0.28, hspace=0.08)
    fig.savefig(a.png, dpi=80)
    print(f"wrote {a.png}")


if __name__ == "__main__":
    main()
