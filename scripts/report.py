#!/usr/bin/python3
"""Turns a run folder of the HITL loop (scripts/hitl_loop.sh, scripts/soak.sh)
into PNG plots, each carrying the run's metadata:

  rtt.png          FC-link round trip: histogram and complementary CDF with
                   p50 / p90 / p99 / p99.9 / max markers
  timeline.png     RTT percentiles and RFC 3550 jitter over time: per second
                   from the latency log(s); for a soak run, per summary window
                   over the hours (hil_server.summary.jsonl)
  command_age.png  the age of the command the plant applied (steps), and the
                   frame -> command time distribution
  wakeup.png       the simulator loop's wake-up latency histogram beside
                   cyclictest's (cyclictest.hist in the folder, as
                   scripts/rt_latency_compare.sh --out DIR leaves it)
  tracking.png     q against q_ref and the attitude error angle (truth.csv)
  actuators.png    the commands the plant applied and the rotor speeds
  soak.png         soak runs: resident memory per process, wake-up and RTT per
                   window, tracking metrics per repetition

  /usr/bin/python3 scripts/report.py RUN_DIR [--out DIR] [--dpi 80]

Inputs (any missing one is said so on its plot, never an error): rt_sim.json,
hil_server.json, fc_emulator.json, latency_log.csv (+ .1, .2 ... rotated),
truth.csv (+ rotated), *.summary.jsonl, rss.csv, run_info.json,
cyclictest.hist.
"""
import argparse
import glob
import json
import math
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402,F401
import numpy as np  # noqa: E402

PCTS = [(50, "p50"), (90, "p90"), (99, "p99"), (99.9, "p99.9")]
COLORS = {"p50": "tab:green", "p90": "tab:olive", "p99": "tab:orange", "p99.9": "tab:red", "max": "black"}


def load_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def load_jsonl(path):
    out = []
    try:
        with open(path) as f:
            for line in f:
                try:
                    out.append(json.loads(line))
                except ValueError:
                    pass
    except OSError:
        pass
    return out


def rotated(path):
    """path.K ... path.1, path: oldest first (RotatingFile's naming)."""
    files = []
    for p in glob.glob(path + ".*"):
        m = re.fullmatch(re.escape(path) + r"\.(\d+)", p)
        if m:
            files.append((int(m.group(1)), p))
    files = [p for _, p in sorted(files, reverse=True)]
    if os.path.exists(path):
        files.append(path)
    return files


# ---- run metadata ------------------------------------------------------------

def metadata_lines(run):
    r, fc, info = run["rt_sim"] or {}, run["fc"] or {}, run["info"] or {}
    m = r.get("metadata", {})
    dds = r.get("dds", {})
    git = m.get("git_revision") or info.get("git_revision") or "unknown"
    if info.get("git_revision") and m.get("git_revision") and info["git_revision"] != m["git_revision"]:
        git = f"{info['git_revision']} (built {m['git_revision']})"
    fc_sched = f"SCHED_FIFO {fc.get('priority')}" if fc.get("sched_fifo") else "SCHED_OTHER"
    line1 = (f"host {m.get('hostname', '?')}, kernel {m.get('kernel_release', '?')}, preemption "
             f"{m.get('preemption', '?')}, governor {m.get('cpu_governor', '?')}, {m.get('cpus', '?')} CPUs "
             f"({m.get('cpu_model', '?')})")
    line2 = (f"rt_sim {r.get('mode', '?')} {r.get('rate_hz', '?')} Hz SCHED_FIFO {r.get('priority', '?')} cpu "
             f"{r.get('cpu', '?')}, DDS threads cpu {r.get('dds_cpu', '?')}; fc_emulator {fc_sched}; "
             f"{m.get('dds_version', 'Fast DDS ?')}, QoS {dds.get('qos_profile', '?')} "
             f"({os.path.basename(dds.get('qos_file', '') or 'built-in')}{', SHM' if dds.get('shared_memory') else ''})")
    line3 = f"config {r.get('config_hash', '?')}, git {git}, started {m.get('wall_clock_start_utc', '?')}"
    return [line1, line2, line3]


