#!/usr/bin/env python3
"""Live tracking with regions of interest at raised frame rates (issue 6, thesis 7.2): medians of runs.

Needs root (a network namespace, scripts/netns). For each configuration (--fps F, and --roi-fps R with
--roi-margin M, or the full frame without regions) and each run: `headtrack fake-cameras --recording
REC --fps F` in the namespace, `headtrack track --input aravis:127.0.0.1,127.0.0.2 --frames N
--camera-clock realtime --latency-log ...`, then `headtrack latency-report --warmup W`. Per run it keeps
the load average (uptime) before and after, and prints one Markdown row per configuration with the
medians of the runs and the ratios against the first configuration (the full-frame baseline).

  pairs/s: pairs read after the warm-up / the camera-time span they cover (their camera timestamps);
  at R: the share of all pairs read that the end report counts at the region rate.
  region changes, moves while streaming, acquisition restarts: the end report's (each camera counted).
A configuration R:locked serves cameras whose offsets are locked while they stream (fake-cameras
--lock-offsets), so every change of region, moves included, restarts them (the path before moves).
A configuration R:rt (full:rt for the full frame) runs every thread that matters SCHED_FIFO: the fake
cameras at 20 (fake-cameras --realtime 20), track's stream and reading threads at 30 and its graph
workers at 29 (track --realtime 30). Needs root, as the namespace does. R:apart runs track
--recognize-apart (recognition beside the frames); variants combine with +, e.g. full:rt+apart.

Usage: bench/live_roi_bench.py --headtrack BIN --recording REC --profiles DIR --user U --out DIR
       [--runs 3] [--frames 2000] [--warmup 200] [--configs full,400,500,500:locked] [--fps 200] [--margin 48]
"""
import argparse
import csv
import os
import re
import signal
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NETNS = os.path.join(ROOT, "scripts", "netns")


def load():
    return open("/proc/loadavg").read().split()[0]


def in_ns(ns, argv, **kw):
    return subprocess.Popen([NETNS, "exec", ns] + argv, **kw)


def camera_span_rates(latency_csv, warmup):
    """Pairs read per second of camera time after the warm-up: over the whole span, and outside gaps
    (intervals of GAP_NS or more between consecutive pairs read, left out: a restart for a new region
    size, the fake camera looking at its acquisition flag every 100 ms while stopped, makes one; moves
    are taken while streaming; such gaps of about 100 ms also come without any change of region, at the
    full frame too, not explained); and the number of such gaps."""
    rows = [l for l in open(latency_csv) if not l.startswith("#")]
    recs = sorted(csv.DictReader(rows), key=lambda r: int(r["frame_id"]))
    ts = [int(r["camera_ns"]) for r in recs[warmup:]]
    if len(ts) < 2 or ts[-1] <= ts[0]:
        return 0.0, 0.0, 0
    deltas = [b - a for a, b in zip(ts, ts[1:])]
    held = [d for d in deltas if d < GAP_NS]
    return ((len(ts) - 1) / ((ts[-1] - ts[0]) / 1e9), len(held) / (sum(held) / 1e9) if held else 0.0,
            len(deltas) - len(held))


GAP_NS = 50_000_000


