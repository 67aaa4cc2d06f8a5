"""Pictures of one trial: the frames, animations and replay rasters of `revreplay animate`
(experiments/animate.py is its command line and describes them) and of revreplay.animate, and
MazeEnv's render().

The input is one experiment's activity: a `revreplay run --record-activity` directory read by
load_experiment (HDF5 or CSV), or the dict of revreplay.run(..., record_activity=True)'s
df.attrs["activity"][k]; Trial cuts one trial out of it.
"""
import json
import math
import os
import re
import sys

import numpy as np

PROG = "animate.py"
REPLAY_COLOUR = "#ff00ff"   # the replay mark: border and label, nowhere else
REWARD_COLOUR = "#0a6cff"
WALL_COLOUR = "#7f7f7f"
PATH_COLOUR = "#1d3f8f"
ACTION_COLOUR = "#0b8a3c"
CENTRE_COLOUR = "#5b2a86"
GOAL_COLOUR = "#2ca02c"
RATE_COLOURS = ["#ffffff", "#ffe08a", "#ff9a3c", "#e0301e", "#7a0a0a"]
GIF_MAX_FRAMES = 1200
MP4_MAX_FRAMES = 200000
EPS = 1e-9
ACTION_MAX = 2.0  # the drawn action vector is 0.3 m x min(magnitude, 2)


class BadInput(ValueError):
    """Bad input: reported with exit code 2 (by revreplay.animate: a ValueError)."""


# ---------------------------------------------------------------------------------------------
# Input


def say(args, message, stream=None):
    """A line of the command line's output (not when args.quiet)."""
    if not getattr(args, "quiet", False):
        print("%s: %s" % (PROG, message), file=stream or sys.stdout)


def read_config(run):
    path = os.path.join(run, "manifest.json")
    if not os.path.isfile(path):
        raise BadInput("%s is missing (is '%s' a revreplay run directory?)" % (path, run))
    try:
        with open(path) as f:
            m = json.load(f)
    except (OSError, ValueError) as e:
        raise BadInput("%s: not readable as JSON (%s)" % (path, e))
    cfg = m.get("config") if isinstance(m, dict) else None
    if not isinstance(cfg, dict):
        raise BadInput("%s: no \"config\" object" % path)

    def num(key, required=True):
        v = cfg.get(key)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            if required:
                raise BadInput("%s: config \"%s\" is missing or not a number" % (path, key))
            return None
        return float(v)

    return {
        "radius": num("arena.radius"),
        "goal_half": num("goal.half_width"),
        "timeout": num("trial.timeout"),
        "rate_max": num("place.rate_max", required=False),
        "spacing": num("place.grid_spacing", required=False),
    }


def csv_numeric(path, frame, columns):
    out = {}
    for c in columns:
        try:
            a = frame[c].to_numpy(dtype=float)
        except (ValueError, TypeError):
            raise BadInput("%s: column '%s' holds a value that is not a number" % (path, c))
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise BadInput("%s:%d: column '%s' is not a finite number" % (path, bad[0] + 2, c))
        out[c] = a
    return out


def load_csv(adir, k):
    import pandas as pd

    path = os.path.join(adir, "exp_%05d.csv" % k)
    epath = os.path.join(adir, "exp_%05d_events.csv" % k)
    cpath = os.path.join(adir, "cells.csv")
    for p in (epath, cpath):
        if not os.path.isfile(p):
            raise BadInput("%s is missing (written with %s by run --record-activity)" % (p, os.path.basename(path)))
    try:
        cells = pd.read_csv(cpath)
        act = pd.read_csv(path)
        ev = pd.read_csv(epath, dtype={"event": str})
    except (OSError, ValueError) as e:
        raise BadInput("cannot read the activity of experiment %d in %s: %s" % (k, adir, e))
    for p, frame, cols in ((cpath, cells, ("cell", "x", "y")), (epath, ev, ("trial", "t", "event")),
                           (path, act, ("trial", "t", "x", "y", "theta", "reward", "action_angle", "action_magnitude"))):
        for c in cols:
            if c not in frame.columns:
                raise BadInput("%s: no column '%s' (header: %s)" % (p, c, ",".join(map(str, frame.columns))[:200]))
    cn = csv_numeric(cpath, cells, ("cell", "x", "y"))
    order = np.argsort(cn["cell"])
    if not np.array_equal(cn["cell"][order], np.arange(len(order))):
        raise BadInput("%s: the cells are not numbered 0..%d" % (cpath, len(order) - 1))
    centres = np.stack([cn["x"][order], cn["y"][order]], 1)
    rcols = ["r%d" % j for j in range(len(centres))]
    missing = [c for c in rcols if c not in act.columns]
    if missing:
        raise BadInput("%s: no column '%s' (%s has %d cells)" % (path, missing[0], cpath, len(centres)))
    base = csv_numeric(path, act, ("trial", "t", "x", "y", "theta", "reward", "action_angle", "action_magnitude"))
    rates = act[rcols].to_numpy(dtype=float)
    if not np.all(np.isfinite(rates)):
        row, col = np.argwhere(~np.isfinite(rates))[0]
        raise BadInput("%s:%d: column '%s' is not a finite number" % (path, row + 2, rcols[col]))
    en = csv_numeric(epath, ev, ("trial", "t"))
    events = list(zip(en["trial"].astype(int), en["t"], ev["event"].astype(str)))
    return {
        "path": path,
        "trial": base["trial"].astype(int),
        "t": base["t"],
        "pose": np.stack([base["x"], base["y"], base["theta"]], 1),
        "reward": np.rint(base["reward"]).astype(int),
        "action": np.stack([base["action_angle"], base["action_magnitude"]], 1),
        "rates": rates,
        "cells": centres,
        "events": events,
    }


