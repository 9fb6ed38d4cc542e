#!/usr/bin/env python3
"""Runs every libFuzzer target (tests/fuzz) for a bounded time, from seed corpora made of test fixtures.

  run_fuzzers.py --fuzzers build-fuzz/tests/fuzz --binary build/apps/headtrack/headtrack
                 [--seconds 20] [--seed N --runs N] [--work DIR] [--only NAME] [--keep]

The seeds come from the fixture tests/robust/bad_inputs.py builds with the normal build's headtrack (a
simulated recording of a drawn face, its calib.yml, truth.csv and timestamps.csv, the trained profile and
its bank images, the background snapshot, the poses and the latency log of a track), plus the texts of the
formats that fixture has no file of (tracker config, shading.yml, scene file, trajectory CSV). Files in
tests/fuzz/regressions/NAME/ (inputs that once failed) are run first, every time.

--seed and --runs make a run repeatable (CI): libFuzzer draws its mutations from the seed and stops after
that many inputs, so the same inputs are tried on any machine, however fast (--seconds still bounds each
target). Without them each run explores anew.

Each target gets the same time; a crash, a leak, undefined behaviour, an exception that is not the
loader's refusal, a run over 10 s on one input or over 2 GiB is a finding: its input is kept under
WORK/artifacts/ (printed) and the exit status is 1. Prints each target's time and executions.
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "robust"))
import bad_inputs  # noqa: E402  (the fixture and the PNG writer)

SEP = b"\n====\n"  # two files in one input (fuzz_support.hpp: split2)
TARGETS = ["recording", "calibration", "profile", "bank_image", "frame_image", "tracker_config",
           "truth_poses", "latency_log", "scene"]


def read(path, limit=None):
    with open(path, "rb") as f:
        data = f.read()
    return data if limit is None else data[:limit]


def head_lines(path, n):
    """The first n lines of a text file: a seed stays small (libFuzzer's -max_len)."""
    return b"".join(read(path).splitlines(keepends=True)[:n])


def bank_header(w, h, n):
    # fuzz_bank_image.cpp: the first bytes are the bank's face width - 1, height - 1 and vectors - 1.
    return bytes([w - 1, h - 1, n - 1])


def make_corpora(F, out):
    """The seed corpus of each target, from the fixture folder F."""
    seeds = {t: [] for t in TARGETS}
    rec = os.path.join(F, "test")
    seeds["recording"].append(read(os.path.join(rec, "meta.yml")) + SEP + head_lines(os.path.join(rec, "timestamps.csv"), 4))
    # The same recording as PGM frames (meta.yml version 2, frame_format: pgm; fuzz_recording.cpp has both).
    pgm_meta = re.sub(rb"(?m)^version: 1$", b"version: 2\nframe_format: pgm", read(os.path.join(rec, "meta.yml")))
    seeds["recording"].append(pgm_meta + SEP + head_lines(os.path.join(rec, "timestamps.csv"), 4))
    seeds["calibration"].append(read(os.path.join(rec, "calib.yml")))
    prof = read(os.path.join(F, "profiles", "u", "profile.yml")).decode()
    # The target's banks are of a 16x20 face with one vector each (fuzz_profile.cpp).
    prof = re.sub(r"(?m)^(face_width:).*$", r"\1 16", prof)
    prof = re.sub(r"(?m)^(face_height:).*$", r"\1 20", prof)
    prof = re.sub(r"(?m)^(\s+(recognizer|detector|tracker):)\s*\d+\s*$", r"\1 1", prof)
    bg = read(os.path.join(F, "profiles", "background", "background.yml")).decode()
    bg = re.sub(r"(?m)^(image_width:).*$", r"\1 16", bg)
    bg = re.sub(r"(?m)^(image_height:).*$", r"\1 12", bg)
    seeds["profile"].append(prof.encode() + SEP + bg.encode())
    face = [int(v) for v in re.findall(r"(?m)^face_(?:width|height):\s*(\d+)", read(os.path.join(F, "profiles", "u", "profile.yml")).decode())]
    for kind, n in (("tracker", 8), ("detector", 64)):
        p = os.path.join(F, "profiles", "u", "left_%s.png" % kind)
        if len(face) == 2 and face[0] <= 256 and face[1] <= 256:
            seeds["bank_image"].append(bank_header(face[0], face[1], n) + read(p))
    seeds["bank_image"].append(bank_header(12, 14, 3) + bad_inputs.png(12, 14))
    for side in ("left", "right"):
        seeds["frame_image"].append(read(os.path.join(rec, side, "000000.png")))
    seeds["frame_image"].append(read(os.path.join(F, "face.pgm")))
    seeds["frame_image"].append(bad_inputs.png(9, 7, color_type=0, bit_depth=16, pixels=b"\x10\x20" * 9))
    shading = (b"%YAML:1.0\n---\nwhat: \"headtrack shading calibration (thesis 4.2.3)\"\nimage_size: [ 16, 12 ]\n"
               b"constant: 200.\nblack_frames: 512\nwhite_frames: 512\nmedian_threshold: -1\n")
    seeds["tracker_config"].append(b"recognition_threshold: 9\nsmoothing_window: 4\nbackground_test: 1\n"
                                   b"min_depth_mm: 600\nmax_depth_mm: 3000\n" + SEP + shading)
    seeds["truth_poses"].append(head_lines(os.path.join(rec, "truth.csv"), 8) + SEP + head_lines(os.path.join(F, "poses.csv"), 6))
    seeds["latency_log"].append(head_lines(os.path.join(F, "latency.csv"), 12))
    seeds["scene"].append(b"frames: 2\nbackground:\n  type: uniform\n  gray: 60\npeople:\n  - type: face\n    image: f.png\n"
                          b"    trajectory:\n      type: sweep\n      from: [0, 0, 1000]\n      to: [100, 0, 1000]\n"
                          + SEP + b"frame,x_mm,y_mm,z_mm\n0,0,0,1000\n5,10,0,1000\n9,20,5,900\n")
    for t, items in seeds.items():
        d = os.path.join(out, t)
        os.makedirs(d, exist_ok=True)
        for i, data in enumerate(items):
            with open(os.path.join(d, "seed%02d" % i), "wb") as f:
                f.write(data)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--fuzzers", required=True, help="the folder of the fuzz_NAME programs")
    ap.add_argument("--binary", required=True, help="a normal build's headtrack (makes the fixture)")
    ap.add_argument("--seconds", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0, help="libFuzzer's random seed (0: drawn anew)")
    ap.add_argument("--runs", type=int, default=0, help="at most this many inputs per target (0: no limit)")
    ap.add_argument("--work", default=None)
    ap.add_argument("--only", default=None)
    ap.add_argument("--keep", action="store_true", help="keep WORK (the grown corpora) afterwards")
    a = ap.parse_args()
    work = os.path.abspath(a.work or os.path.join(os.environ.get("TMPDIR", "/tmp"), "headtrack-fuzz-%d" % os.getpid()))
    if os.path.exists(work):
        shutil.rmtree(work)
    os.makedirs(os.path.join(work, "artifacts"))
    t0 = time.monotonic()
    bad_inputs.make_fixture(os.path.abspath(a.binary), os.path.join(work, "fixture"))
    make_corpora(os.path.join(work, "fixture"), os.path.join(work, "corpus"))
    print("fixture and seed corpora in %.1f s" % (time.monotonic() - t0), flush=True)
    targets = [t for t in TARGETS if a.only is None or a.only in t]
    env = dict(os.environ)
    env.setdefault("ASAN_OPTIONS", "detect_leaks=1:abort_on_error=0")
    env.setdefault("UBSAN_OPTIONS", "print_stacktrace=1:halt_on_error=1:suppressions=%s" %
                   os.path.join(HERE, "..", "support", "ubsan.supp"))
    findings = []
    total_execs = 0
    for t in targets:
        program = os.path.join(os.path.abspath(a.fuzzers), "fuzz_" + t)
        corpus = os.path.join(work, "corpus", t)
        dirs = [corpus]
        regressions = os.path.join(HERE, "regressions", t)
        if os.path.isdir(regressions):
            dirs.append(regressions)
        repeatable = (["-seed=%d" % a.seed] if a.seed else []) + (["-runs=%d" % a.runs] if a.runs else [])
        argv = [program] + repeatable + ["-max_total_time=%d" % a.seconds, "-timeout=10", "-rss_limit_mb=2048",
                "-max_len=65536", "-print_final_stats=1", "-artifact_prefix=%s/%s-" % (os.path.join(work, "artifacts"), t)] + dirs
        start = time.monotonic()
        p = subprocess.run(argv, cwd=work, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        seconds = time.monotonic() - start
        out = p.stdout.decode("utf-8", "replace")
        m = re.search(r"stat::number_of_executed_units:\s*(\d+)", out)
        execs = int(m.group(1)) if m else 0
        total_execs += execs
        cov = re.findall(r"cov: (\d+)", out)
        print("fuzz_%-15s %5.1f s  %8d inputs  coverage %s  %s" % (t, seconds, execs, cov[-1] if cov else "?",
                                                                 "ok" if p.returncode == 0 else "FINDING"), flush=True)
        if p.returncode != 0:
            findings.append(t)
            print(out[-6000:], flush=True)
    print("%d targets, %d inputs in %.1f s; %s" % (len(targets), total_execs, time.monotonic() - t0,
                                                  "findings in " + ", ".join(findings) if findings else "no finding"))
    if findings:
        print("artifacts (inputs that failed) kept in %s" % os.path.join(work, "artifacts"))
    elif not a.keep:
        shutil.rmtree(work, ignore_errors=True)
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main())
