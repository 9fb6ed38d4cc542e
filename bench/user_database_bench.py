#!/usr/bin/env python3
"""The user database (issue 17 item 1), measured on simulated recordings through the headtrack CLI.

Two splits of ORL faces (stages/sim/face_sets.hpp): tune (subjects s1-s20) and report (s21-s40, held
out: nothing is tuned on it). In each split three users are trained (ORL view 1 on the training
trajectory, 512 frames), into one profiles folder with one background snapshot, and tracked with
`track --user all`:
  - trained recordings: each trained user (a later view, 8-10) on sweep-x, ruler-xyz and sweep-y: the
    right user must be named in at least 99 % of the locked frames; a locked frame counts as right only
    when the window is on that user (the truth's face box), and the table says apart a wrong name and
    the right name off the face;
  - untrained recordings: six untrained people of the split as the target: nobody may be named.
The rejection threshold (track --config's identification_ratio) is measured on the tune split's
untrained recordings only (`--measure`: every frame recognized with the thresholds open; the lowest
ratio of an untrained face), then both splits are run with the default config. `--cost`: recognition
time with 1, 2 and 3 users (medians of --reps runs).

  bench/user_database_bench.py --binary build/apps/headtrack/headtrack --work /tmp/ud [--data DIR]
      [--measure | --cost] [--splits tune,report]
"""
import argparse
import csv
import os
import re
import subprocess
import sys
from pathlib import Path

SPLITS = {
    # users (trained), untrained targets
    "tune": ([1, 2, 3], [4, 5, 6, 7, 8, 9]),
    "report": ([21, 22, 23], [24, 25, 26, 27, 28, 29]),
}
BACKGROUND = {"tune": "middlebury:tsukuba", "report": "middlebury:cones"}


def run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        sys.exit(f"failed ({r.returncode}): {' '.join(map(str, cmd))}\n{r.stderr}")
    return r.stdout


def truth_rows(path):
    rows = {}
    with open(path) as f:
        lines = [l for l in f if not l.startswith("#")]
    for r in csv.DictReader(lines):
        rows.setdefault(int(r["frame"]), []).append(r)
    return rows


def simulate(h, data, out, args):
    if (out / "meta.yml").exists():
        return
    run([h, "-q", "simulate", "--out", out, "--data", data, "--force"] + args)


def prepare(h, data, work, split):
    users, _ = SPLITS[split]
    bg = BACKGROUND[split]
    prof = work / split / "profiles"
    prof.mkdir(parents=True, exist_ok=True)
    for s in users:
        rec = work / split / f"train_s{s}"
        simulate(h, data, rec, ["--target", f"orl:{s}/1", "--trajectory", "training", "--background", bg,
                                "--seed", str(s)])
        if (prof / f"s{s}" / "profile.yml").exists():
            continue
        first = truth_rows(rec / "truth.csv")[0][0]
        box = ",".join(str(round(float(first[k]))) for k in ("left_x", "left_y", "face_w", "face_h"))
        run([h, "-q", "train", "--input", rec, "--user", f"s{s}", "--profiles", prof, "--ellipse-left", box])
    empty = work / split / "empty"
    simulate(h, data, empty, ["--target", "none", "--background", bg, "--frames", "32"])
    if not (prof / "background").exists():
        run([h, "-q", "background", "--input", empty, "--profiles", prof])


def recordings(split):
    """(name, target subject, trained?, simulate args) of one split."""
    users, untrained = SPLITS[split]
    bg = BACKGROUND[split]
    out = []
    for i, s in enumerate(users):
        for traj, view in (("sweep-x", 8), ("ruler-xyz", 9), ("sweep-y", 10)):
            out.append((f"user_s{s}_{traj}", s, True,
                        ["--target", f"orl:{s}/{view}", "--trajectory", traj, "--background", bg,
                         "--frames", "300", "--seed", str(100 + s)]))
    for i, s in enumerate(untrained):
        out.append((f"untrained_s{s}_sweep-x", s, False,
                    ["--target", f"orl:{s}/{8 + i % 3}", "--trajectory", "sweep-x", "--background", bg,
                     "--frames", "300", "--seed", str(200 + s)]))
    return out


def evaluate(h, work, split, config, name, subject, trained):
    rec = work / split / name
    poses = work / split / f"{name}.{config.stem}.poses.csv"
    run([h, "-q", "track", "--input", rec, "--user", "all", "--profiles", work / split / "profiles",
         "--config", config, "--poses", poses, "--no-udp", "--serial"])
    truth = truth_rows(rec / "truth.csv")
    locked = right = named_wrong = on_other = 0
    best_untrained = None
    with open(poses) as f:
        for r in csv.DictReader(f):
            if r["located"] != "1":
                continue
            locked += 1
            fid = int(r["frame_id"])
            user = r["user"]
            conf = float(r["confidence"])
            if not trained:
                best_untrained = conf if best_untrained is None else min(best_untrained, conf)
                continue
            t = [p for p in truth.get(fid, []) if p["person"] == "1"]
            on_target = False
            if t:
                t = t[0]
                side = r["side"]
                tx, ty = (float(t["left_x"]), float(t["left_y"])) if side == "left" else (
                    float(t["right_x"]), float(t["right_y"]))
                on_target = (abs(float(r["centre_x"]) - tx) <= float(t["face_w"]) / 2 and
                             abs(float(r["centre_y"]) - ty) <= float(t["face_h"]) / 2)
            if user == f"s{subject}" and on_target:
                right += 1
            elif user != f"s{subject}":
                named_wrong += 1
            else:
                on_other += 1
    return dict(locked=locked, right=right, wrong=named_wrong, off=on_other, best_untrained=best_untrained)