def finish(fig, run, path, dpi, title):
    fig.suptitle(f"{title}  [{os.path.basename(os.path.abspath(run['dir']))}]", fontsize=11, x=0.01, ha="left")
    lines = metadata_lines(run)
    fig.text(0.01, 0.005, "\n".join(lines), fontsize=6.5, family="monospace", va="bottom", ha="left", color="0.25")
    fig.tight_layout(rect=(0, 0.075, 1, 0.95))
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    print(f"report: {path} ({os.path.getsize(path) // 1024} KiB)")


def no_data(ax, text):
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=9, color="tab:red", wrap=True)
    ax.set_xticks([])
    ax.set_yticks([])


# ---- inputs --------------------------------------------------------------------

def read_latency_logs(d):
    """The latency log(s): arrays of send time [s], RTT [us] (NaN when lost), lost flag."""
    send, rtt, lost = [], [], []
    files = rotated(os.path.join(d, "latency_log.csv"))
    for path in files:
        with open(path) as f:
            header = None
            for line in f:
                if line.startswith("#"):
                    continue
                if header is None:
                    header = line.strip().split(",")
                    i_send, i_rtt, i_cls = header.index("send_ns"), header.index("rtt_ns"), header.index("class")
                    continue
                p = line.split(",")
                cls = p[i_cls]
                if cls == "lost":
                    send.append(float(p[i_send]) if p[i_send] != "0" else math.nan)
                    rtt.append(math.nan)
                    lost.append(True)
                elif cls in ("on_time", "late"):
                    send.append(float(p[i_send]))
                    rtt.append(float(p[i_rtt]) * 1e-3)
                    lost.append(False)
    send = np.array(send) * 1e-9
    return files, send, np.array(rtt), np.array(lost, dtype=bool)


def read_truth(d):
    files = rotated(os.path.join(d, "truth.csv"))
    cols, rows = None, []
    for path in files:
        with open(path) as f:
            header = f.readline().strip().split(",")
            if cols is None:
                cols = header
            for line in f:
                p = line.split(",")
                if len(p) == len(cols):
                    rows.append(p)
    if not rows:
        return files, None
    a = np.array(rows, dtype=float)
    return files, {c: a[:, i] for i, c in enumerate(cols)}


def full_windows(rows):
    """Summary windows to plot: the last, partial one only if it is long enough to mean something."""
    if len(rows) < 2:
        return rows
    typical = float(np.median([x["window_s"] for x in rows]))
    return [x for x in rows if not x.get("final") or x["window_s"] >= 0.5 * typical]


def load_run(d):
    return {
        "dir": d,
        "rt_sim": load_json(os.path.join(d, "rt_sim.json")),
        "hil": load_json(os.path.join(d, "hil_server.json")),
        "fc": load_json(os.path.join(d, "fc_emulator.json")),
        "info": load_json(os.path.join(d, "run_info.json")),
        "sum_rt": full_windows([s for s in load_jsonl(os.path.join(d, "rt_sim.summary.jsonl"))
                                if s.get("type") == "summary"]),
        "reps": [s for s in load_jsonl(os.path.join(d, "rt_sim.summary.jsonl")) if s.get("type") == "repetition"],
        "sum_hil": full_windows([s for s in load_jsonl(os.path.join(d, "hil_server.summary.jsonl"))
                                 if s.get("type") == "summary"]),
        "sum_fc": full_windows([s for s in load_jsonl(os.path.join(d, "fc_emulator.summary.jsonl"))
                                if s.get("type") == "summary"]),
    }


def pct_markers(ax, values, vertical=True, unit="us"):
    for p, name in PCTS:
        x = np.percentile(values, p)
        ax.axvline(x, color=COLORS[name], lw=1.2, ls="--", label=f"{name} {x:.1f} {unit}")
    mx = float(np.max(values))
    ax.axvline(mx, color=COLORS["max"], lw=1.0, ls=":", label=f"max {mx:.1f} {unit}")