def load_h5(path, k):
    import h5py

    try:
        with h5py.File(path, "r") as h:
            def get(name, shape_tail=None):
                if name not in h:
                    raise BadInput("%s: no dataset '%s'" % (path, name))
                a = h[name][()]
                if shape_tail is not None and (a.ndim != 1 + len(shape_tail) or tuple(a.shape[1:]) != shape_tail):
                    raise BadInput("%s: dataset '%s' has shape %s" % (path, name, a.shape))
                return a
            cells = np.asarray(get("/cells", (2,)), dtype=float)
            d = {
                "path": path,
                "trial": np.asarray(get("/trial", ()), dtype=int),
                "t": np.asarray(get("/t", ()), dtype=float),
                "pose": np.asarray(get("/pose", (3,)), dtype=float),
                "reward": np.asarray(get("/reward", ()), dtype=int),
                "action": np.asarray(get("/action", (2,)), dtype=float),
                "rates": np.asarray(get("/rates", (len(cells),)), dtype=float),
                "cells": cells,
            }
            names = [n.decode() if isinstance(n, bytes) else str(n) for n in get("/events/name")]
            et = np.asarray(get("/events/trial"), dtype=int)
            etime = np.asarray(get("/events/t"), dtype=float)
    except OSError as e:
        raise BadInput("%s: not a readable HDF5 file (%s)" % (path, e))
    n = len(d["t"])
    for key in ("trial", "pose", "reward", "action", "rates"):
        if len(d[key]) != n:
            raise BadInput("%s: /%s has %d rows, /t has %d" % (path, key, len(d[key]), n))
    if not (len(et) == len(etime) == len(names)):
        raise BadInput("%s: /events/trial, /events/t and /events/name differ in length" % path)
    for key in ("t", "pose", "action", "rates", "cells"):
        if not np.all(np.isfinite(d[key])):
            raise BadInput("%s: /%s holds a value that is not a finite number" % (path, key))
    d["events"] = list(zip(et, etime, names))
    return d


def load_experiment(run, k):
    if not os.path.isdir(run):
        raise BadInput("--run: run directory '%s' does not exist" % run)
    adir = os.path.join(run, "activity")
    if not os.path.isdir(adir):
        raise BadInput("no activity in '%s' (%s is missing: run `revreplay run ... --record-activity`)" % (run, adir))
    h5 = os.path.join(adir, "exp_%05d.h5" % k)
    cs = os.path.join(adir, "exp_%05d.csv" % k)
    if os.path.isfile(h5):
        return load_h5(h5, k)
    if os.path.isfile(cs):
        return load_csv(adir, k)
    present = sorted({int(m.group(1)) for m in (re.match(r"exp_(\d{5})\.(csv|h5)$", f) for f in os.listdir(adir)) if m})
    raise BadInput("--experiment %d: no activity for experiment %d in %s (no %s or %s; experiments there: %s)"
                   % (k, k, adir, os.path.basename(cs), os.path.basename(h5), ranges(present) or "none"))


