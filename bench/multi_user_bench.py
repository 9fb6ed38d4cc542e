#!/usr/bin/env python3
"""Several users at once (issue 17 item 2, `track --max-users 2`), measured on simulated recordings
through the headtrack CLI.

Two splits of ORL faces (stages/sim/face_sets.hpp): tune (subjects s1-s20, Middlebury tsukuba behind)
and report (s21-s40, cones behind; held out: nothing is tuned on it). In each split two users are
trained (ORL view 1 on the training trajectory, 512 frames) into one profiles folder with one background
snapshot; untrained people of the same split share the scenes. Four scenes a split, 300 frames each
(320x240, 30 fps), the users seen in later views (8-10):
  - cross: A in front (1.35 m) sweeps left to right, B behind (1.65 m) right to left, hidden behind A
    while they cross; a stranger stands above them;
  - cross-back: the same with the depths swapped (B in front), faster (they cross three times), and a
    stranger walking through the middle at their height band;
  - side-by-side: both at 1.5 m, A a little higher than B, crossing with their face windows overlapping
    in height; two strangers;
  - weave: A and B at 1.4 and 1.6 m crossing while moving in depth and height, sensor noise, vignetting,
    a brighter right camera; a stranger.
`track --user all --max-users 2 --poses` on each, then `headtrack eval --json` (each user against the
truth person of the same name, by the label maps): tracker performance (thesis 5.3.4) per user, and
identity swaps (frames of a user's track on the other user's face). Beside each, the same user tracked
alone (`--user NAME`, the one-user tracker) on the same recording: what two at once costs or gains.

  bench/multi_user_bench.py --binary build/apps/headtrack/headtrack --work /tmp/mu [--data DIR]
      [--splits tune,report]
"""
import argparse
import json
import subprocess
import sys
from pathlib import Path

SPLITS = {
    # users (trained), strangers (untrained), background
    "tune": ([11, 12], [14, 15], "tsukuba"),
    "report": ([23, 27], [31, 35], "cones"),
}


def run(cmd):
    r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"failed ({r.returncode}): {' '.join(map(str, cmd))}\n{r.stdout}\n{r.stderr}")
    return r.stdout


def person(name, subject, view, trajectory):
    return f"  - {{name: {name}, type: orl, subject: {subject}, view: {view}, trajectory: {trajectory}}}\n"


