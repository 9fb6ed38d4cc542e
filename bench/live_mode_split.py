#!/usr/bin/env python3
"""camera -> output latency of live runs split by the tracker's mode (issue 13 item 5).

For each latency log (track --latency-log with --camera-clock realtime): the frames processed after the
warm-up (the first W frames by frame id, as latency-report --warmup W), latency = output_ns - camera_ns,
p50 / p99 / max overall and per mode (recognize, track, pending: out while a recognition ran apart),
the share of frames per mode, and which modes the frames over the overall p99 were in. A frame in the
first k frames after a recognize frame counts as "after recognize +k" in the tail (queued behind it).

Usage: bench/live_mode_split.py [--warmup 200] LOG [LOG ...]
"""
import argparse
import csv
import statistics


def pct(xs, q):
    xs = sorted(xs)
    if not xs:
        return float("nan")
    i = min(len(xs) - 1, max(0, int(round(q / 100 * (len(xs) - 1)))))
    return xs[i]


def split(path, warmup):
    rows = [l for l in open(path) if not l.startswith("#")]
    recs = sorted(csv.DictReader(rows), key=lambda r: int(r["frame_id"]))[warmup:]
    done = [r for r in recs if not r["drop"] and r["output_ns"] not in ("", "-1")]
    lat = [(int(r["output_ns"]) - int(r["camera_ns"])) / 1e6 for r in done]
    modes = [r["mode"] for r in done]
    p99 = pct(lat, 99)
    out = {"frames": len(done), "dropped": len(recs) - len(done), "p50": pct(lat, 50), "p99": p99,
           "max": max(lat) if lat else float("nan"), "by_mode": {}, "tail": {}}
    for m in sorted(set(modes)):
        xs = [x for x, mm in zip(lat, modes) if mm == m]
        out["by_mode"][m] = (len(xs), pct(xs, 50), pct(xs, 99))
    since = 99
    for x, m in zip(lat, modes):
        since = 0 if m == "recognize" else since + 1
        if x > p99:
            key = m if m != "track" or since > 3 else f"track, +{since} after recognize"
            out["tail"][key] = out["tail"].get(key, 0) + 1
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--warmup", type=int, default=200)
    p.add_argument("logs", nargs="+")
    a = p.parse_args()
    for log in a.logs:
        s = split(log, a.warmup)
        modes = "; ".join(f"{m} {n} ({100 * n / max(1, s['frames']):.1f} %) p50 {p50:.2f} p99 {p99:.2f}"
                          for m, (n, p50, p99) in s["by_mode"].items())
        tail = ", ".join(f"{k} {v}" for k, v in sorted(s["tail"].items()))
        print(f"{log}: {s['frames']} frames ({s['dropped']} dropped), camera -> output p50 {s['p50']:.2f} "
              f"p99 {s['p99']:.2f} max {s['max']:.2f} ms | {modes} | over p99: {tail}")


if __name__ == "__main__":
    main()