def ranges(values):
    """[1,2,3,5] -> '1-3, 5'."""
    out = []
    for v in values:
        if out and v == out[-1][1] + 1:
            out[-1][1] = v
        else:
            out.append([v, v])
    return ", ".join(str(a) if a == b else "%d-%d" % (a, b) for a, b in out)


def runs_of(mask):
    """[(i0, i1)] index ranges [i0, i1] where mask is true."""
    out = []
    i, n = 0, len(mask)
    while i < n:
        if mask[i]:
            j = i
            while j + 1 < n and mask[j + 1]:
                j += 1
            out.append((i, j))
            i = j + 1
        else:
            i += 1
    return out


class Trial:
    """One trial's rows and phases. Times in experiment seconds; .t0 is trial time 0."""

    def __init__(self, d, k, n):
        sel = np.flatnonzero(d["trial"] == n)
        if sel.size == 0:
            raise BadInput("--trial %d: trial %d is not in %s (experiment %d has trials %s)"
                           % (n, n, d["path"], k, ranges(sorted(set(d["trial"].tolist()))) or "none"))
        sel = sel[np.argsort(d["t"][sel], kind="stable")]
        self.k, self.n = k, n
        self.t = d["t"][sel]
        self.pose = d["pose"][sel]
        self.reward = d["reward"][sel]
        self.action = d["action"][sel]
        self.rates = d["rates"][sel]
        self.cells = d["cells"]
        self.dt = float(np.median(np.diff(self.t))) if len(self.t) > 1 else 0.01
        # Trial time 0 is the trial's start: one row interval before its first row (a row is the
        # state at the end of its interval), unless that reaches back past the previous trial's
        # last row or the experiment's start; then the first row itself.
        earlier = d["t"][d["t"] < self.t[0]]
        floor = float(earlier.max()) if earlier.size else 0.0
        self.t0 = self.t[0] - self.dt if self.t[0] - self.dt >= floor - EPS else self.t[0]
        self.end = self.t[-1] - self.t0  # trial time of the last row
        ev = sorted(((t, name) for tr, t, name in d["events"] if tr == n), key=lambda e: e[0])
        self.events = ev
        # Spans [start, end) in experiment time, from the reward column (one row lasts dt).
        self.reward_spans = [(self.t[a], self.t[b] + self.dt) for a, b in runs_of(self.reward == 1)]
        self.wall_spans = [(self.t[a], self.t[b] + self.dt) for a, b in runs_of(self.reward == -1)]
        # Replay windows: [replay_injection_start, the next reset), or the end of its reward span.
        self.replay_spans = []
        for i, (t, name) in enumerate(ev):
            if name != "replay_injection_start":
                continue
            end = next((u for u, m in ev[i + 1:] if m == "reset"), None)
            if end is None:
                end = next((b for a, b in self.reward_spans if a - EPS <= t < b), self.t[-1] + self.dt)
            self.replay_spans.append((t, end))
        self.timed_out = any(name == "timeout" for _, name in ev)

    def row_at(self, tau):
        """Index of the last row at or before trial time tau."""
        i = int(np.searchsorted(self.t, self.t0 + tau + EPS, side="right")) - 1
        return max(0, min(i, len(self.t) - 1))

    def phase_at(self, tau):
        te = self.t0 + tau
        inside = lambda spans: any(a - EPS <= te < b - EPS for a, b in spans)  # noqa: E731
        if inside(self.replay_spans):
            return "replay"
        if inside(self.reward_spans):
            return "reward"
        if inside(self.wall_spans):
            return "wall"
        return "explore"


def grid_spacing(cells, cfg):
    """The spacing of the place-field grid the run used, read off its field centres (written by
    the simulator, which scales place.grid_spacing with arena.radius and place.grid_n by one rule,
    docs/model.md §N1), so a drawing follows any grid; place.grid_spacing only without centres."""
    xs = np.unique(np.round(np.asarray(cells, dtype=float)[:, 0], 9)) if len(cells) else np.array([])
    if xs.size > 1:
        return float(np.round(np.diff(xs).min(), 12))
    return cfg["spacing"] or 0.2


# ---------------------------------------------------------------------------------------------
# Drawing


def rate_cmap():
    from matplotlib.colors import LinearSegmentedColormap

    return LinearSegmentedColormap.from_list("revreplay_rate", RATE_COLOURS)


def rate_norm(tr, cfg):
    from matplotlib.colors import Normalize

    top = cfg["rate_max"] or max(1.0, float(tr.rates.max()))
    return Normalize(0.0, top)