def scenes(users, strangers, background):
    a, b = users
    s1, s2 = strangers
    head = f"frames: 300\nbackground: {{type: middlebury, name: {background}}}\n"
    return {
        "cross": head + "seed: 11\npeople:\n"
        + person(f"s{a}", a, 9, "{type: sweep, from: [-30, 40, 1350], to: [330, 40, 1350], period_s: 8}")
        + person(f"s{b}", b, 9, "{type: sweep, from: [380, 30, 1650], to: [-70, 30, 1650], period_s: 8}")
        + person("stranger1", s1, 9, "{type: static, at: [150, -220, 1600]}")
        + "sensor: {noise_sigma: 1}\n",
        "cross-back": head + "seed: 12\npeople:\n"
        + person(f"s{b}", b, 10, "{type: sweep, from: [-30, 20, 1350], to: [330, 30, 1350], period_s: 6}")
        + person(f"s{a}", a, 8, "{type: sweep, from: [380, 50, 1650], to: [-70, 40, 1650], period_s: 6}")
        + person("stranger1", s1, 8, "{type: sweep, from: [-150, -180, 1500], to: [450, -160, 1500], period_s: 9}")
        + "sensor: {noise_sigma: 1.5}\n",
        "side-by-side": head + "seed: 13\npeople:\n"
        + person(f"s{a}", a, 10, "{type: sweep, from: [0, -20, 1500], to: [300, -20, 1500], period_s: 7}")
        + person(f"s{b}", b, 10, "{type: sweep, from: [300, 70, 1520], to: [0, 70, 1520], period_s: 7}")
        + person("stranger1", s1, 10, "{type: static, at: [-60, -230, 1550]}")
        + person("stranger2", s2, 9, "{type: static, at: [380, -230, 1600]}")
        + "sensor: {noise_sigma: 1}\n",
        "weave": head + "seed: 14\npeople:\n"
        + person(f"s{a}", a, 8, "{type: sweep, from: [-20, 60, 1300], to: [320, -10, 1450], period_s: 5}")
        + person(f"s{b}", b, 8, "{type: sweep, from: [360, 0, 1650], to: [-40, 60, 1550], period_s: 7}")
        + person("stranger2", s2, 8, "{type: static, at: [160, -230, 1500]}")
        + "sensor: {noise_sigma: 2, vignetting: 0.15, exposure_right: 1.08}\n",
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--data", default=str(Path(__file__).resolve().parents[1].parent / "shared" / "data"))
    ap.add_argument("--splits", default="tune,report")
    a = ap.parse_args()
    h, data, work = a.binary, a.data, Path(a.work)
    print("| split | scene | user | target-visible frames | tracker performance | correct | identity swaps | "
          "other wrong face | non-face | alone: tracker performance | alone: wrong face |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    worst = {}
    for split in a.splits.split(","):
        users, strangers, background = SPLITS[split]
        root = work / split
        profiles = root / "profiles"
        root.mkdir(parents=True, exist_ok=True)
        sim = [h, "-q", "simulate", "--data", data, "--background", f"middlebury:{background}", "--noise", "1",
               "--force"]
        for u in users:
            rec = root / f"train_s{u}"
            if not (profiles / f"s{u}" / "profile.yml").exists():
                run(sim + ["--out", rec, "--target", f"orl:{u}/1", "--trajectory", "training", "--frames", "512",
                           "--seed", str(u)])
                box = first_box(rec)
                run([h, "-q", "train", "--input", rec, "--frames", "512", "--user", f"s{u}", "--profiles", profiles,
                     "--ellipse-left", box])
        if not (profiles / "background").exists():
            run(sim + ["--out", root / "empty", "--target", "none", "--frames", "16"])
            run([h, "-q", "background", "--input", root / "empty", "--profiles", profiles])
        for name, text in scenes(users, strangers, background).items():
            scene, rec, poses = root / f"{name}.yml", root / name, root / f"{name}.csv"
            scene.write_text(text)
            run([h, "-q", "simulate", "--data", data, "--scene", scene, "--out", rec, "--force"])
            run([h, "-q", "track", "--input", rec, "--user", "all", "--max-users", "2", "--profiles", profiles,
                 "--poses", poses, "--no-udp"])
            e = json.loads(run([h, "eval", "--truth", rec / "truth.csv", "--poses", poses, "--json"]))
            for u in sorted(e["users"], key=lambda u: u["user"]):
                ev = u["eval"]
                c = ev["counts"]
                tp = ev["rates"]["tracker_performance"]
                other_wrong = c["wrong_face"] - u["swapped_frames"]
                alone = root / f"{name}.{u['user']}.csv"
                run([h, "-q", "track", "--input", rec, "--user", u["user"], "--profiles", profiles, "--poses", alone,
                     "--no-udp"])
                one = json.loads(run([h, "eval", "--truth", rec / "truth.csv", "--poses", alone, "--user", u["user"],
                                      "--json"]))["users"][0]["eval"]
                print(f"| {split} | {name} | {u['user']} | {ev['target_visible_frames']} | "
                      f"{100 * tp:.2f} % | {c['correct']} | {u['swapped_frames']} | {other_wrong} | {c['non_face']} | "
                      f"{100 * one['rates']['tracker_performance']:.2f} % | {one['counts']['wrong_face']} |")
                w = worst.setdefault(split, [1.0, 0])
                w[0] = min(w[0], tp)
                w[1] += u["swapped_frames"]
    for split, (tp, swaps) in worst.items():
        print(f"\n{split}: lowest tracker performance {100 * tp:.2f} % (goal >= 95 %), {swaps} swapped frames in all")


def first_box(rec):
    lines = [l for l in (Path(rec) / "truth.csv").read_text().splitlines()
             if l and not l.startswith("#") and not l.startswith("frame")]
    c = lines[0].split(",")
    return ",".join(str(int(round(float(c[i])))) for i in (8, 9, 12, 13))


if __name__ == "__main__":
    main()