def log_bins(lo, hi, n=120):
    lo = max(lo, 1.0)
    return np.logspace(math.log10(lo), math.log10(max(hi, lo * 1.01)), n)


# ---- figures -------------------------------------------------------------------

def fig_rtt(run, lat, out, dpi):
    files, send, rtt, lost = lat
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.6))
    ok = rtt[~np.isnan(rtt)]
    if ok.size == 0:
        no_data(a1, "no latency log (latency_log.csv) with answered frames in this run folder")
        no_data(a2, "")
    else:
        bins = log_bins(ok.min() * 0.9, ok.max() * 1.1)
        a1.hist(ok, bins=bins, color="tab:blue", alpha=0.8)
        a1.set_xscale("log")
        a1.set_yscale("log")
        pct_markers(a1, ok)
        a1.set_xlabel("round trip, server send -> reply receive [us] (log)")
        a1.set_ylabel("exchanges per bin (log)")
        a1.legend(fontsize=7, loc="upper right")
        a1.grid(True, which="both", alpha=0.3)
        s = np.sort(ok)
        ccdf = 1.0 - np.arange(1, s.size + 1) / s.size
        ccdf[-1] = 1.0 / s.size  # keep the maximum on a log axis
        a2.plot(s, ccdf, color="tab:blue", lw=1.3)
        for p, name in PCTS:
            x = np.percentile(ok, p)
            a2.plot([x], [1 - p / 100.0], "o", color=COLORS[name], label=f"{name} {x:.1f} us")
        a2.plot([s[-1]], [ccdf[-1]], "s", color="black", label=f"max {s[-1]:.1f} us")
        a2.set_xscale("log")
        a2.set_yscale("log")
        a2.set_xlabel("round trip [us] (log)")
        a2.set_ylabel("fraction of exchanges slower (1 - CDF, log)")
        a2.grid(True, which="both", alpha=0.3)
        a2.legend(fontsize=7, loc="lower left")
        n_lost = int(lost.sum())
        h = run["hil"] or {}
        a2.set_title(f"{ok.size} answered, {n_lost} lost, {h.get('late', '?')} late; "
                     f"{len(files)} log file(s)", fontsize=9)
        a1.set_title(f"RTT histogram (FC link, {os.path.basename(files[-1]) if files else ''})", fontsize=9)
    finish(fig, run, os.path.join(out, "rtt.png"), dpi, "FC link round trip: histogram and CDF")


def rfc3550_jitter(rtt):
    j, out, prev = 0.0, np.empty(rtt.size), None
    for i, x in enumerate(rtt):
        if not math.isnan(x):
            if prev is not None:
                j += (abs(x - prev) - j) / 16.0
            prev = x
        out[i] = j
    return out


def window_step(ax, s, values, scale, **kw):
    """Per-window values as horizontal segments from each window's start to its end."""
    ends = np.array([x["elapsed_s"] for x in s]) / scale
    start = (s[0]["elapsed_s"] - s[0]["window_s"]) / scale
    ax.step(np.concatenate([[start], ends]), np.concatenate([[values[0]], values]), where="pre", **kw)


