#!/usr/bin/env python3
"""Bad inputs against the headtrack program, as a careless or hostile user would give them (issue 14).

Every case builds its broken input in a scratch folder from a small valid fixture (a simulated rig of a
drawn face, no third-party data), runs one headtrack command and checks the outcome:
  - a clear error: exit status 1 (2 or CLI11's codes for a flag the parser refuses), a message naming the
    file or the flag and what is wrong, never a crash (a signal) or a raw OpenCV / std::bad_alloc text;
  - nothing lost and nothing left: the scratch folder and the fixture are as they were (no temporary
    file, no staging folder, no half-written output), unless the case says what must appear;
  - bounded: at most 10 s and 1 GiB resident memory (the issue's goal for any input under 1 MB).
Cases that are not errors say so (e.g. a half-swapped profile is restored and used, with a note).

  bad_inputs.py --binary build/apps/headtrack/headtrack [--work DIR] [--markdown FILE] [--only SUBSTR]

Exit status 0 when every case behaved, 1 otherwise (each failure is printed). --markdown writes the
table of every case, by class, with its outcome, for bench/RESULTS.md.
"""

import argparse
import os
import resource
import shutil
import signal
import stat
import struct
import subprocess
import sys
import time
import zlib

LIMIT_S = 10.0
LIMIT_RSS_KIB = 1 << 20  # 1 GiB

# Texts that only a developer understands: they must never reach a user.
DEVELOPER_TEXTS = ["OpenCV(4", "Assertion failed", "std::bad_alloc", "basic_string", "stoi", "stod",
                   "terminate called", "what():", "Segmentation", "core dumped", "(-215", "(-2:"]


class Case:
    def __init__(self, cls, name, argv, expect=(), status=1, setup=None, creates=(), ok_note=None,
                 env=None, cwd_scratch=True):
        self.cls = cls            # class of input for the table
        self.name = name          # what is wrong with it
        self.argv = argv          # headtrack arguments; "{S}" is the scratch folder, "{F}" the fixture
        self.expect = expect      # substrings the output must hold
        self.status = status      # expected exit status (None: any non-zero)
        self.setup = setup        # setup(scratch) builds the broken input
        self.creates = creates    # paths (relative to scratch) the command may create
        self.ok_note = ok_note    # for cases that succeed: what the table says
        self.env = env or {}


def write(path, data, mode="w"):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, mode + ("b" if isinstance(data, bytes) else "")) as f:
        f.write(data)


def read(path):
    with open(path, "rb") as f:
        return f.read()


def png(width, height, pixels=None, color_type=0, bit_depth=8, body=None):
    """A PNG file; `body` replaces the compressed data (a header that lies about the size)."""
    def chunk(kind, data):
        c = kind + data
        return struct.pack(">I", len(data)) + c + struct.pack(">I", zlib.crc32(c) & 0xFFFFFFFF)
    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, color_type, 0, 0, 0)
    if body is None:
        row = b"\x00" + (pixels if pixels is not None else b"\x40" * width)
        body = zlib.compress(row * height)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", body) + chunk(b"IEND", b"")


def bomb_png(width, height):
    """A few hundred bytes claiming width x height: the zlib stream of all-zero rows compresses 1000:1,
    but here it is cut short, so only the header is real."""
    return png(width, height, body=zlib.compress(b"\x00" * 100000))


def tree_state(root):
    """Every path below root with its type and size (what "nothing left behind" compares)."""
    state = {}
    for base, dirs, files in os.walk(root, followlinks=False):
        for n in dirs + files:
            p = os.path.join(base, n)
            st = os.lstat(p)
            rel = os.path.relpath(p, root)
            state[rel] = (stat.S_IFMT(st.st_mode), st.st_size if stat.S_ISREG(st.st_mode) else 0,
                          int(st.st_mtime_ns) if stat.S_ISREG(st.st_mode) else 0)
    return state


def run(binary, argv, env, cwd, limit_s=LIMIT_S):
    """Runs headtrack; returns (status or -signal, output, seconds, max RSS KiB, killed by the limit)."""
    full_env = dict(os.environ)
    full_env.update(env)
    start = time.monotonic()
    p = subprocess.Popen([binary] + argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, cwd=cwd,
                         env=full_env, start_new_session=True)
    out = b""
    killed = False
    os.set_blocking(p.stdout.fileno(), False)
    while True:
        try:
            chunk = p.stdout.read()
            if chunk:
                out += chunk[: max(0, 200000 - len(out))]
        except (BlockingIOError, TypeError):
            pass
        pid, st, ru = os.wait4(p.pid, os.WNOHANG)
        if pid != 0:
            break
        if time.monotonic() - start > limit_s:
            killed = True
            os.killpg(p.pid, signal.SIGKILL)
            pid, st, ru = os.wait4(p.pid, 0)
            break
        time.sleep(0.005)
    rest = p.stdout.read() or b""
    out += rest[: max(0, 200000 - len(out))]
    p.stdout.close()
    seconds = time.monotonic() - start
    status = os.waitstatus_to_exitcode(st)
    return status, out.decode("utf-8", "replace"), seconds, ru.ru_maxrss, killed


# ---------------------------------------------------------------------------------------------------
# The fixture: a simulated rig of a drawn face (no third-party data), trained once.

def make_fixture(binary, root):
    os.makedirs(root, exist_ok=True)
    face = os.path.join(root, "face.pgm")
    # A bright disc with two dark eyes on a dark noisy square, as tests/flow/test_track_cli.cpp draws.
    w, h = 100, 120
    pix = bytearray()
    seed = 7
    for y in range(h):
        for x in range(w):
            seed = (seed * 1103515245 + 12345) & 0x7FFFFFFF
            v = 10 + seed % 30
            if (x - 50) ** 2 + (y - 60) ** 2 <= 900:
                v = 200
            if (x - 40) ** 2 + (y - 50) ** 2 <= 25 or (x - 60) ** 2 + (y - 50) ** 2 <= 25:
                v = 60
            pix.append(v)
    write(face, b"P5\n%d %d\n255\n" % (w, h) + bytes(pix))
    target = ["--target", "image:%s@0,0,100,120" % face, "--noise", "1"]
    steps = [
        ["simulate", "--out", "train", "--trajectory", "training", "--frames", "512"] + target,
        ["simulate", "--out", "test", "--trajectory", "exit-x", "--frames", "12", "--seed", "3"] + target,
        ["simulate", "--out", "empty", "--target", "none", "--frames", "4"],
        ["record", "--input", "test", "--out", "test_pgm", "--frame-format", "pgm"],
    ]
    for s in steps:
        status, out, _, _, _ = run(binary, s, {}, root, limit_s=300)
        if status != 0:
            sys.exit("fixture: headtrack %s failed:\n%s" % (" ".join(s), out))
    with open(os.path.join(root, "train", "truth.csv")) as f:
        for line in f:
            c = line.strip().split(",")
            if len(c) > 13 and c[2] == "1":
                ellipse = "%d,%d,%d,%d" % (round(float(c[8])), round(float(c[9])),
                                           int(round(float(c[12]))) & ~1, int(round(float(c[13]))) & ~1)
                break
    for s in (["train", "--input", "train", "--user", "u", "--profiles", "profiles", "--ellipse-left", ellipse],
              ["background", "--input", "empty", "--profiles", "profiles"],
              ["track", "--input", "test", "--user", "u", "--profiles", "profiles", "--no-udp", "--poses",
               "poses.csv", "--latency-log", "latency.csv"]):
        status, out, _, _, _ = run(binary, s, {}, root, limit_s=300)
        if status != 0:
            sys.exit("fixture: headtrack %s failed:\n%s" % (" ".join(s), out))
    shutil.rmtree(os.path.join(root, "train"))  # only the profile is needed from it


# ---------------------------------------------------------------------------------------------------
# Helpers that copy a part of the fixture into the scratch folder and break it.

class Ctx:
    def __init__(self, fixture):
        self.F = fixture

    def rec(self, S, name="rec", source="test"):
        dst = os.path.join(S, name)
        shutil.copytree(os.path.join(self.F, source), dst, symlinks=True)
        return dst

    def profiles(self, S):
        dst = os.path.join(S, "profiles")
        shutil.copytree(os.path.join(self.F, "profiles"), dst, symlinks=True)
        return dst


def replace_in(path, old, new):
    """Replaces the first `old`; an `old` of the form "key: *" stands for that key's whole line."""
    data = read(path).decode()
    if old.endswith(": *"):
        import re
        m = re.search("^" + re.escape(old[:-1]) + ".*$", data, re.M)
        assert m, (path, old)
        old = m.group(0)
    assert old in data, (path, old)
    write(path, data.replace(old, new, 1))


