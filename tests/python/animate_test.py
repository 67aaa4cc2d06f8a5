"""revreplay animate on a real `run --record-activity`: the frame count of an MP4 and a GIF equals
N = floor((T1 - T0) * fps / speed + 1e-9) + 1 (ffprobe), the frame entering the replay window
differs from the one before it, the replay mark (magenta border) is in exactly the frames of the
replay window and the reward mark (blue) in the reward period before it, the raster and single
frame are written, and bad input exits 2 with a message naming what is wrong.

usage: animate_test.py REVREPLAY_BINARY SOURCE_DIR
"""
import csv
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np
from PIL import Image, ImageSequence

BIN, SRC = sys.argv[1], sys.argv[2]
EPS = 1e-9
ENV = dict(os.environ, REVREPLAY_DATA=SRC)  # this source tree's experiments/animate.py
ENV.pop("REVREPLAY_PYTHON", None)           # the default interpreter, /usr/bin/python3
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)
    return ok


def run(args, expect=0, env=None):
    p = subprocess.run(args, capture_output=True, text=True, env=env or ENV)
    if expect is not None and p.returncode != expect:
        print("command:", " ".join(args), "\nexit", p.returncode, "\nstdout:", p.stdout, "\nstderr:", p.stderr)
        raise SystemExit("FAIL: exit %d, expected %d" % (p.returncode, expect))
    return p


def frames_expected(t0, t1, fps, speed):
    return int(math.floor((t1 - t0) * fps / speed + EPS)) + 1


def ffprobe_frames(path):
    p = run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
             "stream=nb_read_frames", "-of", "default=nokey=1:noprint_wrappers=1", path])
    return int(p.stdout.strip())


def mp4_frames(path, out_dir):
    run(["ffmpeg", "-v", "error", "-i", path, "-vsync", "0", os.path.join(out_dir, "f_%04d.png")])
    names = sorted(f for f in os.listdir(out_dir) if f.startswith("f_"))
    return [np.asarray(Image.open(os.path.join(out_dir, f)).convert("RGB"), dtype=np.int16) for f in names]


def gif_frames(path):
    with Image.open(path) as im:
        return [np.asarray(f.convert("RGB"), dtype=np.int16) for f in ImageSequence.Iterator(im)]


def share(img, rgb, tol):
    """Fraction of pixels within tol (per channel) of rgb."""
    d = np.abs(img - np.array(rgb, dtype=np.int16)).max(axis=2)
    return float((d <= tol).mean())


MAGENTA, BLUE = (255, 0, 255), (10, 108, 255)