def fig_timeline(run, lat, out, dpi):
    files, send, rtt, lost = lat
    soak = len(run["sum_hil"]) >= 2
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    if soak:
        s = [x for x in run["sum_hil"]]
        t_end = np.array([x["elapsed_s"] for x in s])
        unit, scale = ("h", 3600.0) if t_end[-1] > 3 * 3600 else ("min", 60.0)
        t = t_end / scale
        for key, name in (("p50_ns", "p50"), ("p90_ns", "p90"), ("p99_ns", "p99"), ("p999_ns", "p99.9"),
                          ("max_ns", "max")):
            window_step(a1, s, [x["window"]["rtt"][key] * 1e-3 for x in s], scale, color=COLORS[name], label=name)
        a1.set_yscale("log")
        a1.set_ylabel("RTT per summary window [us] (log)")
        lost_w = [x["window"]["lost"] for x in s]
        late_w = [x["window"]["late"] for x in s]
        a1.set_title(f"{len(s)} summary windows of {np.median([x['window_s'] for x in s]):.0f} s; lost per window: "
                     f"max {max(lost_w)}, total {sum(lost_w)}; late total {sum(late_w)}", fontsize=9)
        a2.plot(t, [x["jitter_ns"] * 1e-3 for x in s], "o-", ms=3, color="tab:purple",
                label="RFC 3550 jitter at the window's end")
        window_step(a2, s, [(x["window"]["rtt"]["p99_ns"] - x["window"]["rtt"]["p50_ns"]) * 1e-3 for x in s], scale,
                    color="tab:gray", label="p99 - p50 of the window")
        a2.set_xlabel(f"time since the server started [{unit}]")
    elif rtt.size and np.isfinite(send).any():
        t0 = np.nanmin(send)
        ts = send - t0
        span = float(np.nanmax(ts))
        # Windows of a round length, at most about 150 of them.
        win = next((w for w in (0.1, 0.2, 0.5, 1, 2, 5, 10, 30, 60, 300, 600) if span / w <= 150), 3600)
        sec = np.floor(ts[~np.isnan(rtt)] / win).astype(int)
        ok = rtt[~np.isnan(rtt)]
        n = sec.max() + 1
        order = np.argsort(sec, kind="stable")
        bounds = np.searchsorted(sec[order], np.arange(n + 1))
        for p, name in PCTS + [(100, "max")]:
            v = np.full(n, np.nan)
            for k in range(n):
                w = ok[order[bounds[k]:bounds[k + 1]]]
                if w.size:
                    v[k] = np.percentile(w, p)
            a1.step(np.arange(n + 1) * win, np.append(v, v[-1]), where="post", color=COLORS[name], label=name, lw=1)
        lost_t = ts[lost & ~np.isnan(ts)]
        if lost_t.size:
            a1.plot(lost_t, np.full(lost_t.size, np.nanmax(ok)), "x", color="tab:red", label=f"lost ({lost_t.size})")
        a1.set_yscale("log")
        a1.set_ylabel(f"RTT per {win:g} s window [us] (log)")
        a1.set_title(f"{ok.size} exchanges from {len(files)} latency log file(s)", fontsize=9)
        a2.plot(ts, rfc3550_jitter(rtt), color="tab:purple", lw=1, label="RFC 3550 jitter of the RTT")
        a2.set_xlabel("time since the first logged frame [s]")
    else:
        no_data(a1, "no latency log and no server summaries in this run folder")
    a1.grid(True, which="both", alpha=0.3)
    a1.legend(fontsize=7, loc="upper right", ncol=3)
    a2.set_ylabel("jitter [us]")
    a2.grid(True, alpha=0.3)
    if a2.lines:
        a2.legend(fontsize=7, loc="upper right")
    finish(fig, run, os.path.join(out, "timeline.png"), dpi,
           "RTT and jitter over time" + (" (soak: per summary window)" if soak else ""))


