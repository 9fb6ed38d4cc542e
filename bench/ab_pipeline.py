#!/usr/bin/env python3
"""Two or more builds' bench_pipeline in one run, alternated: medians of rounds, ratios to the first.

Each round runs every build's bench_pipeline once over the same cases (--filter), the builds in a fresh
random order each round, one repetition each, so the machine's drifts fall on every build alike (these
2-core machines are shared and noisy). Prints one Markdown row per case: fps, p50 and p99 (us, the
bench's counters) of each build, medians over the rounds, and each later build's fps and p99 as a ratio
to the first build's. The load average (/proc/loadavg) before and after is printed under the table.

Usage: bench/ab_pipeline.py [--filter REGEX] [--rounds 9] [--data DIR] NAME=BENCH_PIPELINE NAME=... 
  e.g. bench/ab_pipeline.py --rounds 9 main=/tmp/main/bench_pipeline new=build/bench/bench_pipeline
"""
import argparse
import collections
import json
import os
import random
import statistics
import subprocess
import sys
import tempfile

DEFAULT_FILTER = r"^pipeline/(320x240|640x480)/tracking/(serial|graph_tokens[124])/iterations"


def load():
    with open("/proc/loadavg") as f:
        return f.read().split()[0]


def run_once(binary, case_filter, data, out):
    env = dict(os.environ)
    if data:
        env["HEADTRACK_DATA"] = data
    cmd = [binary, f"--benchmark_filter={case_filter}", f"--benchmark_out={out}", "--benchmark_out_format=json"]
    done = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        sys.exit(f"ab_pipeline: {binary} failed (exit {done.returncode}):\n{done.stderr[-2000:]}")
    with open(out) as f:
        return json.load(f)["benchmarks"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--filter", default=DEFAULT_FILTER, help="bench_pipeline --benchmark_filter")
    ap.add_argument("--rounds", type=int, default=9, help="rounds (each build once a round; default 9)")
    ap.add_argument("--data", default=os.environ.get("HEADTRACK_DATA", ""), help="HEADTRACK_DATA for the runs")
    ap.add_argument("builds", nargs="+", help="NAME=PATH of a bench_pipeline binary; the first is the baseline")
    a = ap.parse_args()
    if a.rounds < 1:
        ap.error("--rounds: at least 1")
    builds = []
    for spec in a.builds:
        name, sep, path = spec.partition("=")
        if not sep or not name or not path:
            ap.error(f"build '{spec}': expected NAME=PATH")
        if not (os.path.isfile(path) and os.access(path, os.X_OK)):
            ap.error(f"build '{spec}': {path} is not an executable file")
        builds.append((name, path))
    if len(builds) < 2:
        ap.error("give at least two builds (NAME=PATH NAME=PATH)")

    rows = collections.defaultdict(lambda: collections.defaultdict(list))  # case -> build -> [(fps, p50, p99)]
    before = load()
    with tempfile.TemporaryDirectory(prefix="ab_pipeline.") as tmp:
        for r in range(a.rounds):
            order = builds[:]
            random.shuffle(order)
            for name, path in order:
                for b in run_once(path, a.filter, a.data, os.path.join(tmp, f"{name}.{r}.json")):
                    case = b["name"].replace("/iterations:1/manual_time", "").removeprefix("pipeline/")
                    rows[case][name].append((b.get("fps", 0.0), b.get("p50_us", 0.0), b.get("p99_us", 0.0)))
            print(f"round {r + 1} of {a.rounds} done", file=sys.stderr)
    after = load()
    if not rows:
        sys.exit(f"ab_pipeline: no case matches --filter {a.filter}")

    base = builds[0][0]
    head = ["case"]
    for name, _ in builds:
        head += [f"{name} fps", f"{name} p50 us", f"{name} p99 us"]
    for name, _ in builds[1:]:
        head += [f"fps {name}/{base}", f"p99 {name}/{base}"]
    print("| " + " | ".join(head) + " |")
    print("|---" + "|---:" * (len(head) - 1) + "|")
    for case, by in rows.items():
        med = {n: [statistics.median(x[i] for x in by[n]) for i in range(3)] for n, _ in builds if by[n]}
        if len(med) != len(builds):
            continue
        cells = [case]
        for name, _ in builds:
            fps, p50, p99 = med[name]
            cells += [f"{fps:,.0f}", f"{p50:.1f}", f"{p99:,.0f}"]
        for name, _ in builds[1:]:
            fb, pb = med[base][0], med[base][2]
            cells += [f"{med[name][0] / fb:.2f}" if fb else "-", f"{med[name][2] / pb:.2f}" if pb else "-"]
        print("| " + " | ".join(cells) + " |")
    print(f"\nMedians of {a.rounds} rounds; load average {before} before, {after} after.")


if __name__ == "__main__":
    main()