def meta_case(ctx, name, text=None, edit=None, expect=("meta.yml",), link=None):
    def setup(S):
        r = ctx.rec(S)
        m = os.path.join(r, "meta.yml")
        if text is not None:
            write(m, text)
        if edit:
            replace_in(m, *edit)
        if link:
            os.remove(m)
            os.symlink(link, m)
    return Case("recording meta.yml", name, track_argv("{S}/rec"), expect, setup=setup)


def track_argv(inp, *more):
    return ["track", "--input", inp, "--user", "u", "--profiles", "{F}/profiles", "--no-udp"] + list(more)


def build_cases(ctx):
    cases = []
    add = cases.append
    F = ctx.F
    good_meta = read(os.path.join(F, "test", "meta.yml")).decode()

    # --- recording meta.yml ---------------------------------------------------------------------------
    for name, text, exp in [
        ("empty file", "", "missing 'width'"),
        ("not YAML", "width: [16,\n  height: {{{ 12\n", "meta.yml"),
        ("binary garbage", "\x01\x02garbage\xff\n", "meta.yml"),
        ("a list at the top", "- 1\n- 2\n", "meta.yml"),
        ("a NUL byte", good_meta + "\0\n", "NUL byte"),
        ("nested 200 deep", "width: " + "[" * 200 + "]" * 200 + "\n", "meta.yml"),
    ]:
        add(meta_case(ctx, name, text=text, expect=(exp,)))
    for name, old, new, exp in [
        ("width given twice", "width: 320", "width: 320\nwidth: 640", "'width' is given twice"),
        ("width as text", "width: 320", "width: sixteen", "'width' is not a number"),
        ("width 2.5", "width: 320", "width: 2.5", "is not an integer"),
        ("width 0", "width: 320", "width: 0", "not a positive size"),
        ("width negative", "width: 320", "width: -320", "not a positive size"),
        ("width 65536 (OOM before)", "width: 320", "width: 65536", "larger than 8192 pixels a side"),
        ("65536 x 65536, no frames", "width: 320\nheight: 240", "width: 65536\nheight: 65536",
         "larger than 8192"),
        ("8192 x 8192 (over 8 Mpx)", "width: 320\nheight: 240", "width: 8192\nheight: 8192",
         "more than 8388608 pixels"),
        ("width 1e10", "width: 320", "width: 1e10", "meta.yml"),
        ("width .nan", "width: 320", "width: .nan", "not an integer"),
        ("height missing", "height: 240\n", "", "missing 'height'"),
        ("fps .nan", "fps: 30.", "fps: .nan", "not a finite number"),
        ("fps .inf", "fps: 30.", "fps: .inf", "not a finite number"),
        ("fps 0", "fps: 30.", "fps: 0", "'fps' = 0 is outside"),
        ("fps -1", "fps: 30.", "fps: -1", "'fps' = -1 is outside"),
        ("fps as text", "fps: 30.", "fps: fast", "'fps' is not a number"),
        ("frame_count 10^9 (no such frames)", "frame_count: 12", "frame_count: 1000000000", "missing frame"),
        ("frame_count 10^12", "frame_count: 12", "frame_count: 1000000000000", "frame_count"),
        ("frame_count negative", "frame_count: 12", "frame_count: -1", "frame_count"),
        ("frame_count 11 (one frame too many)", "frame_count: 12", "frame_count: 11", "unexpected frame file"),
        ("frame_count 13 (one missing)", "frame_count: 12", "frame_count: 13", "missing frame"),
        ("frame_count 2.5", "frame_count: 12", "frame_count: 2.5", "not an integer"),
        ("source as a number", 'source: "', 'source: 5\nx: "', "meta.yml"),
        ("an unknown field", "fps: 30.", "fps: 30.\ncolour: 1", "unknown field 'colour'"),
        ("version 3", "version: 1", "version: 3", "format version 3"),
        ("version 2 without frame_format", "version: 1", "version: 2", "needs 'frame_format'"),
        ("frame_format in version 1", "fps: 30.", "fps: 30.\nframe_format: pgm", "'frame_format' needs version 2"),
        ("another format", "format: headtrack-recording", "format: other", "'format' is not"),
    ]:
        add(meta_case(ctx, name, edit=(old, new), expect=(exp,)))
    add(meta_case(ctx, "a link to /dev/zero", link="/dev/zero", expect=("is a character device",)))
    add(meta_case(ctx, "5 MB of comments", text=good_meta + "#" * (5 << 20) + "\n",
                  expect=("more than a recording's meta.yml may have",)))

    def meta_fifo(S):
        r = ctx.rec(S)
        os.remove(os.path.join(r, "meta.yml"))
        os.mkfifo(os.path.join(r, "meta.yml"))
    add(Case("recording meta.yml", "a FIFO nobody writes (hung before)", track_argv("{S}/rec"), ("is a FIFO",),
             setup=meta_fifo))

    def meta_dir(S):
        r = ctx.rec(S)
        os.remove(os.path.join(r, "meta.yml"))
        os.mkdir(os.path.join(r, "meta.yml"))
    add(Case("recording meta.yml", "a folder", track_argv("{S}/rec"), ("meta.yml",), setup=meta_dir))

    def meta_missing(S):
        os.remove(os.path.join(ctx.rec(S), "meta.yml"))
    add(Case("recording meta.yml", "missing", track_argv("{S}/rec"), ("meta.yml: missing",), setup=meta_missing))

    # --- timestamps.csv --------------------------------------------------------------------------------
    good_ts = read(os.path.join(F, "test", "timestamps.csv")).decode().splitlines()

    def ts_case(name, lines, exp):
        def setup(S):
            write(os.path.join(ctx.rec(S), "timestamps.csv"), "\n".join(lines) + "\n")
        add(Case("timestamps.csv", name, track_argv("{S}/rec"), ("timestamps.csv", exp), setup=setup))

    swapped = list(good_ts)
    swapped[3], swapped[4] = swapped[4], swapped[3]
    ts_case("frame ids permuted (eval said 21 % for 100 %)", swapped, "does not follow")
    dup = list(good_ts)
    dup[4] = dup[3]
    ts_case("a frame id twice", dup, "does not follow")
    neg = list(good_ts)
    neg[1] = "-1,0,0"
    ts_case("a negative frame id", neg, "non-negative")
    back = list(good_ts)
    back[5] = "4,1,1"
    ts_case("time going backwards", back, "goes back in time")
    negt = list(good_ts)
    negt[1] = "0,-5,0"
    ts_case("a negative time", negt, "negative")
    for name, row, exp in [("a real number", "1,33333333.5,33333333", "three integers"),
                           ("trailing garbage", "1,33333333,33333333abc", "three integers"),
                           ("four columns", "1,33333333,33333333,1", "three integers"),
                           ("two columns", "1,33333333", "three integers"),
                           ("spaces", "1, 33333333, 33333333", "three integers"),
                           ("an integer beyond 64 bits", "1,99999999999999999999,1", "three integers"),
                           ("hex", "0x1,33333333,33333333", "three integers"),
                           ("nan", "1,nan,nan", "three integers")]:
        bad = list(good_ts)
        bad[2] = row
        ts_case(name, bad, exp)
    ts_case("a wrong header", ["id,l,r"] + good_ts[1:], "first line")
    ts_case("one row short", good_ts[:-1], "rows, but")
    ts_case("one row too many", good_ts + ["12,400000000,400000000"], "more rows than")
    ts_case("a 100 kB line", good_ts[:3] + ["1" * 100000] + good_ts[4:], "longer than 65536 bytes")
    ts_case("a NUL byte", good_ts[:3] + ["2,\0,1"] + good_ts[4:], "NUL byte")

    def ts_zero(S):
        t = os.path.join(ctx.rec(S), "timestamps.csv")
        os.remove(t)
        os.symlink("/dev/zero", t)
    add(Case("timestamps.csv", "a link to /dev/zero", track_argv("{S}/rec"), ("character device",), setup=ts_zero))

    # --- frames ------------------------------------------------------------------------------------------
    def frame_case(name, data, exp, side="left", index=3):
        def setup(S):
            p = os.path.join(ctx.rec(S), side, "%06d.png" % index)
            if callable(data):
                data(p)
            else:
                write(p, data)
        add(Case("recording frames", name, track_argv("{S}/rec"), exp, setup=setup))

    frame = read(os.path.join(F, "test", "left", "000003.png"))
    frame_case("truncated to half", frame[: len(frame) // 2], ("000003.png", "cannot decode"))
    frame_case("empty file", b"", ("000003.png", "empty file"))
    frame_case("text", b"not a png at all\n", ("000003.png", "not an image of a format"))
    frame_case("a header claiming 32768x32768", bomb_png(32768, 32768), ("larger than 8192",))
    frame_case("a header claiming 8192x8192", bomb_png(8192, 8192), ("more than 8388608 pixels",))
    frame_case("a header claiming 0x0", bomb_png(0, 0), ("000003.png",))
    frame_case("16x16 instead of 320x240", png(16, 16), ("frame is 16x16",))
    frame_case("a colour frame", png(320, 240, pixels=b"\x40" * 960, color_type=2), ("not an 8-bit grayscale",))
    frame_case("16 bits a pixel", png(320, 240, pixels=b"\x40" * 640, bit_depth=16), ("not an 8-bit grayscale",))
    frame_case("a corrupt zlib stream", png(320, 240, body=b"\x78\x9c" + b"\xff" * 100), ("cannot decode",))
    frame_case("a Sun raster file", b"\x59\xa6\x6a\x95" + b"\x00" * 28, ("not an image of a format",))
    frame_case("a PGM claiming 40000x3", b"P5\n40000 3\n255\n", ("larger than 8192",))

    # --- a PGM recording (frame_format: pgm): its meta.yml and its frames ---------------------------------
    def pgm_case(name, data=None, edit=None, exp=(), index=3):
        def setup(S):
            r = ctx.rec(S, source="test_pgm")
            if edit:
                replace_in(os.path.join(r, "meta.yml"), *edit)
            if data is not None:
                write(os.path.join(r, "left", "%06d.pgm" % index), data(read(os.path.join(r, "left", "%06d.pgm" % index))))
        add(Case("recording frames (PGM)", name, track_argv("{S}/rec"), exp, setup=setup))

    pgm_case("frame_format unknown", edit=("frame_format: pgm", "frame_format: raw"), exp=("'frame_format' is 'raw'",))
    pgm_case("frame_format missing", edit=("frame_format: pgm", ""), exp=("needs 'frame_format'",))
    pgm_case("version 1 with frame_format", edit=("version: 2", "version: 1"), exp=("'frame_format' needs version 2",))
    pgm_case("truncated to half", data=lambda b: b[: len(b) // 2], exp=("000003.pgm", "cannot decode"))
    pgm_case("one byte short", data=lambda b: b[:-1], exp=("000003.pgm", "cannot decode"))
    pgm_case("the header alone", data=lambda b: b"P5\n320 240\n255\n", exp=("000003.pgm", "cannot decode"))
    pgm_case("empty file", data=lambda b: b"", exp=("000003.pgm", "empty file"))
    pgm_case("a width in words", data=lambda b: b"P5\nwide 240\n255\n" + b[15:], exp=("000003.pgm", "not a number"))
    pgm_case("16 bits a pixel (maxval 65535)", data=lambda b: b"P5\n320 240\n65535\n" + b[15:] * 2,
             exp=("000003.pgm", "not an 8-bit grayscale"))
    pgm_case("a colour PPM", data=lambda b: b"P6\n320 240\n255\n" + b[15:] * 3, exp=("000003.pgm", "not an 8-bit grayscale"))
    pgm_case("16x16 instead of 320x240", data=lambda b: b"P5\n16 16\n255\n" + b"\x40" * 256, exp=("frame is 16x16",))
    pgm_case("a header claiming 40000x3", data=lambda b: b"P5\n40000 3\n255\n", exp=("larger than 8192",))

    def pgm_missing(S):
        os.remove(os.path.join(ctx.rec(S, source="test_pgm"), "right", "000005.pgm"))
    add(Case("recording frames (PGM)", "a frame missing", track_argv("{S}/rec"), ("000005.pgm", "missing frame"),
             setup=pgm_missing))
    frame_case("a JPEG renamed .png", None if False else open_bytes_jpeg(), ("000003.png",))
    frame_case("a right frame truncated", frame[:100], ("right/000003.png",), side="right")
    frame_case("a link to /dev/zero", lambda p: (os.remove(p), os.symlink("/dev/zero", p)),
               ("not a regular file",))
    frame_case("a folder in its place", lambda p: (os.remove(p), os.mkdir(p)), ("000003.png",))
    frame_case("missing", lambda p: os.remove(p), ("missing frame",))
    frame_case("an extra frame 000099.png", frame, ("unexpected frame file",), index=99)
    frame_case("an extra frame 0000001.png", frame, ("unexpected frame file",), index=1000000)

    # --- calib.yml -------------------------------------------------------------------------------------
    good_calib = read(os.path.join(F, "test", "calib.yml")).decode()

    def calib_case(name, edit=None, text=None, exp=("calib.yml",)):
        def setup(S):
            p = os.path.join(S, "calib.yml")
            write(p, text if text is not None else good_calib)
            if edit:
                for old, new in edit:
                    replace_in(p, old, new)
        add(Case("calib.yml", name, track_argv("{F}/test", "--calib", "{S}/calib.yml"), exp, setup=setup))

    k = "5.2333641895746246e+02, 0., 1.5950000000000000e+02"
    for name, edit, exp in [
        ("focal 1e12 (profile trained before)", [(k, "1e12, 0., 1.5950000000000000e+02")], "focal length"),
        ("focal 1e-12", [(k, "1e-12, 0., 1.5950000000000000e+02")], "focal length"),
        ("focal negative", [(k, "-523., 0., 1.5950000000000000e+02")], "not positive"),
        ("focal .nan", [(k, ".nan, 0., 1.5950000000000000e+02")], "not a finite number"),
        ("principal point at 1e6", [(k, "523., 0., 1e6")], "principal point"),
        ("distortion 1e300 (ran, located nothing)", [("data: [ 0., 0., 0., 0., 0. ]", "data: [ 1e300, 0., 0., 0., 0. ]")],
         "beyond any lens model"),
        ("distortion .inf", [("data: [ 0., 0., 0., 0., 0. ]", "data: [ .inf, 0., 0., 0., 0. ]")], "not a finite"),
        ("distortion 50", [("data: [ 0., 0., 0., 0., 0. ]", "data: [ 50., 0., 0., 0., 0. ]")], "another rig"),
        ("distortion -50 (folds the image)", [("data: [ 0., 0., 0., 0., 0. ]", "data: [ -50., 0., 0., 0., 0. ]")],
         "folds the image"),
        ("distortion of 3 numbers", [("cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]",
                                      "cols: 3\n   dt: d\n   data: [ 0., 0., 0. ]")], "expected 1xN"),
        ("rows 100000 x cols 100000", [("rows: 3\n   cols: 3", "rows: 100000\n   cols: 100000")], "is outside"),
        ("data shorter than rows x cols", [("data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]", "data: [ 1., 0. ]")],
         "rows x cols is 9"),
        ("R not a rotation", [("data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]", "data: [ 2., 0., 0., 0., 1., 0., 0., 0., 1. ]")],
         "not a rotation"),
        ("R a reflection", [("data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]", "data: [ -1., 0., 0., 0., 1., 0., 0., 0., 1. ]")],
         "not a rotation"),
        ("R turning the right camera 90 degrees", [("data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]",
                                                     "data: [ 0., 0., 1., 0., 1., 0., -1., 0., 0. ]")], "calib.yml"),
        ("T zero", [("data: [ -300., 0., 0. ]", "data: [ 0., 0., 0. ]")], "T is zero"),
        ("T 1e9 mm", [("data: [ -300., 0., 0. ]", "data: [ -1e9, 0., 0. ]")], "not a baseline"),
        ("image_size 640x480 for 320x240 frames", [("image_size: [ 320, 240 ]", "image_size: [ 640, 480 ]")],
         "calibration of 640x480"),
        ("image_size 65536x65536 (OOM before)", [("image_size: [ 320, 240 ]", "image_size: [ 65536, 65536 ]")],
         "larger than 8192"),
        ("image_size as text", [("image_size: [ 320, 240 ]", "image_size: big")], "image_size"),
        ("K1 given twice", [("K2: !!opencv-matrix", "K1: 5\nK2: !!opencv-matrix")], "'K1' is given twice"),
        ("K1 a number", [("K1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ " + k + ", 0.,\n       5.2333641895746246e+02, 1.1950000000000000e+02, 0., 0., 1. ]",
                          "K1: 5")], "K1 is not a matrix"),
        ("an unknown field", [("image_size:", "colour: 1\nimage_size:")], "unknown field 'colour'"),
        ("dt of two channels", [("dt: d", "dt: 2d")], "calib.yml"),
        ("dt as text", [("dt: d", "dt: x")], "one-channel"),
        ("per_view_errors without views", [("image_size:", "per_view_errors: !!opencv-matrix\n   rows: 1\n   cols: 2\n   dt: d\n   data: [ 0.1, 0.2 ]\nimage_size:")],
         "per_view_errors"),
        ("rms .nan", [("image_size:", "rms: .nan\nimage_size:")], "not a finite"),
    ]:
        calib_case(name, edit=edit, exp=(exp,))
    # The frames give the size a calibration lacks (OpenCV's own files have none): K1 is what is missing.
    calib_case("empty", text="", exp=("missing 'K1'",))
    calib_case("JSON garbage", text="{{{ not yaml", exp=("line 1: '{' at the start: headtrack reads YAML fields",))
    add(Case("calib.yml", "/dev/zero", track_argv("{F}/test", "--calib", "/dev/zero"), ("character device",)))
    add(Case("calib.yml", "a folder", track_argv("{F}/test", "--calib", "{S}"), ("{S}",)))
    add(Case("calib.yml", "missing", track_argv("{F}/test", "--calib", "{S}/none.yml"), ("no such calibration file",)))

    # --- profile ---------------------------------------------------------------------------------------
    def profile_case(name, edit=None, action=None, exp=("profile.yml",), status=1, ok_note=None, creates=()):
        def setup(S):
            p = ctx.profiles(S)
            y = os.path.join(p, "u", "profile.yml")
            if edit:
                for old, new in edit:
                    replace_in(y, old, new)
            if action:
                action(p)
        argv = ["track", "--input", "{F}/test", "--user", "u", "--profiles", "{S}/profiles", "--no-udp",
                "--frames", "2"]
        add(Case("profile", name, argv, exp, setup=setup, status=status, ok_note=ok_note, creates=creates))

    for name, old, new, exp in [
        ("face_width as text (read as INT_MAX)", "face_width: *", "face_width: wide", "'face_width' is not a number"),
        ("face_width 2.5", "face_width: *", "face_width: 2.5", "not an integer"),
        ("face_width 4", "face_width: *", "face_width: 4", "is outside [8, 1024]"),
        ("face_width 100000", "face_width: *", "face_width: 100000", "is outside [8, 1024]"),
        ("face_width given twice", "face_width: *", "face_width: 38\nface_width: 40", "given twice"),
        ("image_width 640 (another rig)", "image_width: 320", "image_width: 640", "another rig"),
        ("image_width 65536", "image_width: 320", "image_width: 65536", "larger than 8192"),
        ("focal_px .nan", "focal_px: *", "focal_px: .nan", "not a finite"),
        ("focal_px 0", "focal_px: *", "focal_px: 0", "is outside"),
        ("version 2", "version: 1", "version: 2", "profile version 2"),
        ("another user's", "user: u", "user: v", "belongs to user 'v'"),
        ("banks.recognizer 0", "recognizer: 256", "recognizer: 0", "banks.recognizer' = 0"),
        ("banks.recognizer 300", "recognizer: 256", "recognizer: 300", "banks.recognizer' = 300"),
        ("banks.recognizer as text", "recognizer: 256", "recognizer: many", "not a number"),
        ("banks a number", "banks:\n   recognizer: 256\n   detector: 64\n   tracker: 8", "banks: 3", "banks"),
        ("an unknown bank", "tracker: 8", "tracker: 8\n   extra: 1", "unknown field 'banks.extra'"),
        ("confidence 200 %", "recognizer_confidence_max: *", "recognizer_confidence_max: 200", "is outside [0, 100]"),
        ("first_left of three numbers", "first_left: [", "first_left: [ 1,", "point"),
        ("training_frames -5", "training_frames: *", "training_frames: -5", "is outside"),
        ("trained_at a number", "trained_at: *", "trained_at: 5", "trained_at"),
    ]:
        profile_case(name, edit=[(old, new)], exp=(exp,))

    def bank(fn):
        return lambda p: fn(os.path.join(p, "u", "left_detector.png"))
    profile_case("a bank image missing", action=bank(os.remove), exp=("left_detector.png", "no such file"))
    profile_case("a bank image of text", action=bank(lambda f: write(f, "text")), exp=("left_detector.png", "not an image"))
    profile_case("a bank image truncated", action=bank(lambda f: write(f, read(f)[:200])), exp=("left_detector.png",))
    profile_case("a bank image 16x16", action=bank(lambda f: write(f, png(16, 16))), exp=("left_detector.png", "not the grid"))
    profile_case("a bank image in colour", action=bank(lambda f: write(f, png(16, 16, pixels=b"\x10" * 48, color_type=2))),
                 exp=("not an 8-bit grayscale",))
    profile_case("a bank image claiming 30000x30000", action=bank(lambda f: write(f, bomb_png(30000, 30000))),
                 exp=("larger than 8192",))
    profile_case("a bank image with marks outside the faces",
                 action=bank(lambda f: write(f, mark_outside(read(f)))), exp=("outside the faces",))
    profile_case("profile.yml missing", action=lambda p: os.remove(os.path.join(p, "u", "profile.yml")),
                 exp=("profile.yml': missing",))
    profile_case("profile.yml /dev/zero", action=lambda p: (os.remove(os.path.join(p, "u", "profile.yml")),
                                                           os.symlink("/dev/zero", os.path.join(p, "u", "profile.yml"))),
                 exp=("character device",))
    profile_case("no such user", action=lambda p: shutil.rmtree(os.path.join(p, "u")), exp=("no profile for user 'u'",))

    def half_swapped(p):
        # What a kill between the two renames of the old `train --force` left: the profile only under a
        # hidden name. A process id that cannot be alive (above pid_max).
        os.rename(os.path.join(p, "u"), os.path.join(p, ".u.old.4194305.0badc0de"))
        os.mkdir(os.path.join(p, ".u.partial.4194305.0badc0de"))
    profile_case("half swapped by a killed train (track said no profile)", action=half_swapped,
                 exp=("restored", "u"), status=0, ok_note="restored with a note, then tracked")

    def stale(p):
        os.mkdir(os.path.join(p, ".u.partial.4194305.12345678"))
        write(os.path.join(p, ".u.partial.4194305.12345678", "left_recognizer.png"), b"x" * 1000)
    profile_case("a killed run's staging folder beside it", action=stale, exp=("removed",), status=0,
                 ok_note="removed with a note, then tracked")

    # --- background --------------------------------------------------------------------------------------
    for name, old, new, exp in [
        ("background of 640x240", "image_width: 320", "image_width: 640", "background of 640x240"),
        ("frames 0", "frames: 4", "frames: 0", "is outside"),
        ("image_width as text", "image_width: 320", "image_width: x", "not a number"),
        ("a key twice", "frames: 4", "frames: 4\nframes: 5", "given twice"),
    ]:
        def setup(S, old=old, new=new):
            p = ctx.profiles(S)
            replace_in(os.path.join(p, "background", "background.yml"), old, new)
        add(Case("background", name, ["track", "--input", "{F}/test", "--user", "u", "--profiles", "{S}/profiles",
                                      "--no-udp"], (exp,), setup=setup))

    def bg_img(S):
        p = ctx.profiles(S)
        write(os.path.join(p, "background", "left.png"), png(16, 16))
    add(Case("background", "left.png of 16x16", ["track", "--input", "{F}/test", "--user", "u", "--profiles",
                                                 "{S}/profiles", "--no-udp"], ("left.png",), setup=bg_img))

    # --- tracker config ----------------------------------------------------------------------------------
    def config_case(name, text, exp, link=None):
        def setup(S):
            if link:
                os.symlink(link, os.path.join(S, "c.yml"))
            else:
                write(os.path.join(S, "c.yml"), text)
        add(Case("tracker config", name, track_argv("{F}/test", "--config", "{S}/c.yml"), (exp,), setup=setup))

    for name, text, exp in [
        ("smoothing_window 2.5 (became 2)", "smoothing_window: 2.5\n", "'smoothing_window' = 2.5 is not an integer"),
        ("background_test 0.5 (became true)", "background_test: 0.5\n", "not 0, 1, true or false"),
        ("background_test 2", "background_test: 2\n", "not 0, 1, true or false"),
        ("background_test yes", "background_test: yes\n", "not 0, 1, true or false"),
        ("a key twice", "min_depth_mm: 600\nmin_depth_mm: 700\n", "given twice"),
        ("an unknown field", "recognition_treshold: 9\n", "unknown field"),
        ("a threshold as text", "recognition_threshold: low\n", "not a number"),
        ("a threshold .nan", "recognition_threshold: .nan\n", "not a finite"),
        ("a threshold 1000", "recognition_threshold: 1000\n", "is outside"),
        ("min depth above max depth", "min_depth_mm: 5000\nmax_depth_mm: 1000\n", "min_depth_mm must be below"),
        ("disparity_margin 0", "disparity_margin: 0\n", "is outside"),
        ("smoothing_window 1000", "smoothing_window: 1000\n", "is outside"),
        ("a list at the top", "- 1\n", "c.yml"),
        ("binary", "\x00\x01\x02", "NUL byte"),
    ]:
        config_case(name, text, exp)
    config_case("/dev/zero", None, "character device", link="/dev/zero")

    # --- truth.csv and poses.csv (eval) ----------------------------------------------------------------
    good_truth = read(os.path.join(F, "test", "truth.csv")).decode().splitlines()
    good_poses = read(os.path.join(F, "poses.csv")).decode().splitlines()
    header_at = next(i for i, l in enumerate(good_truth) if l.startswith("frame,"))

    def eval_case(cls, name, truth=None, poses=None, exp=(), link=None):
        def setup(S):
            write(os.path.join(S, "truth.csv"), "\n".join(truth or good_truth) + "\n")
            write(os.path.join(S, "poses.csv"), "\n".join(poses or good_poses) + "\n")
            if link:
                os.remove(os.path.join(S, link[0]))
                os.symlink(link[1], os.path.join(S, link[0]))
        add(Case(cls, name, ["eval", "--truth", "{S}/truth.csv", "--poses", "{S}/poses.csv"], exp, setup=setup))

    def truth_with(col, value, row=1):
        t = list(good_truth)
        c = t[header_at + row].split(",")
        c[col] = value
        t[header_at + row] = ",".join(c)
        return t

    for name, col, value, exp in [
        ("x_mm nan (NaN figures before)", 5, "nan", "not a number"),
        ("x_mm 1677.24abc", 5, "1677.24abc", "not a number"),
        ("x_mm 1e308", 5, "1e308", "at most 1e7"),
        ("x_mm inf", 5, "inf", "not a number"),
        ("x_mm empty", 5, "", "not a number"),
        ("face_w negative", 12, "-40", "face_w and face_h must be positive"),
        ("face_w 0", 12, "0", "must be positive"),
        ("visible 2", 4, "2", "not 0 or 1"),
        ("visible true", 4, "true", "not 0 or 1"),
        ("person 0", 2, "0", "person must be 1 to 254"),
        ("person 300", 2, "300", "person must be 1 to 254"),
        ("person 1.5", 2, "1.5", "not an integer"),
        ("frame -1", 0, "-1", "negative frame"),
        ("frame 1e3", 0, "1e3", "not an integer"),
        ("time_s negative", 1, "-1", "negative time_s"),
        ("fraction_left 2", 17, "2", "within 0..1"),
        ("visible disagrees with both sides", 15, "0", "visible must be"),
    ]:
        eval_case("truth.csv", name, truth=truth_with(col, value), exp=("truth.csv", exp))
    rig_at = next(i for i, l in enumerate(good_truth) if l.startswith("# rig:"))
    for name, line, exp in [
        ("rig focal nan", good_truth[rig_at].replace("f = 523.336419 px", "f = nan px"), "malformed '# rig:'"),
        ("rig focal -5", good_truth[rig_at].replace("f = 523.336419 px", "f = -5 px"), "malformed '# rig:'"),
        ("rig 99999x99999", good_truth[rig_at].replace("320x240", "99999x99999"), "larger than 8192"),
        ("rig 320.5x240", good_truth[rig_at].replace("320x240", "320.5x240"), "malformed '# rig:'"),
        ("rig baseline 1e300", good_truth[rig_at].replace("baseline 300 mm", "baseline 1e300 mm"), "malformed '# rig:'"),
    ]:
        t = list(good_truth)
        t[rig_at] = line
        eval_case("truth.csv", name, truth=t, exp=(exp,))
    eval_case("truth.csv", "no rig line", truth=[l for l in good_truth if not l.startswith("# rig:")], exp=("no '# rig:'",))
    eval_case("truth.csv", "a wrong header", truth=[l.replace("frame,time_s", "frame,time") for l in good_truth],
              exp=("column header",))
    eval_case("truth.csv", "18 columns", truth=good_truth[: header_at + 1] + [",".join(good_truth[header_at + 1].split(",")[:18])] + good_truth[header_at + 2:],
              exp=("expected 19 columns",))
    eval_case("truth.csv", "a row twice", truth=good_truth + [good_truth[header_at + 1]], exp=("appears twice",))
    eval_case("truth.csv", "no row of person 1", truth=[l for l in good_truth if l.startswith("#") or l.startswith("frame,")],
              exp=("no row of person 1",))
    eval_case("truth.csv", "a 1 MB line", truth=good_truth + ["9" * (1 << 20)], exp=("longer than",))
    eval_case("truth.csv", "a link to /dev/zero (4.2 GB, 35 s before)", link=("truth.csv", "/dev/zero"), exp=("character device",))

    def poses_with(col, value, row=1, then=None):
        p = list(good_poses)
        c = p[row].split(",")
        c[col] = value
        if then:
            then(c)
        p[row] = ",".join(c)
        return p

    first_valid = next(i for i, l in enumerate(good_poses) if i > 0 and l.split(",")[4] == "1")
    for name, col, value, row, exp in [
        ("x_mm nan", 5, "nan", first_valid, "not a number"),
        ("x_mm 1677.24abc", 5, "1677.24abc", first_valid, "not a number"),
        ("x_mm 1e308", 5, "1e308", first_valid, "not a number within"),
        ("located 2", 3, "2", first_valid, "not 0 or 1"),
        ("valid yes", 4, "yes", first_valid, "not 0 or 1"),
        ("side up", 2, "up", first_valid, "side 'up'"),
        ("mode fly", 1, "fly", first_valid, "mode 'fly'"),
        ("confidence 200", 11, "200", first_valid, "confidence"),
        ("confidence -1", 11, "-1", first_valid, "confidence"),
        ("window_w 0", 14, "0", first_valid, "window_w"),
        ("window_w 2.5", 14, "2.5", first_valid, "window_w"),
        ("level 99", 17, "99", first_valid, "level"),
        ("frame_id -3", 0, "-3", first_valid, "frame_id"),
        ("frame_id 9999 (not in the truth)", 0, "9999", first_valid, "not a frame of"),
        ("stereo bogus", 18, "bogus", first_valid, "stereo 'bogus'"),
        ("valid without a position", 5, "", first_valid, "x_mm"),
    ]:
        eval_case("poses.csv", name, poses=poses_with(col, value, row), exp=("poses.csv", exp))
    eval_case("poses.csv", "a frame twice", poses=good_poses + [good_poses[1]], exp=("appears twice",))
    eval_case("poses.csv", "a wrong header", poses=["frame_id,x"] + good_poses[1:], exp=("header",))
    eval_case("poses.csv", "a column too many", poses=[good_poses[0]] + [good_poses[1] + ",1"] + good_poses[2:], exp=("expected 20 columns, found 21",))
    eval_case("poses.csv", "no poses", poses=good_poses[:1], exp=("no poses",))
    eval_case("poses.csv", "a link to /dev/zero", link=("poses.csv", "/dev/zero"), exp=("character device",))
    not_located = next((i for i, l in enumerate(good_poses) if i > 0 and l.split(",")[3] == "0"), None)
    if not_located is not None:
        eval_case("poses.csv", "a position where the face was not located",
                  poses=poses_with(12, "100", not_located), exp=("must be empty",))

    # --- latency log (latency-report) -------------------------------------------------------------------
    good_log = read(os.path.join(F, "latency.csv")).decode().splitlines()
    cols = good_log[next(i for i, l in enumerate(good_log) if l.startswith("frame_id"))].split(",")
    row_at = next(i for i, l in enumerate(good_log) if l and l[0].isdigit())

    def log_case(name, lines=None, exp=(), link=None, status=1, ok_note=None, creates=()):
        def setup(S):
            if link:
                os.symlink(link, os.path.join(S, "l.csv"))
            else:
                write(os.path.join(S, "l.csv"), "\n".join(lines) + "\n")
        add(Case("latency log", name, ["latency-report", "{S}/l.csv", "--warmup", "0", "--out", "{S}/report"], exp, setup=setup,
                 status=status, ok_note=ok_note, creates=creates))

    def log_with(col_name, value):
        lines = list(good_log)
        c = lines[row_at].split(",")
        c[cols.index(col_name)] = value
        lines[row_at] = ",".join(c)
        return lines

    s0 = next(c for c in cols if c.endswith("_start_ns") and c != "capture_start_ns")
    e0 = s0.replace("_start_ns", "_end_ns")
    log_case("stage times of 8e18 ns (looped forever, 4.2 GB)", log_with(e0, "8000000000000000000"), exp=("outside [0, 2^62)",))
    huge = [l for l in good_log]
    for i in range(row_at, len(huge)):
        if huge[i] and huge[i][0].isdigit():
            c = huge[i].split(",")
            for j, name in enumerate(cols):
                if name.endswith("_ns") and c[j]:
                    c[j] = str(4000000000000000000 + int(c[j]))
            huge[i] = ",".join(c)
    log_case("every time near 4e18 ns (within the range)", huge, exp=("report",), status=0,
             ok_note="report written (the plot ticks no longer loop)", creates=("report",))
    log_case("a negative time", log_with(e0, "-5"), exp=("outside [0, 2^62)",))
    log_case("a time 1.5", log_with(e0, "1.5"), exp=("is not an integer",))
    log_case("a time abc", log_with(e0, "abc"), exp=("is not an integer",))
    log_case("mode fly", log_with("mode", "fly"), exp=("mode 'fly'",))
    log_case("drop reason bogus", log_with("drop", "bogus"), exp=("unknown drop reason",))
    log_case("no end line (incomplete)", [l for l in good_log if not l.startswith("# end")], exp=("incomplete",))
    log_case("end line counting wrong", [l if not l.startswith("# end") else "# end records=999 lost=0" for l in good_log],
             exp=("the end line says 999 records",))
    log_case("text after the end line", good_log + ["1,2,3"], exp=("text after",))
    log_case("another magic", ["# some other log"] + good_log[1:], exp=("not a headtrack latency log",))
    log_case("version 9", ["# headtrack latency log v9"] + good_log[1:], exp=("unsupported version",))
    log_case("an unknown column", [l.replace("frame_id,", "frame_idx,") if l.startswith("frame_id") else l for l in good_log],
             exp=("unknown column",))
    log_case("run_mode sideways", [l.replace("run_mode=replay", "run_mode=sideways") for l in good_log], exp=("run_mode",))
    log_case("fields missing in a row", good_log[:row_at] + [",".join(good_log[row_at].split(",")[:3])] + good_log[row_at + 1:],
             exp=("fields, the column row has",))
    log_case("empty", [""], exp=("not a headtrack latency log",))
    log_case("a 1 MB line", good_log[:row_at] + ["1" * (1 << 20)] + good_log[row_at:], exp=("longer than",))
    log_case("/dev/zero", link="/dev/zero", exp=("character device",))
    add(Case("latency log", "a folder", ["latency-report", "{S}", "--out", "{S}/report"], ("folder",)))

    # --- scene files (simulate --scene) ------------------------------------------------------------------
    def scene_case(name, text, exp):
        def setup(S):
            write(os.path.join(S, "scene.yml"), text)
        add(Case("scene file", name, ["simulate", "--scene", "{S}/scene.yml", "--out", "{S}/out"], (exp,), setup=setup))

    base_scene = "frames: 2\nbackground:\n  type: uniform\n  gray: 60\n"
    for name, text, exp in [
        ("a key twice", base_scene + "frames: 3\n", "given twice"),
        ("frames 10^9", "frames: 1000000000\n", "must be 1 to 10^7"),
        ("frames 0", "frames: 0\n", "must be 1 to 10^7"),
        ("rig width 100000", base_scene + "rig: {width: 100000, height: 100}\n", "larger than 8192"),
        ("rig 8192x8192", base_scene + "rig: {width: 8192, height: 8192}\n", "more than 8388608"),
        ("rig fps .nan", base_scene + "rig: {fps: .nan}\n", "finite"),
        ("rig baseline -1", base_scene + "rig: {baseline_mm: -1}\n", "baseline_mm"),
        ("hfov 500", base_scene + "rig: {hfov_deg: 500}\n", "hfov_deg"),
        ("seed -1", base_scene + "seed: -1\n", "seed"),
        ("seed 2.5", base_scene + "seed: 2.5\n", "seed"),
        ("gray as text", "frames: 2\nbackground:\n  type: uniform\n  gray: dark\n", "must be a number"),
        ("an unknown key", base_scene + "colour: 1\n", "unknown key"),
        ("a person of an unknown type", base_scene + "people:\n  - type: ghost\n", "ghost"),
        ("a face image that is missing", base_scene + "people:\n  - type: face\n    image: none.png\n", "none.png"),
        ("sensor exposure .inf", base_scene + "sensor:\n  exposure_left: .inf\n", "finite"),
        ("sensor noise 1e9", base_scene + "sensor:\n  noise_sigma: 1e9\n", "within 0..255"),
        ("a trajectory from .nan", base_scene + "people:\n  - type: face\n    image: f.png\n    trajectory:\n      type: sweep\n      from: [.nan, 0, 1000]\n      to: [0, 0, 1000]\n", "finite"),
        ("shading_target grey", base_scene + "shading_target: grey\n", "shading_target"),
    ]:
        scene_case(name, text, exp)
    add(Case("scene file", "/dev/zero", ["simulate", "--scene", "/dev/zero", "--out", "{S}/out"], ("character device",)))

    def scene_bomb(S):
        write(os.path.join(S, "bomb.png"), bomb_png(30000, 30000))
        write(os.path.join(S, "scene.yml"), base_scene + "people:\n  - type: face\n    image: bomb.png\n")
    add(Case("scene file", "a face image claiming 30000x30000", ["simulate", "--scene", "{S}/scene.yml", "--out", "{S}/out"],
             ("larger than 8192",), setup=scene_bomb))

    def traj_case(name, text, exp):
        def setup(S):
            write(os.path.join(S, "t.csv"), text)
        add(Case("trajectory csv", name, ["simulate", "--out", "{S}/out", "--target", "image:{F}/face.pgm",
                                          "--trajectory", "csv:{S}/t.csv", "--frames", "2"], (exp,), setup=setup))
    for name, text, exp in [
        ("z_mm nan", "frame,x_mm,y_mm,z_mm\n0,0,0,nan\n", "finite numbers"),
        ("x 1e300", "0,1e300,0,1000\n", "finite numbers"),
        ("z negative", "0,0,0,-5\n", "z_mm must be positive"),
        ("frames going back", "0,0,0,1000\n5,0,0,1000\n3,0,0,1000\n", "frames must increase"),
        ("1677.24abc", "0,1677.24abc,0,1000\n1,0,0,1000\n", "finite numbers"),
        ("no rows", "frame,x_mm,y_mm,z_mm\n", "no trajectory rows"),
    ]:
        traj_case(name, text, exp)

    # --- flags ------------------------------------------------------------------------------------------
    def flag_case(cls, name, argv, exp, status=None):
        add(Case(cls, name, argv, exp, status=status))

    sim = ["simulate", "--out", "{S}/out", "--target", "none", "--frames", "2"]
    for flag, value in [("--fps", "nan"), ("--fps", "inf"), ("--fps", "-5"), ("--exposure-left", "nan"),
                        ("--exposure-right", "-inf"), ("--offset", "inf"), ("--noise", "nan"), ("--baseline", "nan"),
                        ("--baseline", "-300"), ("--hfov", "1e999"), ("--vignetting", "nan"), ("--gain-sigma", "inf"),
                        ("--shutter", "nan"), ("--white-level", "nan"), ("--offset-sigma", "nan")]:
        flag_case("simulate flags", "%s %s" % (flag, value), sim + [flag, value], (flag,))
    for name, more, exp in [("--size 100000x100", ["--size", "100000x100"], "larger than 8192"),
                            ("--size 0x0", ["--size", "0x0"], "size"), ("--size abc", ["--size", "abc"], "size"),
                            ("--size 8192x8192", ["--size", "8192x8192"], "more than 8388608"),
                            ("--at nan,0,1000", ["--at", "nan,0,1000"], "--at"),
                            ("--at 1,2", ["--at", "1,2"], "--at"),
                            ("--others 100", ["--others", "100"], "--others"),
                            ("--frames 0", ["--frames", "0"], "--frames"),
                            ("--frames 1e12", ["--frames", "1000000000000"], "frames")]:
        flag_case("simulate flags", name, sim + more, (exp,))
    tr = track_argv("{F}/test")
    for name, more, exp in [("--fps nan", ["--fps", "nan"], "--fps"), ("--frames -1", ["--frames", "-1"], "--frames"),
                            ("--frames abc", ["--frames", "abc"], "--frames"), ("--threads 0", ["--threads", "0"], "--threads"),
                            ("--threads 100000", ["--threads", "100000"], "--threads"),
                            ("--roi-margin without cameras", ["--roi-margin", "10"], "--roi-margin"),
                            ("--roi-fps nan", ["--roi-fps", "nan"], "--roi-fps"),
                            ("--realtime 100", ["--realtime", "100"], "--realtime"),
                            ("--camera-clock moon", ["--camera-clock", "moon"], "--camera-clock")]:
        flag_case("track flags", name, tr + more, (exp,))
    udp = ["track", "--input", "{F}/test", "--user", "u", "--profiles", "{F}/profiles", "--frames", "2"]
    for name, more, exp in [
        ("--udp 127.0.0.1:65535 (headtrack port wrapped to 0)", ["--udp", "127.0.0.1:65535"], "leaves no next port"),
        ("--udp 255.255.255.255:4242 (EACCES, silent before)", ["--udp", "255.255.255.255:4242"], "broadcast address"),
        ("--udp-headtrack 255.255.255.255:4243", ["--udp-headtrack", "255.255.255.255:4243"], "broadcast address"),
        ("--udp 127.0.0.1:0", ["--udp", "127.0.0.1:0"], "not in 1..65535"),
        ("--udp 127.0.0.1:70000", ["--udp", "127.0.0.1:70000"], "not in 1..65535"),
        ("--udp 127.0.0.1", ["--udp", "127.0.0.1"], "no port"),
        ("--udp :4242", ["--udp", ":4242"], "no host"),
        ("--udp 127.0.0.1:42x", ["--udp", "127.0.0.1:42x"], "not a number"),
        ("--udp no.such.host.invalid:4242", ["--udp", "no.such.host.invalid:4242"], "cannot resolve"),
        ("--udp [::1:4242", ["--udp", "[::1:4242"], "without ']'"),
    ]:
        flag_case("UDP destinations", name, udp + more, (exp,))
    for name, argv, exp in [
        ("--cpu avx1024", ["--cpu", "avx1024", "cpu"], "--cpu"),
        ("--max-frame-side 0", ["--max-frame-side", "0", "cpu"], "--max-frame-side"),
        ("--max-frame-pixels -1", ["--max-frame-pixels", "-1", "cpu"], "--max-frame-pixels"),
        ("a 320x240 recording under --max-frame-side 100", ["--max-frame-side", "100"] + track_argv("{F}/test"),
         "--max-frame-side"),
        ("train --ellipse-left nan,1,2,3", ["train", "--input", "{F}/test", "--user", "x", "--profiles", "{S}/p",
                                            "--ellipse-left", "nan,1,2,3"], "--ellipse-left"),
        ("train --ellipse-left 1,2,3", ["train", "--input", "{F}/test", "--user", "x", "--profiles", "{S}/p",
                                        "--ellipse-left", "1,2,3"], "--ellipse-left"),
        ("train --user ../../etc", ["train", "--input", "{F}/test", "--user", "../../etc", "--profiles", "{S}/p",
                                    "--ellipse-left", "100,100,40,48"], "--user '../../etc'"),
        ("record --fps nan", ["record", "--input", "{F}/test", "--out", "{S}/o", "--fps", "nan"], "--fps"),
        ("record --frames -2", ["record", "--input", "{F}/test", "--out", "{S}/o", "--frames", "-2"], "--frames"),
        ("record --frame-format tiff", ["record", "--input", "{F}/test", "--out", "{S}/o", "--frame-format", "tiff"],
         "--frame-format"),
        ("simulate --frame-format PGM", ["simulate", "--out", "{S}/o", "--target", "none", "--frames", "2",
                                         "--frame-format", "PGM"], "--frame-format"),
    ]:
        flag_case("other flags", name, argv, (exp,))
    add(Case("other flags", "HEADTRACK_CPU=avx1024", ["cpu"], ("HEADTRACK_CPU",), status=2,
             env={"HEADTRACK_CPU": "avx1024"}))  # a usage error, as a bad --cpu

    # --- outputs -----------------------------------------------------------------------------------------
    def out_case(name, more, exp, setup=None, status=1, ok_note=None, creates=(), argv=None):
        add(Case("outputs", name, argv or (track_argv("{F}/test") + more), exp, setup=setup, status=status,
                 ok_note=ok_note, creates=creates))

    out_case("--poses X --latency-log X (both wrote one temporary name)", ["--poses", "{S}/x.csv", "--latency-log", "{S}/x.csv"],
             ("both name",))
    out_case("--poses X --latency-log ./X", ["--poses", "{S}/x.csv", "--latency-log", "{S}/./x.csv"], ("both name",))
    out_case("--poses a folder", ["--poses", "{S}"], ("it is a folder",))
    out_case("--poses in a missing folder", ["--poses", "{S}/no/such/p.csv"], ("does not exist",))
    out_case("--latency-log in a missing folder", ["--latency-log", "{S}/no/l.csv"], ("does not exist",))
    out_case("--poses /dev/null (replaced it before, as root)", ["--poses", "/dev/null"], ("poses: /dev/null",), status=0,
             ok_note="written in place; /dev/null is still the device")
    out_case("--poses a FIFO nobody reads", ["--poses", "{S}/fifo"], ("a FIFO that nobody reads",),
             setup=lambda S: os.mkfifo(os.path.join(S, "fifo")))
    out_case("--poses a dangling link", ["--poses", "{S}/link.csv"], ("does not exist",),
             setup=lambda S: os.symlink(os.path.join(S, "nowhere", "x"), os.path.join(S, "link.csv")))
    out_case("--poses a link to a file (written through, link kept)", ["--poses", "{S}/link.csv"], ("poses:",),
             setup=lambda S: (write(os.path.join(S, "real.csv"), "old\n"), os.symlink("real.csv", os.path.join(S, "link.csv"))),
             status=0, ok_note="the linked file replaced whole, the link kept", creates=("real.csv",))
    out_case("--poses a socket", ["--poses", "{S}/sock"], ("it is a socket",), setup=make_socket)
    for name, argv, exp, setup in [
        ("record --out an existing non-recording folder", ["record", "--input", "{F}/test", "--out", "{S}/docs", "--force"],
         ("is not a recording",), lambda S: write(os.path.join(S, "docs", "notes.txt"), "mine\n")),
        ("record --out an existing file", ["record", "--input", "{F}/test", "--out", "{S}/f", "--force"],
         ("not a folder",), lambda S: write(os.path.join(S, "f"), "mine\n")),
        ("record --out inside a missing folder", ["record", "--input", "{F}/test", "--out", "{S}/a/b"], ("does not exist",), None),
        ("record --out an existing recording without --force", ["record", "--input", "{F}/test", "--out", "{S}/rec"],
         ("already exists",), lambda S: ctx.rec(S)),
        ("simulate --out a file", ["simulate", "--out", "{S}/f", "--target", "none", "--frames", "2", "--force"],
         ("not a folder",), lambda S: write(os.path.join(S, "f"), "mine\n")),
        ("latency-report --out a file", ["latency-report", "{F}/latency.csv", "--warmup", "0", "--out", "{S}/f"], ("{S}/f",),
         lambda S: write(os.path.join(S, "f"), "mine\n")),
        ("train --profiles a file", ["train", "--input", "{F}/test", "--user", "x", "--profiles", "{S}/f",
                                     "--ellipse-left", "100,100,40,48"], ("{S}/f",), lambda S: write(os.path.join(S, "f"), "mine\n")),
        ("calibrate shading --out a file", ["calibrate", "shading", "--black", "{F}/empty", "--white", "{F}/empty",
                                            "--out", "{S}/f"], ("{S}/f",), lambda S: write(os.path.join(S, "f"), "mine\n")),
    ]:
        out_case(name, None, exp, setup=setup, argv=argv)

    # --- record: links inside a recording ----------------------------------------------------------------
    def linked(kind):
        def setup(S):
            r = ctx.rec(S)
            if kind == "truth":
                os.remove(os.path.join(r, "truth.csv"))
                os.symlink("/etc/shadow", os.path.join(r, "truth.csv"))
            elif kind == "labels":
                shutil.rmtree(os.path.join(r, "labels"))
                os.makedirs(os.path.join(S, "other", "tree"))
                write(os.path.join(S, "other", "tree", "secret.txt"), "secret\n")
                os.symlink(os.path.join(S, "other"), os.path.join(r, "labels"))
            elif kind == "label file":
                f = os.path.join(r, "labels", "left", "000000.png")
                os.remove(f)
                os.symlink("/etc/passwd", f)
            elif kind == "calib":
                os.remove(os.path.join(r, "calib.yml"))
                os.symlink("/etc/hostname", os.path.join(r, "calib.yml"))
        return setup
    for kind, exp in [("truth", "truth.csv"), ("labels", "labels"), ("label file", "000000.png"), ("calib", "calib.yml")]:
        add(Case("record: links in a recording", "%s linked elsewhere (copied before)" % kind,
                 ["record", "--input", "{S}/rec", "--out", "{S}/copy"], (exp, "symbolic link"), setup=linked(kind)))

    # --- image and video sources -------------------------------------------------------------------------
    def images_case(name, left, right, exp):
        def setup(S):
            for side, files in (("L", left), ("R", right)):
                os.makedirs(os.path.join(S, side))
                for n, data in files.items():
                    write(os.path.join(S, side, n), data)
        add(Case("image and video sources", name, ["record", "--input", "images:{S}/L,{S}/R", "--out", "{S}/o"], (exp,),
                 setup=setup))
    ok = png(32, 24)
    images_case("a header claiming 32768x32768", {"0.png": bomb_png(32768, 32768)}, {"0.png": ok}, "larger than 8192")
    images_case("sizes differ", {"0.png": ok}, {"0.png": png(30, 24)}, "image sizes differ")
    images_case("a later image of another size", {"0.png": ok, "1.png": png(16, 16)}, {"0.png": ok, "1.png": ok}, "1.png")
    images_case("counts differ", {"0.png": ok, "1.png": ok}, {"0.png": ok}, "image counts differ")
    images_case("a text file named .png", {"0.png": b"text"}, {"0.png": ok}, "not an image of a format")
    images_case("a PGM claiming 40000x3", {"0.pgm": b"P5\n40000 3\n255\n"}, {"0.pgm": ok}, "larger than 8192")
    images_case("a BMP claiming 100000 wide", {"0.bmp": b"BM" + b"\0" * 12 + struct.pack("<IiiHH", 40, 100000, 10, 1, 8)},
                {"0.bmp": ok}, "larger than 8192")
    for name, spec, exp, setup in [
        ("video: a text file", "video:{S}/a.mp4,{S}/a.mp4", "cannot open as a video", lambda S: write(os.path.join(S, "a.mp4"), "x")),
        ("video: missing", "video:{S}/no.mp4,{S}/no.mp4", "no such video file", None),
        ("video: one name", "video:{S}/a.mp4", "LEFT,RIGHT", None),
        ("sbs: a folder", "sbs:{S}", "not a file", None),
        ("an unknown prefix", "webcam:0", "unknown source type", None),
        ("images: a pattern with two %d", "images:{S}/%d%d.png,{S}/%d.png", "more than one", None),
        ("images: a width of 99", "images:{S}/%099d.png,{S}/%d.png", "field width", None),
    ]:
        add(Case("image and video sources", name, ["record", "--input", spec, "--out", "{S}/o"], (exp,), setup=setup))
    return cases


def open_bytes_jpeg():
    # A tiny baseline JPEG (8x8 gray) built from its parts: SOI, DQT, SOF0, DHT (empty), SOS, EOI.
    return (b"\xff\xd8" + b"\xff\xdb\x00\x43\x00" + bytes([1] * 64) +
            b"\xff\xc0\x00\x0b\x08\x00\x08\x00\x08\x01\x01\x11\x00" + b"\xff\xd9")


def mark_outside(png_bytes):
    # Decoding is headtrack's job; here the corner pixel of the first row is changed in a re-encoded copy.
    import struct as _s
    pos = 8
    w = h = 0
    idat = b""
    while pos < len(png_bytes):
        n = _s.unpack(">I", png_bytes[pos:pos + 4])[0]
        kind = png_bytes[pos + 4:pos + 8]
        data = png_bytes[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype = _s.unpack(">IIBB", data[:10])
        elif kind == b"IDAT":
            idat += data
        pos += 12 + n
    raw = bytearray(zlib.decompress(idat))
    # Undo the filters of the first row only if it is unfiltered; otherwise build unfiltered rows.
    stride = w + 1
    rows = []
    prev = bytearray(w)
    for y in range(h):
        f = raw[y * stride]
        line = bytearray(raw[y * stride + 1:(y + 1) * stride])
        for x in range(w):
            a = line[x - 1] if x > 0 else 0
            b = prev[x]
            c = prev[x - 1] if x > 0 else 0
            if f == 1:
                line[x] = (line[x] + a) & 255
            elif f == 2:
                line[x] = (line[x] + b) & 255
            elif f == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pr = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[x] = (line[x] + pr) & 255
        rows.append(line)
        prev = line
    rows[0][0] = 0 if rows[0][0] != 0 else 255
    return png(w, h, body=zlib.compress(b"".join(b"\x00" + bytes(r) for r in rows)))


def make_socket(S):
    import socket
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.bind(os.path.join(S, "sock"))
    s.close()


# ---------------------------------------------------------------------------------------------------

def check(case, status, out, seconds, rss, killed, before, after, S, fixture_before, fixture_after):
    problems = []
    if killed:
        problems.append("ran past %.0f s (killed)" % LIMIT_S)
    elif status < 0:
        problems.append("died by signal %d" % -status)
    elif case.status is None:
        if status == 0:
            problems.append("exit 0, expected an error")
    elif case.status == 1 and status != 1:
        # A flag the parser refuses is a usage error: CLI11's own exit codes (issue 12 makes it 2).
        if not (status > 1 and any(a.startswith("--") for a in case.argv)):
            problems.append("exit %d, expected 1" % status)
    elif case.status != 1 and status != case.status:
        problems.append("exit %d, expected %d" % (status, case.status))
    if case.status == 1 and status != 0 and "error" not in out and "Run with --help" not in out:
        problems.append("no error message")
    for e in case.expect:
        e = e.replace("{S}", S)
        if e not in out:
            problems.append("message lacks %r" % e)
    for t in DEVELOPER_TEXTS:
        if t in out:
            problems.append("developer text %r" % t)
    if rss > LIMIT_RSS_KIB:
        problems.append("resident memory %.0f MiB" % (rss / 1024))
    if seconds > LIMIT_S:
        problems.append("%.1f s" % seconds)
    # Nothing left behind: the scratch folder holds what the setup made, plus only what the case allows.
    created = {k for k in after if k not in before}
    allowed = set()
    for c in case.creates:
        allowed |= {k for k in created if k == c or k.startswith(c + os.sep)}
    if case.status == 0 and case.ok_note and "restored" in case.ok_note:
        allowed |= {k for k in created if k.startswith("profiles")}
    left = sorted(created - allowed)
    if left:
        problems.append("left behind: %s" % ", ".join(left[:4]))
    changed = sorted(k for k in before if k in after and before[k] != after[k] and k not in case.creates)
    gone = sorted(k for k in before if k not in after)
    if case.status == 1 and (changed or gone):
        problems.append("changed or removed: %s" % ", ".join((changed + gone)[:4]))
    if fixture_before != fixture_after:
        problems.append("the fixture changed")
    return problems


def first_line(out):
    for line in out.splitlines():
        if "headtrack: error:" in line or "Run with --help" not in line and line.strip():
            return line.strip()
    return ""


def md_escape(s):
    return s.replace("|", "\\|").replace("\n", " ")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", required=True)
    ap.add_argument("--work", default=None)
    ap.add_argument("--markdown", default=None)
    ap.add_argument("--only", default=None)
    a = ap.parse_args()
    binary = os.path.abspath(a.binary)
    work = os.path.abspath(a.work or os.path.join(os.environ.get("TMPDIR", "/tmp"), "headtrack-bad-inputs-%d" % os.getpid()))
    if os.path.exists(work):
        shutil.rmtree(work)
    os.makedirs(work)
    fixture = os.path.join(work, "fixture")
    t0 = time.monotonic()
    make_fixture(binary, fixture)
    print("fixture built in %.1f s" % (time.monotonic() - t0), flush=True)
    ctx = Ctx(fixture)
    cases = build_cases(ctx)
    if a.only:
        cases = [c for c in cases if a.only in c.name or a.only in c.cls]
    fixture_before = tree_state(fixture)
    rows = []
    failures = 0
    t0 = time.monotonic()
    for i, c in enumerate(cases):
        S = os.path.join(work, "case%03d" % i)
        os.makedirs(S)
        if c.setup:
            c.setup(S)
        argv = [x.replace("{S}", S).replace("{F}", fixture) for x in c.argv]
        before = tree_state(S)
        status, out, seconds, rss, killed = run(binary, argv, c.env, S)
        after = tree_state(S)
        fixture_after = tree_state(fixture)
        problems = check(c, status, out, seconds, rss, killed, before, after, S, fixture_before, fixture_after)
        if fixture_after != fixture_before:
            fixture_before = fixture_after
        outcome = first_line(out).replace(S, "S").replace(fixture, "F")
        if c.ok_note and not problems:
            outcome = c.ok_note + ": " + outcome
        rows.append((c, status, outcome, seconds, rss, problems))
        if problems:
            failures += 1
            print("FAIL [%s] %s: %s\n  headtrack %s\n  %s" % (c.cls, c.name, "; ".join(problems), " ".join(argv),
                                                          out.strip().replace("\n", "\n  ")[:2000]), flush=True)
        shutil.rmtree(S, ignore_errors=True)
    print("%d bad inputs in %.1f s: %d behaved, %d did not" % (len(cases), time.monotonic() - t0,
                                                            len(cases) - failures, failures), flush=True)
    if a.markdown:
        by_class = {}
        for r in rows:
            by_class.setdefault(r[0].cls, []).append(r)
        with open(a.markdown, "w") as f:
            f.write("| class | input | exit | outcome (first line; S = the case's folder) | s | MiB |\n")
            f.write("|---|---|---:|---|---:|---:|\n")
            for cls, rs in by_class.items():
                for c, status, outcome, seconds, rss, problems in rs:
                    mark = "" if not problems else " **FAILED: %s**" % "; ".join(problems)
                    f.write("| %s | %s | %d | %s%s | %.2f | %.0f |\n" % (cls, md_escape(c.name), status,
                                                                      md_escape(outcome[:220]), mark, seconds, rss / 1024))
            f.write("\n%d inputs in %d classes; %d behaved.\n" % (len(rows), len(by_class), len(rows) - failures))
    shutil.rmtree(work, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