def fig_command_age(run, out, dpi):
    r = run["rt_sim"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.6))
    if not r:
        no_data(a1, "no rt_sim.json in this run folder")
        no_data(a2, "")
    else:
        hist = np.array(r["command_age_hist"], dtype=float)
        total = hist.sum() + r.get("no_command_steps", 0)
        period_ms = 1000.0 / r["rate_hz"]
        x = np.arange(hist.size)
        a1.bar(x, 100.0 * hist / max(total, 1), color="tab:blue")
        for i, v in enumerate(hist):
            if v:
                a1.text(i, 100.0 * v / total * 1.3, f"{100.0 * v / total:.3g} % ({int(v)})", ha="center",
                        va="bottom", fontsize=6.5, rotation=90)
        a1.set_yscale("log")
        a1.set_ylim(top=3e3)
        a1.set_xticks(x)
        a1.set_xticklabels([f"{i}" + ("+" if i == hist.size - 1 else "") for i in x], fontsize=7)
        a1.set_xlabel(f"command age when applied [steps of {period_ms:.0f} ms]")
        a1.set_ylabel("share of steps [%] (log)")
        a1.set_title(f"{int(total)} steps, {r.get('no_command_steps', 0)} without any command", fontsize=9)
        a1.grid(True, axis="y", which="both", alpha=0.3)
        names = [("command_dds_back", "DDS hop back"), ("command_wait", "wait until applied"),
                 ("frame_to_command", "frame -> command (whole loop)")]
        h = run["hil"] or {}
        rows = [("dds_hop_out", "DDS hop out", h.get("dds_hop_out")), ("rtt", "FC link RTT", h.get("rtt"))]
        rows += [(k, n, r.get(k)) for k, n in names]
        rows = [x for x in rows if x[2] and x[2].get("count")]
        ys = np.arange(len(rows))[::-1]
        for y, (_, name, s) in zip(ys, rows):
            lo, p50, p99, p999, mx = (s[k] * 1e-3 for k in ("min_ns", "p50_ns", "p99_ns", "p999_ns", "max_ns"))
            a2.plot([max(lo, 0.5), mx], [y, y], color="0.7", lw=1)
            a2.plot([p50], [y], "o", color=COLORS["p50"])
            a2.plot([p99], [y], "o", color=COLORS["p99"])
            a2.plot([p999], [y], "o", color=COLORS["p99.9"])
            a2.plot([mx], [y], "|", color="black", ms=10)
        a2.set_yticks(ys)
        a2.set_yticklabels([x[1] for x in rows], fontsize=8)
        a2.set_xscale("log")
        a2.axvline(period_ms * 1e3, color="tab:red", lw=0.8, ls="--", label=f"one period {period_ms:.0f} ms")
        a2.plot([], [], "o", color=COLORS["p50"], label="p50")
        a2.plot([], [], "o", color=COLORS["p99"], label="p99")
        a2.plot([], [], "o", color=COLORS["p99.9"], label="p99.9")
        a2.plot([], [], "|", color="black", label="min - max")
        a2.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.0, 1.0))
        a2.set_xlabel("[us] (log)")
        a2.set_title("where a frame's loop spends its time", fontsize=9)
        a2.grid(True, which="both", axis="x", alpha=0.3)
    finish(fig, run, os.path.join(out, "command_age.png"), dpi, "Command age distribution")


def read_cyclictest(d):
    path = os.path.join(d, "cyclictest.hist")
    if not os.path.exists(path):
        return None
    us, n, overflow, mx = [], [], 0, None
    for line in open(path):
        if line.startswith("#"):
            if "Histogram Overflows" in line:
                overflow = int(line.split(":")[1].split()[0])
            if line.startswith("# Max Latencies"):
                mx = int(line.split(":")[1].split()[0])
            continue
        p = line.split()
        if len(p) >= 2 and int(p[1]) > 0:
            us.append(int(p[0]))
            n.append(int(p[1]))
    return {"us": np.array(us, dtype=float), "n": np.array(n, dtype=float), "overflow": overflow, "max": mx}


def weighted_pct(x, w, p):
    c = np.cumsum(w)
    return float(x[np.searchsorted(c, p / 100.0 * c[-1])])