def one_run(a, ns, config, k):
    tag = f"{config.replace(':', '-')}-{k}"
    out = os.path.join(a.out, tag)
    os.makedirs(out, exist_ok=True)
    cams_log = open(os.path.join(out, "cams.log"), "w")
    rate, _, variant = config.partition(":")
    variants = set(variant.split("+")) - {""}
    unknown = variants - {"locked", "rt", "camhigh", "apart"}
    if unknown:
        sys.exit(f"configuration {config}: unknown variant '{'+'.join(sorted(unknown))}' "
                 "(locked, rt, camhigh, apart)")
    cams_argv = [a.headtrack, "fake-cameras", "--recording", a.recording, "--fps", str(a.fps)]
    realtime = "rt" in variants
    if "locked" in variants:  # cameras that refuse moves while streaming: every change restarts them
        cams_argv.append("--lock-offsets")
    if realtime:  # SCHED_FIFO: fake cameras at 20, track's stream and reading threads 30, workers 29
        # camhigh: the fake cameras at 40, over track's threads, so that a camera sends a whole frame
        # before the receiving thread it wakes (on the same two cores) can preempt it.
        cams_argv += ["--realtime", "40" if "camhigh" in variants else "20"]
    cams = in_ns(ns, cams_argv, stdout=cams_log, stderr=subprocess.STDOUT)
    for _ in range(200):
        if "serving until" in open(os.path.join(out, "cams.log")).read():
            break
        time.sleep(0.05)
    lat = os.path.join(out, "lat.csv")
    argv = [a.headtrack, "track", "--input", "aravis:127.0.0.1,127.0.0.2", "--fps", str(a.fps), "--calib",
            os.path.join(a.recording, "calib.yml"), "--user", a.user, "--profiles", a.profiles, "--frames",
            str(a.frames), "--udp", "127.0.0.1:5555", "--latency-log", lat, "--camera-clock", "realtime"]
    if rate != "full":
        argv += ["--roi-margin", str(a.margin), "--roi-fps", rate]
    if realtime:
        argv += ["--realtime", "30"]
    if "apart" in variants:  # recognition on a thread of its own beside the frames (issue 13 item 5)
        argv.append("--recognize-apart")
    before = load()
    track = in_ns(ns, argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    text = track.communicate()[0]
    after = load()
    open(os.path.join(out, "track.log"), "w").write(text)
    # scripts/netns exec and `ip netns exec` exec the command: this pid is the fake-cameras process
    cams.send_signal(signal.SIGTERM)
    cams.wait()
    if track.returncode != 0:
        sys.exit(f"{tag}: headtrack track failed:\n{text}")
    rep = subprocess.run([a.headtrack, "latency-report", lat, "--out", os.path.join(out, "report"), "--warmup",
                          str(a.warmup)], capture_output=True, text=True, check=True).stdout
    m = re.search(r"\| end to end: camera -> output \| \d+ \| (-?[\d.]+) \| -?[\d.]+ \| (-?[\d.]+) \|", rep)
    if m is None:
        sys.exit(f"{tag}: no camera -> output row in the latency report of {lat}")
    if float(m.group(1)) < 0:
        sys.exit(f"{tag}: camera -> output is negative ({float(m.group(1)) / 1000:.1f} ms p50) in {lat}: the fake "
                 "cameras' real-time clock and this run's disagree (is CLOCK_REALTIME being stepped or slewed?)")
    recv = re.search(r"capture: received left (\d+) right (\d+), paired (\d+), dropped (\d+) \(.*unpaired (\d+)",
                     text)
    head = re.search(r"graph: (\d+) pairs read, (\d+) processed, (\d+) dropped", text)
    changes = re.search(r"capture: (\d+) region changes", text)
    moves = re.search(r"capture: (\d+) region moves while streaming, (\d+) acquisition restarts", text)
    at_rate = 0
    region_rate = config.partition(":")[0]
    for rate, pairs in re.findall(r"capture: at ([\d.]+) fps \(cameras took [^)]*\): (\d+) pairs", text):
        if region_rate != "full" and float(rate) == float(region_rate):
            at_rate = int(pairs)
    received = int(recv.group(1)) + int(recv.group(2))
    span = camera_span_rates(lat, a.warmup)
    return {
        "load": f"{before}/{after}",
        "pairs_s": span[0],
        "held_pairs_s": span[1],
        "gaps": span[2],
        "p50": float(m.group(1)) / 1000,
        "p99": float(m.group(2)) / 1000,
        "unpaired": 100.0 * int(recv.group(5)) / max(1, received),
        "no_token": int(head.group(3)),
        "at_rate": 100.0 * at_rate / max(1, int(recv.group(3))),
        "region_changes": int(changes.group(1)),
        "moves": int(moves.group(1)),
        "restarts": int(moves.group(2)),
    }


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--headtrack", required=True)
    p.add_argument("--recording", required=True)
    p.add_argument("--profiles", required=True)
    p.add_argument("--user", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--frames", type=int, default=2000)
    p.add_argument("--warmup", type=int, default=200)
    p.add_argument("--fps", type=float, default=200)
    p.add_argument("--margin", type=int, default=48)
    p.add_argument("--configs", default="full,400,500,1000")
    a = p.parse_args()
    a.headtrack = os.path.abspath(a.headtrack)
    a.recording = os.path.abspath(a.recording)
    a.profiles = os.path.abspath(a.profiles)
    a.out = os.path.abspath(a.out)
    configs = a.configs.split(",")
    ns = f"htroib-{os.getpid()}"
    subprocess.run([NETNS, "create", ns], check=True)
    results = {c: [] for c in configs}
    try:
        for k in range(a.runs):  # configurations interleaved, so load drifts hit them alike
            for c in configs:
                r = one_run(a, ns, c, k)
                results[c].append(r)
                print(f"{c} run {k}: {r}", flush=True)
    finally:
        subprocess.run([NETNS, "delete", ns], check=False)

    def med(c, key):
        return statistics.median(r[key] for r in results[c])

    base = configs[0]
    print(f"\n| --roi-fps | load (before/after, per run) | pairs/s overall (x {base}) | pairs/s outside gaps "
          f">= 50 ms (x {base}) | gaps >= 50 ms | camera -> output p50 / p99 ms (x {base}) | pairs at the region "
          f"rate | camera frames unpaired | dropped at the head (no_token) | region changes | of those moves "
          f"while streaming | acquisition restarts |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for c in configs:
        loads = ", ".join(r["load"] for r in results[c])
        at_rate = "-" if c.partition(":")[0] == "full" else f"{med(c, 'at_rate'):.0f} %"

        def ratio(key):
            return med(c, key) / med(base, key)

        print(f"| {c} | {loads} | {med(c, 'pairs_s'):.0f} ({ratio('pairs_s'):.2f}) | {med(c, 'held_pairs_s'):.0f} "
              f"({ratio('held_pairs_s'):.2f}) | {med(c, 'gaps'):.0f} | {med(c, 'p50'):.1f} / {med(c, 'p99'):.1f} "
              f"({ratio('p50'):.2f} / {ratio('p99'):.2f}) | {at_rate} | {med(c, 'unpaired'):.0f} % | "
              f"{med(c, 'no_token'):.0f} of {a.frames} | {med(c, 'region_changes'):.0f} | {med(c, 'moves'):.0f} | "
              f"{med(c, 'restarts'):.0f} |")


if __name__ == "__main__":
    signal.signal(signal.SIGINT, signal.default_int_handler)
    main()