class FrameArtist:
    """A figure whose artists are updated to a trial time (one figure for every frame)."""

    def __init__(self, tr, cfg, window, dpi):
        import matplotlib.pyplot as plt
        from matplotlib.collections import PatchCollection
        from matplotlib.lines import Line2D
        from matplotlib.patches import Circle, Polygon, Rectangle

        self.tr, self.cfg, self.window = tr, cfg, window
        self.fig = fig = plt.figure(figsize=(8, 6), dpi=dpi)  # 8 x 6 in: even pixel sizes at any dpi
        fig.patch.set_facecolor("white")
        R = cfg["radius"]
        ax = self.ax = fig.add_axes([0.03, 0.15, 0.60, 0.80])
        ax.set_aspect("equal")
        ax.set_xlim(-1.06 * R, 1.06 * R)
        ax.set_ylim(-1.06 * R, 1.06 * R)
        ax.set_axis_off()
        arena = Circle((0, 0), R, facecolor="none", edgecolor="black", lw=1.5, zorder=5)
        ax.add_patch(arena)
        clip = Circle((0, 0), R, transform=ax.transData)
        s = grid_spacing(tr.cells, cfg) * 0.92
        tiles = [Rectangle((x - s / 2, y - s / 2), s, s) for x, y in tr.cells]
        self.norm = rate_norm(tr, cfg)
        self.tiles = PatchCollection(tiles, cmap=rate_cmap(), norm=self.norm, edgecolor="#d9d9d9", lw=0.4, zorder=1)
        self.tiles.set_array(np.zeros(len(tiles)))
        self.tiles.set_clip_path(clip)
        ax.add_collection(self.tiles)
        h = cfg["goal_half"]
        ax.add_patch(Rectangle((cfg["goal_x"] - h, cfg["goal_y"] - h), 2 * h, 2 * h, facecolor="none",
                               edgecolor=GOAL_COLOUR, lw=1.8, ls="--", zorder=6))
        ax.text(cfg["goal_x"] + h + 0.02, cfg["goal_y"] + h, "goal", color=GOAL_COLOUR, fontsize=9, va="top", zorder=6)
        (self.path,) = ax.plot([], [], color=PATH_COLOUR, lw=1.2, alpha=0.85, zorder=7)
        (self.sweep,) = ax.plot([], [], color=CENTRE_COLOUR, lw=2.0, ls=":", zorder=8)
        (self.centre,) = ax.plot([], [], "o", ms=10, mfc="none", mec=CENTRE_COLOUR, mew=2.0, zorder=12)
        self.robot = Polygon(np.zeros((3, 2)), closed=True, facecolor="#222222", edgecolor="white", lw=0.8, zorder=10)
        ax.add_patch(self.robot)
        self.arrow = ax.quiver([0], [0], [0], [0], angles="xy", scale_units="xy", scale=1, color=ACTION_COLOUR,
                               width=0.008, zorder=11)
        # colour bar
        cax = fig.add_axes([0.655, 0.55, 0.018, 0.38])
        cb = fig.colorbar(self.tiles, cax=cax)
        cb.set_label("place-cell rate (Hz)", fontsize=8)
        cb.ax.tick_params(labelsize=7)
        # text panel
        x0 = 0.73
        fig.text(x0, 0.93, "experiment %d · trial %d" % (tr.k, tr.n), fontsize=11, weight="bold")
        self.clock = fig.text(x0, 0.86, "", fontsize=10, family="monospace", va="top")
        self.label = fig.text(x0, 0.67, "", fontsize=22, weight="bold", va="top")
        self.sub = fig.text(x0, 0.605, "", fontsize=9, va="top")
        self.counter = fig.text(x0, 0.545, "", fontsize=8, color="#555555", va="top")
        handles = [
            Line2D([], [], color=PATH_COLOUR, lw=1.2, label="path (this trial)"),
            Line2D([], [], marker="^", color="#222222", ls="none", label="robot"),
            Line2D([], [], color=ACTION_COLOUR, lw=2.5, label="action vector"),
            Line2D([], [], marker="o", mfc="none", mec=CENTRE_COLOUR, mew=2, ls="none", label="activity centre"),
            Line2D([], [], color=CENTRE_COLOUR, lw=2, ls=":", label="its track in replay"),
            Line2D([], [], color=GOAL_COLOUR, lw=1.8, ls="--", label="goal"),
        ]
        fig.legend(handles=handles, loc="lower left", bbox_to_anchor=(0.70, 0.17), fontsize=8, frameon=False)
        # timeline of the animated span
        ta = self.tl = fig.add_axes([0.07, 0.065, 0.88, 0.045])
        a, b = window
        if b <= a:
            a, b = a - 0.5, b + 0.5
        ta.set_xlim(a, b)
        ta.set_ylim(0, 1)
        ta.set_yticks([])
        ta.tick_params(labelsize=8)
        ta.set_xlabel("trial time (s)", fontsize=8, labelpad=1)
        for spans, colour in ((tr.wall_spans, "#d0d0d0"), (tr.reward_spans, "#cfe0ff"), (tr.replay_spans, "#f7c8f7")):
            for u, v in spans:
                ta.axvspan(u - tr.t0, v - tr.t0, color=colour, lw=0)
        fig.text(0.07, 0.115, "timeline: grey wall manoeuvre, blue reward period, pink replay window",
                 fontsize=7, color="#555555")
        self.cursor = ta.axvline(a, color="black", lw=1.5)
        # phase border: four strips at the figure's edges
        self.border = []
        for rect in ((0, 0, 0.012, 1), (0.988, 0, 0.012, 1), (0, 0, 1, 0.016), (0, 0.984, 1, 0.016)):
            p = Rectangle(rect[:2], rect[2], rect[3], transform=fig.transFigure, lw=0, visible=False, zorder=100)
            fig.patches.append(p)
            self.border.append(p)
        self.sweep_from = None

    def update(self, tau, frame=None, frames=None):
        tr = self.tr
        i = tr.row_at(tau)
        x, y, th = tr.pose[i]
        self.path.set_data(tr.pose[: i + 1, 0], tr.pose[: i + 1, 1])
        r = tr.rates[i]
        self.tiles.set_array(r)
        # robot: a triangle along the heading
        L, W = 0.075, 0.045
        c, s = math.cos(th), math.sin(th)
        self.robot.set_xy(np.array([[x + L * c, y + L * s],
                                    [x - 0.6 * L * c - W * s, y - 0.6 * L * s + W * c],
                                    [x - 0.6 * L * c + W * s, y - 0.6 * L * s - W * c]]))
        ang, mag = tr.action[i]
        ln = 0.3 * min(mag, ACTION_MAX)
        self.arrow.set_offsets([[x, y]])
        self.arrow.set_UVC([ln * math.cos(ang)], [ln * math.sin(ang)])
        tot = float(r.sum())
        if tot > 5.0:
            cx, cy = (r[:, None] * tr.cells).sum(0) / tot
            self.centre.set_data([cx], [cy])
        else:
            self.centre.set_data([], [])
        phase = tr.phase_at(tau)
        te = tr.t0 + tau
        if phase == "replay":
            a = max(u for u, v in tr.replay_spans if u - EPS <= te)
            j0 = int(np.searchsorted(tr.t, a - EPS))
            seg = tr.rates[j0: i + 1]
            tots = seg.sum(1)
            ok = tots > 5.0
            if ok.any():
                cen = (seg[ok] @ tr.cells) / tots[ok][:, None]
                self.sweep.set_data(cen[:, 0], cen[:, 1])
            else:
                self.sweep.set_data([], [])
        else:
            self.sweep.set_data([], [])
        self.clock.set_text("trial time %8.2f s\nexperiment %8.2f s\ntimeout    %8.0f s\naction |v| %8.2f"
                            % (tau, te, self.cfg["timeout"], mag))
        label, sub, colour = {
            "replay": ("REPLAY", "at the goal: reverse replay\n(reward period)", REPLAY_COLOUR),
            "reward": ("REWARD", "at the goal: reward period", REWARD_COLOUR),
            "wall": ("WALL", "wall manoeuvre", WALL_COLOUR),
            "explore": ("exploring", "", "#333333"),
        }[phase]
        self.label.set_text(label)
        self.label.set_color(colour)
        self.sub.set_text(sub)
        for p in self.border:
            p.set_visible(phase != "explore")
            p.set_facecolor(colour)
        self.counter.set_text("" if frame is None else "frame %d / %d" % (frame + 1, frames))
        self.cursor.set_xdata([tau, tau])