def fig_wakeup(run, out, dpi):
    r = run["rt_sim"]
    cyc = read_cyclictest(run["dir"])
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.6))
    data = []
    if r and r.get("wakeup_hist"):
        b = np.array(r["wakeup_hist"], dtype=float)
        data.append(("xvert_rt_sim loop", (b[:, 0] + b[:, 1] / 2) * 1e-3, b[:, 2], r["wakeup_latency"]["max_ns"] * 1e-3,
                     f"SCHED_FIFO {r.get('priority')}, cpu {r.get('cpu')}"))
    if cyc is not None and cyc["n"].size:
        data.append(("cyclictest", cyc["us"], cyc["n"], float(cyc["max"] or cyc["us"].max()),
                     f"{int(cyc['overflow'])} overflows"))
    lo = min([x[1].min() for x in data], default=1.0)
    hi = max([x[3] for x in data], default=10.0)
    bins = log_bins(max(lo * 0.8, 1.0), hi * 1.2, 100)
    for ax, name in zip(axes, ("xvert_rt_sim loop", "cyclictest")):
        d = [x for x in data if x[0] == name]
        if not d:
            no_data(ax, "no wake-up histogram in rt_sim.json" if name != "cyclictest" else
                    "no cyclictest data in this run folder:\nrun scripts/rt_latency_compare.sh D CPU PRIO --out "
                    "RUN_DIR\n(it leaves cyclictest.hist there)")
            ax.set_title(name, fontsize=9)
            continue
        _, x, w, mx, note = d[0]
        ax.hist(np.maximum(x, 1.0), bins=bins, weights=w, color="tab:blue" if name != "cyclictest" else "tab:gray")
        for p, pn in PCTS:
            v = weighted_pct(x, w, p)
            ax.axvline(v, color=COLORS[pn], ls="--", lw=1.2, label=f"{pn} {v:.0f} us")
        ax.axvline(mx, color="black", ls=":", lw=1, label=f"max {mx:.0f} us")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wake-up latency [us] (log)")
        ax.set_title(f"{name}: {int(w.sum())} wake-ups ({note})", fontsize=9)
        ax.set_xlim(bins[0], bins[-1])
        ax.set_ylabel("wake-ups per bin (log)")
        ax.legend(fontsize=7, loc="upper right")
        ax.grid(True, which="both", alpha=0.3)
    finish(fig, run, os.path.join(out, "wakeup.png"), dpi, "Wake-up latency: the simulator loop beside cyclictest")


def select_flight(run, t):
    """The flight to plot: the whole run, or a soak's last complete repetition
    of the maneuver. Returns (columns, time in the maneuver [s], label)."""
    rate = (run["rt_sim"] or {}).get("rate_hz", 200.0)
    rep = int(round(85.0 * rate))
    seq = t["seq"]
    if seq.size <= rep * 1.05:
        return t, t["sim_time_s"], "the whole run"
    last_start = (int(seq[-1]) + 1) // rep * rep - rep
    sel = (seq >= last_start) & (seq < last_start + rep)
    if sel.sum() < rep * 0.9:  # rotated away: the newest 85 s
        sel = seq > seq[-1] - rep
        last_start = int(seq[sel][0])
    t = {k: v[sel] for k, v in t.items()}
    label = f"repetition {last_start // rep + 1} (steps {last_start}-{last_start + rep - 1})"
    return t, (t["seq"] % rep + 1) / rate, label


def fig_tracking(run, truth, out, dpi):
    files, t = truth
    fig, axes = plt.subplots(4, 1, figsize=(10, 7), sharex=True)
    if t is None or "qref0" not in t:
        no_data(axes[0], "no truth.csv with q_ref columns in this run folder")
        finish(fig, run, os.path.join(out, "tracking.png"), dpi, "Attitude tracking")
        return
    t, time, label = select_flight(run, t)
    for i, ax in enumerate(axes[:3]):
        ax.plot(time, t[f"qref{i + 1}"], color="0.3", lw=1, ls="--", label=f"q{i + 1} ref")
        ax.plot(time, t[f"q{i + 1}"], color=f"C{i}", lw=1, label=f"q{i + 1}")
        ax.set_ylabel(f"q{i + 1}")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    dot = np.abs(sum(t[f"q{i}"] * t[f"qref{i}"] for i in range(4)))
    err = np.degrees(2 * np.arccos(np.clip(dot, 0, 1)))
    axes[3].plot(time, err, color="tab:red", lw=1)
    axes[3].set_ylabel("attitude error [deg]")
    axes[3].set_xlabel("time in the maneuver [s]")
    axes[3].grid(True, alpha=0.3)
    r = run["rt_sim"] or {}
    tr = r.get("tracking") or {}
    reps = run["reps"]
    txt = f"{label}; "
    if tr:
        txt += f"RMS_q {tr['rms_q'][0]:.4f} {tr['rms_q'][1]:.4f} {tr['rms_q'][2]:.4f} (mean {tr['rms_q_mean']:.4f})"
    elif reps:
        v = reps[-1]
        txt += f"{len(reps)} repetitions; the last: RMS_q mean {v['rms_q_mean']:.4f}, mu mean {v['mu_mean']:.4f}"
    axes[0].set_title(txt, fontsize=9)
    finish(fig, run, os.path.join(out, "tracking.png"), dpi, "Attitude tracking: q against q_ref (Hamilton, body-to-NED)")