start = time.time()
tmp = tempfile.mkdtemp(prefix="revreplay_animate_")
try:
    D = os.path.join(tmp, "run")
    run([BIN, "run", "--out", D, "--experiments", "1", "--trials", "2", "--body", "kinematic", "--integrator",
         "euler", "--seed", "1", "--record-activity", "--quiet"])
    act = os.path.join(D, "activity", "exp_00000.csv")
    check(os.path.isfile(act), "run --record-activity wrote activity/exp_00000.csv")
    # The rows' trial and time, and the events, to find the goal visit and the trial clock.
    trial_t = {}
    with open(act) as f:
        r = csv.reader(f)
        head = next(r)
        it, itime = head.index("trial"), head.index("t")
        for row in r:
            trial_t.setdefault(int(row[it]), []).append(float(row[itime]))
    events = [(int(e["trial"]), float(e["t"]), e["event"])
              for e in csv.DictReader(open(os.path.join(D, "activity", "exp_00000_events.csv")))]
    goal_trials = sorted({tr for tr, _, name in events if name == "replay_injection_start"})
    if not goal_trials:
        raise SystemExit("FAIL: no trial of the run reached the goal with a replay (events: %s)" % events[:20])
    N = 1 if 1 in goal_trials else goal_trials[0]
    ts = trial_t[N]
    dt = float(np.median(np.diff(ts)))
    earlier = [t for k, v in trial_t.items() for t in v if t < ts[0]]
    floor = max(earlier) if earlier else 0.0
    t0 = ts[0] - dt if ts[0] - dt >= floor - EPS else ts[0]  # trial time 0 (docs/cli.md)
    inj = min(t for tr, t, name in events if tr == N and name == "replay_injection_start")
    reset = min(t for tr, t, name in events if tr == N and name == "reset" and t > inj)
    reward_on = max(t for tr, t, name in events if tr == N and name == "reward_on" and t <= inj)
    end = ts[-1] - t0
    print("trial %d: t0 %.3f, reward on %.3f, replay window [%.3f, %.3f), end %.3f (trial time)"
          % (N, t0, reward_on - t0, inj - t0, reset - t0, end))

    def phase(tau):
        te = t0 + tau
        if inj - EPS <= te < reset - EPS:
            return "replay"
        if reward_on + 0.05 <= te < inj - EPS:
            return "reward"
        if te < reward_on - 0.05 or te >= reset + 0.05:
            return "other"
        return "edge"  # within 50 ms of the reward onset or the reset: not asserted

    T0 = math.floor((inj - t0 - 1.2) * 100) / 100  # 1.2-1.21 s before the injection, in the reward period
    T1 = T0 + 2.0
    for ext, fps, speed in ((".mp4", 6.0, 0.5), (".gif", 5.0, 0.5)):
        out = os.path.join(tmp, "replay" + ext)
        p = run([BIN, "animate", "--run", D, "--experiment", "0", "--trial", str(N), "--out", out, "--fps", repr(fps),
                 "--speed", repr(speed), "--from", "%.2f" % T0, "--to", "%.2f" % T1])
        n = frames_expected(T0, T1, fps, speed)
        got = ffprobe_frames(out)
        check(got == n, "%s: ffprobe counts %d frames, the formula %d" % (ext, got, n))
        fdir = os.path.join(tmp, "frames" + ext[1:])
        os.makedirs(fdir)
        frames = mp4_frames(out, fdir) if ext == ".mp4" else gif_frames(out)
        check(len(frames) == n, "%s: %d frames extracted" % (ext, len(frames)))
        taus = [T0 + k * speed / fps for k in range(n)]
        phases = [phase(tau) for tau in taus]
        inside = [k for k, ph in enumerate(phases) if ph == "replay"]
        if not check(len(inside) >= 2 and inside[0] >= 1, "%s: frames %s are in the replay window" % (ext, inside)):
            continue
        kb, ki = inside[0] - 1, inside[0]
        h, w = frames[0].shape[:2]
        diff = float(np.abs(frames[ki] - frames[kb]).mean())
        check(diff > 2.0, "%s: frame %d (in the window) differs from frame %d (just before): mean |diff| %.2f"
              % (ext, ki, kb, diff))
        # The sweep: the arena's place cells light up a little into the window.
        ks = min(inside, key=lambda k: abs(taus[k] - (inj - t0 + 0.15)))
        y0, y1, x0, x1 = int(0.10 * h), int(0.80 * h), int(0.08 * w), int(0.60 * w)
        darc = float(np.abs(frames[ks][y0:y1, x0:x1] - frames[kb][y0:y1, x0:x1]).mean())
        check(darc > 1.0, "%s: the arena changes between frame %d (%.2f s into the replay) and frame %d: %.2f"
              % (ext, ks, taus[ks] - (inj - t0), kb, darc))
        tol = 70 if ext == ".mp4" else 40
        for k, ph in enumerate(phases):
            m, b = share(frames[k], MAGENTA, tol), share(frames[k], BLUE, tol)
            if ph == "replay":
                check(m > 0.03, "%s frame %d (%s): replay colour on %.1f %% of the pixels" % (ext, k, ph, 100 * m))
            elif ph == "reward":
                check(m < 0.0005 and b > 0.03, "%s frame %d (%s): replay colour %.2f %%, reward colour %.1f %%"
                      % (ext, k, ph, 100 * m, 100 * b))
            elif ph == "other":
                check(m < 0.0005, "%s frame %d (%s): replay colour %.2f %%" % (ext, k, ph, 100 * m))
        print("  %s" % p.stdout.strip())
    # The whole trial with the defaults of --from/--to: T1 is the trial's end.
    out = os.path.join(tmp, "whole.gif")
    run([BIN, "animate", "--run", D, "--trial", str(N), "--out", out, "--fps", "2", "--speed", "4"])
    n = frames_expected(0.0, end, 2.0, 4.0)
    got = ffprobe_frames(out)
    check(got == n, "whole trial (--fps 2 --speed 4): ffprobe counts %d frames, the formula %d" % (got, n))

    # Raster and one frame.
    ras = os.path.join(tmp, "raster.png")
    run([BIN, "animate", "--run", D, "--trial", str(N), "--raster", ras])
    ok = os.path.isfile(ras) and os.path.getsize(ras) > 20000
    if check(ok, "--raster wrote a PNG of %d bytes" % (os.path.getsize(ras) if os.path.isfile(ras) else 0)):
        img = np.asarray(Image.open(ras).convert("RGB"), dtype=np.int16)
        colours = len(np.unique(img.reshape(-1, 3), axis=0))
        check(colours > 100, "--raster: %d distinct colours (a raster, not a blank page)" % colours)
        check(share(img, MAGENTA, 40) > 0.0005, "--raster: the replay window is marked")
    fp = os.path.join(tmp, "frame.png")
    run([BIN, "animate", "--run", D, "--trial", str(N), "--frame-png", fp, "--at", "%.3f" % (inj - t0 + 0.15)])
    if check(os.path.isfile(fp), "--frame-png wrote a PNG"):
        img = np.asarray(Image.open(fp).convert("RGB"), dtype=np.int16)
        check(img.shape[:2] == (600, 800), "--frame-png: 800 x 600 at the default dpi (%s)" % (img.shape[:2],))
        check(share(img, MAGENTA, 30) > 0.03, "--frame-png at %.2f s into the replay shows REPLAY" % 0.15)

    # HDF5 activity: the same raster as from the CSV.
    H = os.path.join(tmp, "run_h5")
    run([BIN, "run", "--out", H, "--experiments", "1", "--trials", "2", "--body", "kinematic", "--integrator",
         "euler", "--seed", "1", "--record-activity", "--format", "hdf5", "--quiet"])
    ras5 = os.path.join(tmp, "raster_h5.png")
    run([BIN, "animate", "--run", H, "--trial", str(N), "--raster", ras5])
    with open(ras, "rb") as a, open(ras5, "rb") as b:
        check(a.read() == b.read(), "--format hdf5: the raster equals the CSV's, byte for byte")

    # Bad input: exit 2, naming what is wrong, nothing written.
    bad_out = os.path.join(tmp, "bad.gif")
    cases = [
        (["--run", os.path.join(tmp, "no_such_run"), "--trial", "1", "--out", bad_out], "no_such_run"),
        (["--run", D, "--trial", "99", "--out", bad_out], "trial 99"),
        (["--run", D, "--experiment", "5", "--trial", "1", "--out", bad_out], "experiment 5"),
        (["--run", D, "--trial", "1", "--out", os.path.join(tmp, "x.avi")], "--out"),
        (["--run", D, "--trial", "1", "--out", bad_out, "--fps", "0"], "--fps"),
        (["--run", D, "--trial", "1", "--out", bad_out, "--speed", "nan"], "--speed"),
        (["--run", D, "--trial", "1", "--out", bad_out, "--from", "3", "--to", "2"], "--to"),
        (["--run", D, "--trial", "1"], "--out"),
        (["--run", D, "--trial", str(N), "--frame-png", os.path.join(tmp, "f.png")], "--at"),
        (["--run", tmp, "--trial", "1", "--out", bad_out], "activity"),
    ]
    if 1 not in goal_trials:
        cases.append((["--run", D, "--trial", "1", "--raster", os.path.join(tmp, "r.png")], "no goal visit"))
    for args, word in cases:
        p = run([BIN, "animate"] + args, expect=None)
        check(p.returncode == 2 and word in p.stderr and not os.path.exists(bad_out),
              "animate %s: exit %d, message names '%s': %s" % (" ".join(a.replace(tmp, "$TMP") for a in args),
                                                               p.returncode, word, p.stderr.strip().replace(tmp, "$TMP")))
    p = run([BIN, "animate", "--run", D, "--trial", str(N), "--out", bad_out], expect=None,
            env=dict(ENV, REVREPLAY_PYTHON=os.path.join(tmp, "no_python")))
    check(p.returncode == 2 and "REVREPLAY_PYTHON" in p.stderr, "REVREPLAY_PYTHON unusable: exit %d: %s"
          % (p.returncode, p.stderr.strip().replace(tmp, "$TMP")))
    p = run([BIN, "animate", "--help"])
    missing = [o for o in ("--run", "--experiment", "--trial", "--out", "--frame-png", "--raster", "--at", "--fps",
                           "--speed", "--from", "--to", "--dpi") if o not in p.stdout]
    check(not missing, "animate --help documents every option%s" % (" (missing %s)" % missing if missing else ""))
finally:
    shutil.rmtree(tmp, ignore_errors=True)

print("%.1f s" % (time.time() - start))
if failures:
    print("%d check(s) failed" % len(failures))
    sys.exit(1)
print("all checks passed")