def frame_count(t_from, t_to, fps, speed):
    return int(math.floor((t_to - t_from) * fps / speed + EPS)) + 1


def quantizing_pillow_writer(fps):
    """matplotlib's Pillow GIF writer, keeping each frame as a 256-colour image (1 byte a pixel)."""
    from matplotlib.animation import PillowWriter
    from PIL import Image

    class Writer(PillowWriter):
        def grab_frame(self, **savefig_kwargs):
            super().grab_frame(**savefig_kwargs)
            self._frames[-1] = self._frames[-1].convert("RGB").quantize(256, method=Image.Quantize.FASTOCTREE)

    return Writer(fps=fps)


def animate(tr, cfg, args):
    import matplotlib.pyplot as plt
    from matplotlib import animation

    out = args.out
    ext = os.path.splitext(out)[1].lower()
    if ext not in (".mp4", ".gif"):
        raise BadInput("--out '%s': the suffix must be .mp4 or .gif" % out)
    t_from = args.t_from if args.t_from is not None else 0.0
    t_to = args.t_to if args.t_to is not None else tr.end
    if t_from > tr.end + EPS:
        raise BadInput("--from %g: trial %d lasts %.3f s (trial time 0 to %.3f)" % (t_from, tr.n, tr.end, tr.end))
    if t_to > tr.end + EPS:
        say(args, "note: --to %g is past the trial's last row (%.3f s); using %.3f" % (t_to, tr.end, tr.end), sys.stderr)
        t_to = tr.end
    if t_to < t_from:
        raise BadInput("--to %g is before --from %g" % (t_to, t_from))
    n = frame_count(t_from, t_to, args.fps, args.speed)
    cap = GIF_MAX_FRAMES if ext == ".gif" else MP4_MAX_FRAMES
    if n > cap:
        raise BadInput("%d frames is more than a %s may have here (%d): shorten the span with --from/--to, raise --speed "
                       "or lower --fps%s" % (n, ext[1:].upper(), cap, " (or write .mp4)" if ext == ".gif" else ""))
    out_dir = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(out_dir):
        raise BadInput("--out '%s': directory '%s' does not exist" % (out, out_dir))
    if ext == ".mp4":
        if not animation.writers.is_available("ffmpeg"):
            raise RuntimeError("ffmpeg is not installed (needed for .mp4; write a .gif instead)")
        writer = animation.FFMpegWriter(fps=args.fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p", "-crf", "20"])
    else:
        writer = quantizing_pillow_writer(args.fps)
    fa = FrameArtist(tr, cfg, (t_from, t_to), args.dpi)
    tmp = out + ".tmp" + ext  # the writer picks the format by the suffix; renamed when complete
    try:
        with writer.saving(fa.fig, tmp, args.dpi):
            for k in range(n):
                fa.update(t_from + k * args.speed / args.fps, k, n)
                writer.grab_frame()
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
        plt.close(fa.fig)
    say(args, "wrote %s: %d frames at %g fps, trial time %.3f-%.3f s (experiment time %.3f-%.3f s), speed %g"
        % (out, n, args.fps, t_from, t_to, tr.t0 + t_from, tr.t0 + t_to, args.speed))


def save_png(fig, path, dpi):
    """PNG written as path.tmp.png and renamed when complete."""
    import matplotlib.pyplot as plt

    tmp = path + ".tmp.png"
    try:
        fig.savefig(tmp, dpi=dpi)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
        plt.close(fig)


def frame_png(tr, cfg, args):
    if args.at is None:
        raise BadInput("--frame-png needs --at T (trial seconds)")
    if args.at > tr.end + EPS:
        raise BadInput("--at %g: trial %d lasts %.3f s" % (args.at, tr.n, tr.end))
    fa = FrameArtist(tr, cfg, (0.0, tr.end), args.dpi)
    fa.update(args.at)
    save_png(fa.fig, args.frame_png, args.dpi)
    say(args, "wrote %s (trial time %.3f s, %s)" % (args.frame_png, args.at, tr.phase_at(args.at)))


def path_order(tr, cfg, before):
    """Cells near the path before experiment time `before`, ordered by the path's last pass."""
    m = tr.t < before
    if not m.any():
        return np.array([], dtype=int), np.array([])
    p = tr.pose[m, :2]
    tt = tr.t[m]
    thr = 0.75 * grid_spacing(tr.cells, cfg)
    cells, times = [], []
    for j, c in enumerate(tr.cells):
        d = np.hypot(p[:, 0] - c[0], p[:, 1] - c[1])
        near = np.flatnonzero(d <= thr)
        if near.size == 0:
            continue
        b = near[-1]
        a = b
        while a - 1 >= 0 and d[a - 1] <= thr:
            a -= 1
        best = a + int(np.argmin(d[a: b + 1]))
        cells.append(j)
        times.append(tt[best])
    cells, times = np.array(cells, dtype=int), np.array(times)
    o = np.argsort(times, kind="stable")
    return cells[o], times[o]


def raster(tr, cfg, args):
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Rectangle

    if not tr.reward_spans:
        raise BadInput("--raster: trial %d of experiment %d has no goal visit (no reward period%s)"
                       % (tr.n, tr.k, "; it timed out" if tr.timed_out else ""))
    on, off = tr.reward_spans[0]
    ev_on = next((t for t, name in tr.events if name == "reward_on" and on - 1.0 <= t <= off), None)
    if ev_on is not None:
        on = ev_on
    a = tr.t0 + args.t_from if args.t_from is not None else on - 0.5
    b = tr.t0 + args.t_to if args.t_to is not None else off
    if b <= a:
        raise BadInput("--to must be after --from (raster span %.3f-%.3f s of trial time)" % (a - tr.t0, b - tr.t0))
    cells, _ = path_order(tr, cfg, on)
    if cells.size == 0:
        raise BadInput("--raster: the path of trial %d never came near a place cell before the reward" % tr.n)
    w = (tr.t >= a - EPS) & (tr.t <= b + EPS)
    if w.sum() < 2:
        raise BadInput("--raster: fewer than two activity rows in %.3f-%.3f s of trial time" % (a - tr.t0, b - tr.t0))
    img = tr.rates[w][:, cells].T
    tw = tr.t[w] - on
    half = tr.dt / 2
    cmap, norm = rate_cmap(), rate_norm(tr, cfg)
    replays = [(u, v) for u, v in tr.replay_spans if u < b and v > a]
    # The zoom: from just before the first injection to when the ordered cells fall silent again.
    zoom = None
    if replays:
        u, v = replays[0]
        after = (tw + on >= u - EPS) & (tw + on < min(v, b))
        loud = np.flatnonzero(after & (img.max(0) > 5.0))
        z1 = (tw[loud[-1]] + on + 0.05) if loud.size else u + 0.5
        zoom = (u - 0.05 - on, min(z1, v, b) - on)
    fig = plt.figure(figsize=(12, 5), dpi=args.dpi)
    axes = [fig.add_axes([0.075, 0.12, 0.34 if zoom else 0.55, 0.76])]
    if zoom:
        axes.append(fig.add_axes([0.445, 0.12, 0.20, 0.76], sharey=axes[0]))
    for n_ax, ax in enumerate(axes):
        im = ax.imshow(img, aspect="auto", origin="lower", cmap=cmap, norm=norm, interpolation="nearest",
                       extent=(tw[0] - half, tw[-1] + half, -0.5, len(cells) - 0.5))
        for u, v in replays:
            ax.axvline(u - on, color=REPLAY_COLOUR, lw=1.6)
            ax.axvline(min(v, b) - on, color=REPLAY_COLOUR, lw=1.6)
            ax.axvspan(u - on, min(v, b) - on, ymin=0.985, ymax=1.0, color=REPLAY_COLOUR, lw=0)
        for t, nm in tr.events:
            if nm == "replay_injection_end" and a <= t <= b:
                ax.axvline(t - on, color=REPLAY_COLOUR, lw=0.8, ls=":")
        ax.axvline(0, color=REWARD_COLOUR, lw=1.2, ls="--")
        ax.set_xlabel("time since reward onset (s)")
        if n_ax == 0:
            ax.set_xlim(tw[0] - half, tw[-1] + half)
            ax.text(0, len(cells) - 0.5, "reward onset ", color=REWARD_COLOUR, ha="right", va="top", fontsize=8,
                    rotation=90)
            if replays:
                ax.text(replays[0][0] - on, len(cells) - 0.5, " replay window", color=REPLAY_COLOUR, va="bottom",
                        fontsize=9)
            ax.set_title("the reward period", fontsize=10, pad=14)
        else:
            ax.set_xlim(*zoom)
            ax.tick_params(labelleft=False)
            ax.set_title("the replay, zoomed", fontsize=10, pad=14)
    fig.suptitle("experiment %d, trial %d: the goal visit (reward onset at %.2f s of experiment time, %.2f s of "
                 "trial time)" % (tr.k, tr.n, on, on - tr.t0), fontsize=11, x=0.075, ha="left", y=0.985)
    ax0 = axes[0]
    ax0.set_ylabel("place cells by the path's last pass\n(earliest at the bottom, the goal at the top)")
    step = max(1, len(cells) // 25)
    ax0.set_yticks(range(0, len(cells), step))
    ax0.set_yticklabels([str(c) for c in cells[::step]], fontsize=7)
    ax0.tick_params(axis="y", pad=9)
    cols = plt.get_cmap("viridis")(np.linspace(0, 1, len(cells)))
    for r_, col in enumerate(cols):  # order colour strip, the colours of the map
        ax0.add_patch(Rectangle((-0.018, r_ - 0.5), 0.014, 1, transform=ax0.get_yaxis_transform(), color=col,
                                clip_on=False))
    cb = fig.colorbar(im, cax=fig.add_axes([0.66, 0.12, 0.01, 0.76]))
    cb.set_label("rate (Hz)")
    # map of the path and the ordered cells
    mx = fig.add_axes([0.715, 0.12, 0.27, 0.76])
    R = cfg["radius"]
    mx.set_aspect("equal")
    mx.set_xlim(-1.05 * R, 1.05 * R)
    mx.set_ylim(-1.05 * R, 1.05 * R)
    mx.set_axis_off()
    mx.add_patch(Circle((0, 0), R, facecolor="none", edgecolor="black", lw=1.2))
    h = cfg["goal_half"]
    mx.add_patch(Rectangle((cfg["goal_x"] - h, cfg["goal_y"] - h), 2 * h, 2 * h, facecolor="none", edgecolor=GOAL_COLOUR,
                           lw=1.5, ls="--"))
    pm = tr.t < on
    mx.plot(tr.pose[pm, 0], tr.pose[pm, 1], color=PATH_COLOUR, lw=0.8, alpha=0.7)
    mx.plot(tr.cells[:, 0], tr.cells[:, 1], ".", color="#cccccc", ms=3)
    mx.scatter(tr.cells[cells, 0], tr.cells[cells, 1], c=cols, s=30, zorder=3, edgecolor="black", lw=0.3)
    if pm.any():
        mx.plot(tr.pose[pm, 0][-1:], tr.pose[pm, 1][-1:], "^", color="#222222", ms=8, zorder=4)
    mx.set_title("the trial's path and the ordered cells\n(colour = order, as the strip beside the raster)", fontsize=9)
    save_png(fig, args.raster, args.dpi)
    say(args, "wrote %s (%d cells along the path, %.3f-%.3f s of trial time)"
        % (args.raster, len(cells), a - tr.t0, b - tr.t0))


# ---------------------------------------------------------------------------------------------
# From Python: an activity dict (revreplay.run(..., record_activity=True), MazeEnv)


def activity_config(config, goal):
    """The drawing's configuration from a run's resolved parameters and the trial's goal (x, y)."""
    get = lambda key: float(config[key]) if config.get(key) is not None else None  # noqa: E731
    return {"radius": get("arena.radius"), "goal_half": get("goal.half_width"), "timeout": get("trial.timeout"),
            "rate_max": get("place.rate_max"), "spacing": get("place.grid_spacing"),
            "goal_x": float(goal[0]), "goal_y": float(goal[1])}


def activity_rows(activity):
    """An activity dict in load_experiment's form (events as (trial, t, name))."""
    d = dict(activity)
    if "events" not in d:
        d["events"] = list(zip(np.asarray(d["event_trial"], dtype=int).tolist(), np.asarray(d["event_t"], dtype=float).tolist(),
                               list(d["event_name"])))
    d.setdefault("path", "the activity of experiment %s" % d.get("experiment", "?"))
    for key in ("trial", "reward"):
        d[key] = np.asarray(d[key], dtype=int)
    return d


def rgb_frame(activity, config, tau=None, dpi=100):
    """The frame of the activity's last trial at trial time tau (default: its last row), as an
    RGB array (height, width, 3) of uint8: 600 x 800 at dpi 100."""
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = activity_rows(activity)
    tr = Trial(d, d.get("experiment", 0), int(d["trial"][-1]))
    fa = FrameArtist(tr, activity_config(config, d["goal"]), (0.0, tr.end), dpi)
    try:
        fa.update(tr.end if tau is None else tau)
        fa.fig.canvas.draw()
        return np.asarray(fa.fig.canvas.buffer_rgba())[:, :, :3].copy()
    finally:
        plt.close(fa.fig)
