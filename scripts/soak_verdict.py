#!/usr/bin/python3
"""The verdict of a soak run (scripts/soak.sh): reads the run folder's final
reports (rt_sim.json, hil_server.json, fc_emulator.json), summaries
(*.summary.jsonl), the monitor's JSON lines (monitor.jsonl, when it ran) and
the RSS samples (rss.csv); prints one table of checks and exits 0 when every
check passes, 1 otherwise.

  soak_verdict.py DIR --duration S --summary-every S [--warmup 60] [--rss-bound-kib 1024]
                  [--exit-codes "rt_sim=0 hil_server=0 ..."] [--monitor yes|no]
"""
import argparse
import csv
import json
import math
import os
import sys


def load_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        return {"_error": f"{os.path.basename(path)}: {e}"}


def load_jsonl(path):
    rows = []
    try:
        with open(path) as f:
            for line in f:
                line = line.strip()
                if line:
                    try:
                        rows.append(json.loads(line))
                    except ValueError:
                        rows.append({"_bad_line": line[:80]})
    except OSError:
        pass
    return rows


def count_rows(d, base):
    """Data rows of DIR/base and its rotated files base.1, base.2, ...: lines
    that are not comments or the header, and how many of them do not have
    the header's column count (a torn row)."""
    rows = bad = 0
    names = [base] + sorted((n for n in os.listdir(d) if n.startswith(base + ".") and n[len(base) + 1:].isdigit()),
                            key=lambda n: int(n[len(base) + 1:]))
    for n in names:
        header = None
        with open(f"{d}/{n}", errors="replace") as f:
            for line in f:
                if line.startswith("#"):
                    continue
                cols = line.rstrip("\n").count(",") + 1
                if header is None:
                    header = cols
                    continue
                rows += 1
                if cols != header or not line.endswith("\n"):
                    bad += 1
    return rows, bad


def trend(ys):
    """Least-squares slope of ys against 0..n-1, its standard error, the mean."""
    n = len(ys)
    xm = (n - 1) / 2.0
    ym = sum(ys) / n
    sxx = sum((i - xm) ** 2 for i in range(n))
    slope = sum((i - xm) * (y - ym) for i, y in enumerate(ys)) / sxx
    resid = sum((y - ym - slope * (i - xm)) ** 2 for i, y in enumerate(ys))
    se = math.sqrt(resid / (n - 2) / sxx) if n > 2 else 0.0
    return slope, se, ym


class Verdict:
    def __init__(self):
        self.rows = []

    def check(self, name, ok, value, bound=""):
        self.rows.append((name, bool(ok), str(value), str(bound)))

    def info(self, name, value):
        self.rows.append((name, None, str(value), ""))

    def print(self):
        w = max(len(r[0]) for r in self.rows)
        wv = min(60, max(len(r[2]) for r in self.rows))
        print(f"Soak verdict")
        print(f"  {'check':<{w}}  {'value':<{wv}}  {'bound':<18}  result")
        for name, ok, value, bound in self.rows:
            res = "" if ok is None else ("PASS" if ok else "FAIL")
            print(f"  {name:<{w}}  {value:<{wv}}  {bound:<18}  {res}")
        failed = [r[0] for r in self.rows if r[1] is False]
        print(f"VERDICT: {'PASS' if not failed else 'FAIL'}"
              + ("" if not failed else f" ({len(failed)} failed: {', '.join(failed)})"))
        return not failed