def measure(h, work, split):
    """Every frame recognized (detection threshold 0, recognition threshold 30 %, identification open):
    each located row is the best user's recognizer match of that frame and its confidence."""
    config = work / "measure.yml"
    config.write_text("recognition_threshold: 30\ndetection_threshold: 0\nidentification_ratio: 10\n")
    print(f"| split | recording | frames matched | best user right | ratio min | median | max |")
    print("|---|---|---:|---:|---:|---:|---:|")
    lowest_untrained, trained_confidences = None, []
    for name, s, trained, _ in recordings(split):
        rec = work / split / name
        poses = work / split / f"{name}.measure.poses.csv"
        log = subprocess.run([h, "-v", "track", "--input", rec, "--user", "all", "--profiles",
                              work / split / "profiles", "--config", config, "--poses", poses, "--no-udp",
                              "--serial"], capture_output=True, text=True, check=True).stderr
        level = {}
        for line in log.splitlines():
            m = re.search(r"profile (\S+) in .*other users' faces: ([0-9.]+) % left, ([0-9.]+) % right", line)
            if m:
                level[m.group(1)] = {"left": float(m.group(2)), "right": float(m.group(3))}
        conf, right = [], 0
        with open(poses) as f:
            for r in csv.DictReader(f):
                if r["located"] != "1":
                    continue
                conf.append(float(r["confidence"]) / level[r["user"]][r["side"]])
                right += r["user"] == f"s{s}"
        conf.sort()
        if trained:
            trained_confidences += conf
        elif conf:
            lowest_untrained = conf[0] if lowest_untrained is None else min(lowest_untrained, conf[0])
        med = conf[len(conf) // 2] if conf else float("nan")
        print(f"| {split} | {name} | {len(conf)} | {right if trained else '-'} | "
              f"{conf[0] if conf else float('nan'):.2f} | {med:.2f} | {conf[-1] if conf else float('nan'):.2f} |",
              flush=True)
    print(f"lowest untrained ratio ({split}): {lowest_untrained}; impostor levels: {level}")
    return lowest_untrained


def cost(h, work, split, reps):
    """Recognition time with 1, 2 and 3 users: an untrained person's recording (nobody is named, so every
    frame recognizes), the serial runner, wall-clock per frame from the end report; medians of `reps`
    runs, the numbers of users interleaved so that the load falls on each alike."""
    users, untrained = SPLITS[split]
    rec = work / split / f"untrained_s{untrained[0]}_sweep-x"
    sets = [",".join(f"s{u}" for u in users[:n]) for n in range(1, len(users) + 1)]
    times = {u: [] for u in sets}
    for _ in range(reps):
        for u in sets:
            out = run([h, "track", "--input", rec, "--user", u, "--profiles", work / split / "profiles",
                       "--no-udp", "--serial", "--frames", "100"])
            m = re.search(r"(\d+) frames in ([0-9.]+) s", out)
            times[u].append(float(m.group(2)) / int(m.group(1)) * 1e3)
    base = sorted(times[sets[0]])[reps // 2]
    print(f"| users | ms per recognition frame (median of {reps}) | ratio to one user |")
    print("|---|---:|---:|")
    for u in sets:
        t = sorted(times[u])[reps // 2]
        print(f"| {u.count(',') + 1} ({u}) | {t:.2f} | {t / base:.2f} |", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--data", default=os.environ.get("HEADTRACK_DATA", "../shared/data"))
    ap.add_argument("--splits", default="tune,report")
    ap.add_argument("--prepare-only", action="store_true")
    ap.add_argument("--cost", action="store_true", help="recognition time with 1, 2, 3 users (last split)")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--measure", action="store_true",
                    help="per-frame best-user confidences with the thresholds open (for the rejection threshold)")
    ap.add_argument("--config", help="tracker config for the runs (default: the built-in defaults)")
    args = ap.parse_args()
    h = str(Path(args.binary).resolve())
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    for split in args.splits.split(","):
        prepare(h, args.data, work, split)
        for name, s, trained, sim in recordings(split):
            simulate(h, args.data, work / split / name, sim)
    if args.prepare_only:
        return
    if args.cost:
        cost(h, work, args.splits.split(",")[-1], args.reps)
        return
    if args.measure:
        for split in args.splits.split(","):
            measure(h, work, split)
        return
    config = Path(args.config) if args.config else work / "defaults.yml"
    if not args.config:
        run([h, "config", "defaults", "--out", config])
    print(f"| split | recording | trained | locked frames | right user | wrong user | on another face | "
          f"lowest confidence (untrained, locked) |")
    print("|---|---|---|---:|---:|---:|---:|---:|")
    for split in args.splits.split(","):
        tot = dict(locked=0, right=0, wrong=0, off=0)
        unt = dict(locked=0, best=None)
        for name, s, trained, _ in recordings(split):
            e = evaluate(h, work, split, config, name, s, trained)
            b = "-" if e["best_untrained"] is None else f"{e['best_untrained']:.2f}"
            print(f"| {split} | {name} | {'yes' if trained else 'no'} | {e['locked']} | {e['right']} | "
                  f"{e['wrong']} | {e['off']} | {b} |", flush=True)
            if trained:
                for k in tot:
                    tot[k] += e[k]
            else:
                unt["locked"] += e["locked"]
        share = 100.0 * tot["right"] / tot["locked"] if tot["locked"] else 0.0
        print(f"| {split} | **trained, all** | yes | {tot['locked']} | {tot['right']} ({share:.2f} %) | "
              f"{tot['wrong']} | {tot['off']} | |")
        print(f"| {split} | **untrained, all** | no | {unt['locked']} (named) | | | | |", flush=True)


if __name__ == "__main__":
    main()