def fig_actuators(run, truth, out, dpi):
    files, t = truth
    fig, axes = plt.subplots(3, 1, figsize=(10, 6.5), sharex=True)
    if t is None or "delta_a_rad" not in t:
        no_data(axes[0], "no truth.csv with the applied command columns in this run folder")
        finish(fig, run, os.path.join(out, "actuators.png"), dpi, "Actuators")
        return
    t, time, label = select_flight(run, t)
    axes[0].plot(time, np.degrees(t["delta_a_rad"]), lw=0.8, label="delta_a")
    axes[0].plot(time, np.degrees(t["delta_e_rad"]), lw=0.8, label="delta_e")
    axes[0].set_ylabel("elevon commands [deg]")
    axes[1].plot(time, t["tau_r"], lw=0.8, color="tab:green", label="tau_r (differential throttle)")
    axes[1].set_ylabel("tau_r [-]")
    axes[2].plot(time, t["omega_r_radps"], lw=0.8, label="omega right")
    axes[2].plot(time, t["omega_l_radps"], lw=0.8, label="omega left")
    axes[2].set_ylabel("rotor speed [rad/s]")
    axes[2].set_xlabel("time in the maneuver [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    age = t["command_age_steps"]
    axes[0].set_title(f"{label}: commands the plant applied (zero-order hold); command age median {np.median(age):.0f}, "
                      f"max {age.max():.0f} steps", fontsize=9)
    finish(fig, run, os.path.join(out, "actuators.png"), dpi, "Actuators: applied commands and rotor speeds")


def fig_soak(run, out, dpi):
    rss = {}
    path = os.path.join(run["dir"], "rss.csv")
    if os.path.exists(path):
        import csv
        for row in csv.DictReader(open(path)):
            v = int(row["rss_kib"])
            rss.setdefault(row["process"], []).append((float(row["t_s"]), v, v - int(row.get("shmem_kib") or 0)))
    if not run["sum_rt"] and not rss:
        return
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5))
    ax = axes[0][0]
    top = 0.0
    for i, (name, s) in enumerate(sorted(rss.items())):
        s = np.array(s, dtype=float)
        late = s[s[:, 0] >= 60.0]
        b, bv = (late[0, 2], late[0, 1]) if late.size else (s[0, 2], s[0, 1])
        ax.plot(s[:, 0] / 60.0, s[:, 2] - b, color=f"C{i}", label=f"{name} ({b / 1024:.1f} MiB at 1 min)")
        ax.plot(s[:, 0] / 60.0, s[:, 1] - bv, color=f"C{i}", lw=0.6, ls=":")
        if late.size:
            top = max(top, float((late[:, 2] - b).max()), float((late[:, 1] - bv).max()))
    ax.plot([], [], color="0.4", lw=0.6, ls=":", label="dotted: VmRSS incl. DDS shared memory")
    ax.axhline(1024, color="tab:red", ls="--", lw=0.8, label="+1 MiB bound")
    ax.set_ylim(-1536, max(1536, top * 1.3))  # the start-up ramp is off scale
    ax.axvline(1.0, color="0.5", ls=":", lw=0.8)
    ax.set_ylabel("own RSS - its value at 1 min [KiB]")
    ax.set_xlabel("time [min]")
    ax.set_title("resident memory: VmRSS less RssShmem (solid), VmRSS (dotted)", fontsize=9)
    ax.legend(fontsize=6.5, loc="upper left")
    ax.grid(True, alpha=0.3)
    ax = axes[0][1]
    s = run["sum_rt"]
    if s:
        for key, name in (("p50_ns", "p50"), ("p99_ns", "p99"), ("p999_ns", "p99.9"), ("max_ns", "max")):
            window_step(ax, s, [x["window"]["wakeup"][key] * 1e-3 for x in s], 60.0, color=COLORS[name], label=name)
        ax.set_yscale("log")
        ax.set_title("rt_sim wake-up latency per summary window", fontsize=9)
        ax.set_ylabel("[us] (log)")
        ax.set_xlabel("time [min]")
        ax.legend(fontsize=7, ncol=2)
        ax.grid(True, which="both", alpha=0.3)
    ax = axes[1][0]
    s = run["sum_hil"]
    if s:
        t = np.array([x["elapsed_s"] for x in s]) / 60.0
        ax.bar(t, [x["window"]["frames_sent"] for x in s], width=0.4 * np.median(np.diff(t)) if t.size > 1 else 0.5,
               color="tab:blue", label="frames sent")
        ax2 = ax.twinx()
        ax2.plot(t, [x["window"]["lost"] for x in s], "o-", color="tab:red", label="lost")
        ax2.plot(t, [x["window"]["late"] for x in s], "s-", color="tab:orange", label="late")
        ax2.set_ylabel("lost / late per window")
        ax2.set_ylim(bottom=0, top=max(1, max(max(x["window"]["lost"], x["window"]["late"]) for x in s) * 1.2))
        ax.set_ylabel("frames per window")
        ax.set_xlabel("time [min]")
        ax.set_title("hil_server counts per summary window", fontsize=9)
        ax.legend(fontsize=7, loc="lower left")
        ax2.legend(fontsize=7, loc="lower right")
    ax = axes[1][1]
    reps = [x for x in run["reps"] if x.get("valid")]
    if reps:
        n = np.arange(1, len(reps) + 1)
        ax.plot(n, [x["rms_q_mean"] for x in reps], "o-", label="RMS_q mean")
        ax.plot(n, [x["mu_mean"] for x in reps], "s-", label="mu mean")
        ax.set_xlabel("repetition of the benchmark maneuver")
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
        ax.set_ylim(bottom=0)
        ax.set_title("tracking metrics (62)-(63) per repetition", fontsize=9)
        ax.legend(fontsize=7)
        ax.grid(True, alpha=0.3)
    else:
        no_data(ax, "no completed repetition")
    finish(fig, run, os.path.join(out, "soak.png"), dpi, "Soak: memory, per-window latency and tracking")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir")
    ap.add_argument("--out", help="where the PNGs go (default: RUN_DIR/report)")
    ap.add_argument("--dpi", type=int, default=80)
    a = ap.parse_args()
    out = a.out or os.path.join(a.run_dir, "report")
    os.makedirs(out, exist_ok=True)
    run = load_run(a.run_dir)
    if run["rt_sim"] is None and run["hil"] is None:
        print(f"report: {a.run_dir}: neither rt_sim.json nor hil_server.json; is this a run folder?", file=sys.stderr)
        return 2
    lat = read_latency_logs(a.run_dir)
    truth = read_truth(a.run_dir)
    fig_rtt(run, lat, out, a.dpi)
    fig_timeline(run, lat, out, a.dpi)
    fig_command_age(run, out, a.dpi)
    fig_wakeup(run, out, a.dpi)
    fig_tracking(run, truth, out, a.dpi)
    fig_actuators(run, truth, out, a.dpi)
    fig_soak(run, out, a.dpi)
    return 0


if __name__ == "__main__":
    sys.exit(main())
