#!/usr/bin/python3
"""Animate one trial of a `revreplay run --record-activity` directory, or draw its replay raster.

usage:
  animate.py --run DIR [--experiment K] --trial N --out FILE.mp4|FILE.gif
             [--fps 20] [--speed 1.0] [--from T0] [--to T1] [--dpi 100]
  animate.py --run DIR [--experiment K] --trial N --frame-png FILE.png --at T [--dpi 100]
  animate.py --run DIR [--experiment K] --trial N --raster FILE.png [--from T0] [--to T1] [--dpi 100]

Input: DIR/manifest.json (arena, goal size, timeout and the place cells' maximum rate are read
from its "config"), DIR/trials.csv (where the trial's goal was: its goal_x, goal_y, as the task put
it) and DIR/activity/exp_<K>.h5 or DIR/activity/exp_<K>.csv + exp_<K>_events.csv + cells.csv
(HDF5 is used when both exist). Times given on the command line (--from, --to, --at)
are trial time: seconds since the trial began, which is one row interval (--activity-dt) before
the trial's first row (a row is the state at the end of its interval; if that would reach back
past the previous trial's last row or 0, the first row itself is trial time 0).

Animation (--out; MP4 through matplotlib's ffmpeg writer, GIF through its Pillow writer, chosen
by the suffix). Frame k (k = 0 .. N-1) shows trial time T0 + k * speed / fps, with

    N = floor((T1 - T0) * fps / speed + 1e-9) + 1

where T0 = --from (default 0) and T1 = --to (default, and at most, the trial time of the trial's
last row). Each frame shows the last activity row at or before its time. Every frame carries its
frame number, so no two consecutive frames are identical (the GIF writer would merge them).

What a frame shows: the arena and the goal square; the place cells as tiles at their field
centres coloured by rate; the path of this trial so far; the robot (triangle, pointing along its
heading); the action cells' population vector as an arrow from the robot (length 0.3 m x
min(magnitude, 2)); the rate-weighted centre of the place-cell activity (while the cells fire more than
5 Hz in total) and, in the replay window, its track since the injection; the trial and experiment
clocks. The reward period at the goal is marked by a blue frame border and the label "REWARD";
the replay window [replay_injection_start, reset) by a magenta (#ff00ff) border and the label
"REPLAY" (magenta appears nowhere else); a wall manoeuvre by a grey border. A timeline at the
bottom shows the phases of the animated span and the current time.

Raster (--raster): the place cells that the trial's path passed within 0.75 grid spacings of (the
path before the reward onset), on y in the order of the path's last pass (the time of the closest
approach within the last stretch of the path that stayed within that distance; earliest at the
bottom), time since the reward onset on x, rate as colour, over the first reward period of the
trial from 0.5 s before its onset (or --from/--to), with the reward onset and the replay window
marked. A reverse replay is a diagonal from the top left (the cells near the goal fire first) to
the bottom right. A map beside it shows the path and the ordered cells.

Exit codes: 0 written; 2 bad input (an option, a missing run directory, manifest or activity file,
an experiment or trial that is not there), with a message naming it; 1 any other failure;
128 + signal when interrupted (nothing is written: outputs go to FILE.tmp.<ext>, then renamed).
"""
import argparse
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "python"))
# The drawing is revreplay.animation (pure Python: numpy, matplotlib); this file is its command line.
from revreplay import results  # noqa: E402  (pure Python: reading the run's trials)
from revreplay.animation import PROG, BadInput, Trial, animate, frame_png, load_experiment, raster, read_config  # noqa: E402


def trial_goal(run, k, n):
    """{"goal_x", "goal_y"}: where trial n of experiment k had its goal, from DIR/trials.csv (the
    task's own record of it: no task rule is re-derived here)."""
    path = os.path.join(run, "trials.csv")
    if not os.path.isfile(path):
        raise BadInput("%s is missing (is '%s' a finished revreplay run directory?)" % (path, run))
    try:
        x, y = results.trial_goal(run, k, n)
    except (LookupError, ValueError) as e:  # no goal columns, no such trial, an unreadable file
        raise BadInput(str(e).strip("'\""))
    return {"goal_x": x, "goal_y": y}


class ArgParser(argparse.ArgumentParser):
    def error(self, message):
        raise BadInput(message + " (see --help)")


# ---------------------------------------------------------------------------------------------