def rss_series(path):
    """Per process: (t_s, VmRSS, VmRSS less the shared-memory pages) samples [KiB]."""
    series = {}
    try:
        with open(path) as f:
            for row in csv.DictReader(f):
                rss = int(row["rss_kib"])
                shm = int(row.get("shmem_kib") or 0)
                series.setdefault(row["process"], []).append((float(row["t_s"]), rss, rss - shm))
    except (OSError, KeyError, ValueError):
        pass
    return series


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--duration", type=float, required=True)
    ap.add_argument("--summary-every", type=float, required=True)
    ap.add_argument("--warmup", type=float, default=60.0)
    ap.add_argument("--rss-bound-kib", type=int, default=1024)
    ap.add_argument("--exit-codes", default="")
    ap.add_argument("--monitor", default="no")
    a = ap.parse_args()
    d = a.dir
    v = Verdict()

    r = load_json(f"{d}/rt_sim.json")
    h = load_json(f"{d}/hil_server.json")
    fc = load_json(f"{d}/fc_emulator.json")
    for name, j in (("rt_sim.json", r), ("hil_server.json", h), ("fc_emulator.json", fc)):
        if "_error" in j:
            v.check(f"report {name}", False, j["_error"])
    if any("_error" in j for j in (r, h, fc)):
        v.print()
        return 1
    g = lambda j, k: j.get(k, 0)

    # No crash.
    codes = dict(kv.split("=") for kv in a.exit_codes.split() if "=" in kv)
    for p in ("rt_sim", "hil_server", "fc_emulator") + (("monitor",) if a.monitor == "yes" else ()):
        v.check(f"{p} exit code", codes.get(p) == "0", codes.get(p, "missing"), "0")
    rate = r["rate_hz"]
    expected = int(round(a.duration * rate))
    v.check("rt_sim steps (no interruption)", r["steps"] == expected and not r["interrupted"],
            f"{r['steps']} of {expected}", f"= {expected}")

    # Every frame accounted for.
    pub = r["frames_published"]
    v.check("rt_sim frames: published + queue drops = steps", pub + r["frames_dropped"] == r["steps"],
            f"{pub} + {r['frames_dropped']} = {r['steps']}", "exact")
    taken, missed = g(h, "frames_taken"), g(h, "frames_missed")
    v.check("DDS hop: published = taken + missed by hil_server", pub == taken + missed,
            f"{pub} = {taken} + {missed}", "exact")
    v.check("hil_server: taken = sent to the FC", taken == h["frames_sent"], f"{taken} = {h['frames_sent']}",
            "exact")
    answered = h["on_time"] + h["late"]
    v.check("hil_server: sent = answered + lost", h["frames_sent"] == answered + h["lost"] and h["outstanding"] == 0,
            f"{h['frames_sent']} = {h['on_time']} + {h['late']} + {h['lost']} (outstanding {h['outstanding']})",
            "exact, none left")
    v.info("  lost / late replies", f"{h['lost']} / {h['late']}")

    # No row lost on the way to the files, counted in the files themselves:
    # the rows of the CSV and its rotated copies (a comment line and the
    # header are not rows) against what the writer says it left on disk.
    for label, base, j, on_disk, lost in (
            ("ground-truth CSV", "truth.csv", r, "truth_rows_on_disk", "truth_rows_lost"),
            ("latency log", "latency_log.csv", h, "log_rows_on_disk", "log_write_lost")):
        if not os.path.exists(f"{d}/{base}"):
            continue
        rows, bad = count_rows(d, base)
        v.check(f"{label}: rows in the files = rows the writer kept", rows == j.get(on_disk, -1) and bad == 0,
                f"{rows} (unparsable {bad}) = {j.get(on_disk, 'missing')}", "exact")
        v.check(f"{label}: rows lost to failed writes", j.get(lost, -1) == 0, j.get(lost, "missing"), "0")
    v.check("latency log: rows dropped for a full queue", h.get("log_dropped", -1) == 0, h.get("log_dropped"), "0")
    v.check("ground truth: samples dropped before the file", r.get("states_dropped", -1) == 0,
            r.get("states_dropped"), "0")
    v.check("FC got every frame sent", fc["datagrams"] == h["frames_sent"] and fc["valid"] == fc["datagrams"],
            f"{fc['datagrams']} datagrams, {fc['valid']} valid, of {h['frames_sent']}", "exact")
    classified = answered + h["after_loss"] + h["duplicate"] + h["unknown"] + h["wrong_run"]
    v.check("every FC reply reached hil_server", fc["replies"] == classified,
            f"{fc['replies']} = {answered} + after loss {h['after_loss']} + dup {h['duplicate']}"
            f" + unknown {h['unknown']}", "exact")
    # The DDS hops are best effort (KEEP_LAST 1, config/dds/xvert_qos.xml): a
    # reader stalled by the host may miss samples. Both ends count exactly,
    # so each loss is known; it is bounded, not required to be zero.
    back_lost = h["commands_published"] - r["commands_taken"]
    v.check("commands: published by hil_server = taken by rt_sim + lost",
            back_lost >= 0, f"{h['commands_published']} = {r['commands_taken']} + {back_lost}", "exact, lost >= 0")
    dds_lost = missed + max(back_lost, 0)
    v.check("DDS hops: samples lost (frames out + commands back)", dds_lost <= 0.005 * max(pub, 1),
            f"{missed} + {back_lost} = {100.0 * dds_lost / max(pub, 1):.3f} %", "<= 0.5 %")
    v.info("  commands applied in the loop (received by the last step)", r["commands_received"])
    v.check("latency log: a row per exchange, none dropped",
            h["log_dropped"] == 0 and h["log_rows"] >= h["frames_sent"],
            f"{h['log_rows']} rows, {h['log_dropped']} dropped, {h.get('log_rotations', 0)} rotations", ">= sent, 0")

    # The monitor's totals.
    if a.monitor == "yes":
        mon = [m for m in load_jsonl(f"{d}/monitor.jsonl") if isinstance(m, dict) and m.get("event")]
        final = [m for m in mon if m.get("event") == "final"] or mon[-1:]
        if not final:
            v.check("monitor: final line", False, "no JSON line")
        else:
            m = final[-1]
            link, loop = m.get("link") or {}, m.get("loop") or {}
            for k in ("frames_sent", "on_time", "late", "lost"):
                v.check(f"monitor link {k} = hil_server's", link.get(k) == h[k], f"{link.get(k)} = {h[k]}", "exact")
            v.check("monitor loop steps = rt_sim's", loop.get("steps") == r["steps"],
                    f"{loop.get('steps')} = {r['steps']}", "exact")
            v.check("monitor loop commands_received = rt_sim's", loop.get("commands_received") == r["commands_received"],
                    f"{loop.get('commands_received')} = {r['commands_received']}", "exact")
    else:
        v.info("monitor", "xvert_hil_monitor not built: totals not checked (hook in soak.sh)")

    # Summaries at the configured interval.
    n_expected = int(math.floor(a.duration / a.summary_every + 1e-9))
    for p in ("rt_sim", "hil_server", "fc_emulator"):
        rows = [s for s in load_jsonl(f"{d}/{p}.summary.jsonl") if s.get("type") == "summary"]
        periodic = [s for s in rows if not s.get("final")]
        finals = [s for s in rows if s.get("final")]
        spans = [s["window_s"] for s in periodic[1:]]  # the first window starts at the process's start
        bad = [x for x in spans if abs(x - a.summary_every) > max(2.0, 0.05 * a.summary_every)]
        ok = len(periodic) >= n_expected and len(finals) == 1 and not bad
        v.check(f"{p} summaries every {a.summary_every:g} s", ok,
                f"{len(periodic)} + final {len(finals)}; windows {min(spans, default=0):.1f}-{max(spans, default=0):.1f} s",
                f">= {n_expected}, +/-5 %")
    v.check("soak summaries: lines lost to failed writes",
            r.get("summary_lines_lost", -1) == 0 and h.get("summary_lines_lost", -1) == 0,
            f"rt_sim {r.get('summary_lines_lost', 'missing')}, hil_server {h.get('summary_lines_lost', 'missing')}"
            " (the emulator's: its exit code)", "0")
    reps = [s for s in load_jsonl(f"{d}/rt_sim.summary.jsonl") if s.get("type") == "repetition"]
    rep_expected = int(a.duration * rate) // int(round(85.0 * rate))
    if reps:
        worst = max(x["rms_q_mean"] for x in reps if x.get("valid"))
        v.info("maneuver repetitions (tracking per repetition)",
               f"{len(reps)}, RMS_q mean {min(x['rms_q_mean'] for x in reps if x.get('valid')):.4f}-{worst:.4f}, "
               f"ground contact in flight {sum(1 for x in reps if x.get('ground_contact_in_flight'))}")
    v.check("rt_sim repetitions flown", len(reps) >= rep_expected, len(reps), f">= {rep_expected}")
    # Repetitions are new flights (re-armed FC, vehicle back on its pad):
    # their metrics must not trend. A least-squares line through each
    # metric against the repetition index; the trend fails when its slope
    # is significant (|t| >= 3) and the drift it makes over the run exceeds
    # 15 % of the metric's mean. Fewer than 4 valid repetitions: no check.
    valid = [x for x in reps if x.get("valid")]
    for key in ("rms_q_mean", "mu_mean"):
        ys = [x[key] for x in valid]
        n = len(ys)
        if n < 4:
            v.info(f"trend of per-repetition {key}", f"{n} valid repetitions: too few for a trend")
            continue
        slope, se, mean = trend(ys)
        drift = slope * (n - 1)
        t = slope / se if se > 0 else (0.0 if slope == 0 else math.inf)
        ok = abs(t) < 3.0 or abs(drift) <= 0.15 * mean
        v.check(f"trend of per-repetition {key}", ok,
                f"slope {slope:+.2e}/rep (se {se:.1e}, t {t:+.1f}), drift {drift:+.2e} over {n} on mean {mean:.4f}",
                "|t|<3 or <=15 %")

    # Resident memory flat after the warm-up. The process's own pages
    # (VmRSS less RssShmem: heap, stacks, code and data) must not grow; the
    # pages of Fast DDS's shared-memory segments (/dev/shm, mapped by every
    # participant) come and go by a megabyte or two as its buffers cycle,
    # bounded by the segments' size: reported, not counted as growth.
    series = rss_series(f"{d}/rss.csv")
    for p in ("rt_sim", "hil_server", "fc_emulator") + (("monitor",) if a.monitor == "yes" else ()):
        s = series.get(p, [])
        after = [x for x in s if x[0] >= a.warmup]
        if not after:
            v.check(f"{p} RSS growth after {a.warmup:g} s", False, "no samples after the warm-up")
            continue
        base, peak, end = after[0][2], max(x[2] for x in after), after[-1][2]
        v.check(f"{p} RSS growth after {a.warmup:g} s (own pages)", peak - base < a.rss_bound_kib,
                f"{base} KiB at {after[0][0]:.0f} s, end {end}, peak {peak}: +{peak - base} KiB",
                f"< {a.rss_bound_kib} KiB")
        shm = [x[1] - x[2] for x in after]
        v.info(f"  {p} VmRSS at {after[0][0]:.0f} s / end; DDS shared-memory pages",
               f"{after[0][1]} / {after[-1][1]} KiB; {min(shm)}-{max(shm)} KiB")
    return 0 if v.print() else 1


if __name__ == "__main__":
    sys.exit(main())