def parse_args(argv):
    p = ArgParser(prog=PROG, description="Animate a trial of `revreplay run --record-activity`, or draw its replay "
                  "raster.", epilog="Frames: N = floor((T1 - T0) * fps / speed + 1e-9) + 1; frame k shows trial time "
                  "T0 + k * speed / fps. Exit 2 on bad input.")
    p.add_argument("--run", required=True, metavar="DIR", help="the run directory (manifest.json, activity/)")
    p.add_argument("--experiment", type=str, default="0", metavar="K", help="experiment number (default 0)")
    p.add_argument("--trial", type=str, required=True, metavar="N", help="trial number (1 = the first)")
    g = p.add_argument_group("what to write (exactly one)")
    g.add_argument("--out", metavar="FILE", help="animation: FILE.mp4 (ffmpeg) or FILE.gif (Pillow)")
    g.add_argument("--raster", metavar="FILE.png", help="the replay raster of the trial's goal visit")
    g.add_argument("--frame-png", metavar="FILE.png", help="one frame at --at T as PNG")
    p.add_argument("--at", type=str, metavar="T", help="trial time of --frame-png (s)")
    p.add_argument("--fps", type=str, default="20", help="frames per video second (default 20; (0, 120])")
    p.add_argument("--speed", type=str, default="1.0",
                   help="simulated seconds per video second (default 1; (0, 10000])")
    p.add_argument("--from", dest="t_from", type=str, metavar="T0", help="start, trial time in s (default 0)")
    p.add_argument("--to", dest="t_to", type=str, metavar="T1", help="end, trial time in s (default the trial's end)")
    p.add_argument("--dpi", type=str, default="100", help="pixels per inch (default 100: 800 x 600; [20, 600])")
    a = p.parse_args(argv)

    def number(opt, text, lo, hi, lo_open=False, integer=False):
        if text is None:
            return None
        try:
            v = int(text) if integer else float(text)
        except ValueError:
            raise BadInput("%s '%s' is not a%s number" % (opt, text, " whole" if integer else ""))
        if not math.isfinite(v) or v < lo or (lo_open and v == lo) or v > hi:
            raise BadInput("%s %s is out of range %s%g, %g]" % (opt, text, "(" if lo_open else "[", lo, hi))
        return v

    a.experiment = number("--experiment", a.experiment, 0, 99999, integer=True)
    a.trial = number("--trial", a.trial, 1, 10 ** 9, integer=True)
    a.fps = number("--fps", a.fps, 0, 120, lo_open=True)
    a.speed = number("--speed", a.speed, 0, 10000, lo_open=True)
    a.t_from = number("--from", a.t_from, 0, 1e9)
    a.t_to = number("--to", a.t_to, 0, 1e9)
    a.at = number("--at", a.at, 0, 1e9)
    a.dpi = number("--dpi", a.dpi, 20, 600, integer=True)
    modes = [o for o, v in (("--out", a.out), ("--raster", a.raster), ("--frame-png", a.frame_png)) if v]
    if len(modes) != 1:
        raise BadInput("give exactly one of --out, --raster, --frame-png" + (" (got %s)" % ", ".join(modes) if modes else ""))
    if a.t_from is not None and a.t_to is not None and a.t_to <= a.t_from:
        raise BadInput("--to %g must be after --from %g" % (a.t_to, a.t_from))
    if a.at is not None and not a.frame_png:
        raise BadInput("--at is for --frame-png")
    for opt, v in (("--raster", a.raster), ("--frame-png", a.frame_png)):
        if v and os.path.splitext(v)[1].lower() != ".png":
            raise BadInput("%s '%s': the suffix must be .png" % (opt, v))
    if a.out and os.path.splitext(a.out)[1].lower() not in (".mp4", ".gif"):
        raise BadInput("--out '%s': the suffix must be .mp4 or .gif" % a.out)
    for opt, v in (("--out", a.out), ("--raster", a.raster), ("--frame-png", a.frame_png)):
        if v and not os.path.isdir(os.path.dirname(os.path.abspath(v))):
            raise BadInput("%s '%s': directory '%s' does not exist" % (opt, v, os.path.dirname(os.path.abspath(v))))
    return a


INTERRUPTED = []


def on_signal(signum, _frame):
    # A signal may come twice (Ctrl-C reaches the process group, and revreplay animate passes it
    # on): the first stops the work, a later one must not break the clean-up of the .tmp file.
    first = not INTERRUPTED
    INTERRUPTED.append(signum)
    if first:
        raise KeyboardInterrupt


def main(argv):
    import signal

    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        if signal.getsignal(sig) is not signal.SIG_IGN:
            signal.signal(sig, on_signal)
    try:
        args = parse_args(argv)
        import matplotlib

        matplotlib.use("Agg")
        cfg = read_config(args.run) if os.path.isdir(args.run) else None
        d = load_experiment(args.run, args.experiment)
        if cfg is None:
            cfg = read_config(args.run)
        tr = Trial(d, args.experiment, args.trial)
        cfg = dict(cfg, **trial_goal(args.run, args.experiment, args.trial))
        if args.out:
            animate(tr, cfg, args)
        elif args.raster:
            raster(tr, cfg, args)
        else:
            frame_png(tr, cfg, args)
        return 0
    except BadInput as e:
        print("%s: error: %s" % (PROG, e), file=sys.stderr)
        return 2
    except Exception as e:  # noqa: BLE001 -- anything else is a failure, not bad input
        if not INTERRUPTED:  # (ffmpeg, in our process group, may fail first on Ctrl-C)
            print("%s: failure: %s: %s" % (PROG, type(e).__name__, e), file=sys.stderr)
            return 1
    except KeyboardInterrupt:
        pass
    sig = INTERRUPTED[0] if INTERRUPTED else 2
    print("%s: interrupted (signal %d); nothing was written" % (PROG, sig), file=sys.stderr)
    return 128 + sig


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
