#!/usr/bin/python3
"""Figures and statistics from revreplay outputs (run with Debian's /usr/bin/python3).

usage:
  figures.py SWEEP_DIR [SWEEP_DIR ...]     figures + stats.json for each sweep directory
  figures.py --weights RUN_DIR             weight population vectors (run --record-weights)
  figures.py --fig4 DIR                    Fig. 4: one reward retrieval, replay vs non-replay

Each figure is written as PNG and SVG into <dir>/figures/. Learning curves: mean (line) and
s.d. (band) across experiments; Fig. 3 curves are 3-trial moving averages. Fig. 6: a Wilcoxon
signed-rank test per trial, pairing experiment k of the two conditions (paired sweeps share
initial weights and start poses), written to figures/wilcoxon.csv.
"""
import csv
import json
import warnings
import math
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy import stats  # noqa: E402

warnings.filterwarnings("ignore", message="Exact p-value calculation")
FLOOR = 4.7  # s, a straight path from a random start to the goal at 0.2 m/s (paper)


def read_trials(path):
    """-> {condition: array [experiment, trial] of time_to_goal}, {condition: row of settings}."""
    rows = list(csv.DictReader(open(path)))
    by = {}
    meta = {}
    for r in rows:
        c = r["condition"]
        by.setdefault(c, {}).setdefault(int(r["experiment"]), {})[int(r["trial"])] = float(r["time_to_goal_s"])
        meta[c] = r
    out = {}
    for c, exps in by.items():
        ks = sorted(exps)
        ntr = max(max(t) for t in exps.values())
        out[c] = np.array([[exps[k][n] for n in range(1, ntr + 1)] for k in ks])
    return out, meta


def save(fig, d, name):
    os.makedirs(d, exist_ok=True)
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(d, name + "." + ext), dpi=130, bbox_inches="tight")
    plt.close(fig)


def label(meta_row):
    parts = []
    if meta_row.get("replay.enabled") not in (None, ""):
        parts.append("replay" if meta_row["replay.enabled"] in ("true", "on", "1") else "non-replay")
    for k, short in (("learn.tau_e", "τe"), ("learn.eta", "η"), ("protocol.robot_time_per_iteration", "robot dt")):
        if meta_row.get(k):
            parts.append("%s=%s" % (short, meta_row[k]))
    name = meta_row["condition"].split("__", 1)[-1]
    if not parts:
        parts.append(name)
    return ", ".join(parts)


def moving(a, w):
    if w <= 1:
        return a
    k = np.ones(w) / w
    return np.convolve(a, k, mode="valid")


def curves(times, meta, conds, title, d, name, window=1):
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for c in conds:
        t = times[c]
        m, s = t.mean(0), t.std(0, ddof=1) if t.shape[0] > 1 else np.zeros(t.shape[1])
        m, s = moving(m, window), moving(s, window)
        x = np.arange(1, len(m) + 1) + (window - 1) / 2
        line, = ax.plot(x, m, lw=2, label=label(meta[c]))
        ax.fill_between(x, np.maximum(m - s, 0), m + s, color=line.get_color(), alpha=0.18)
    ax.axhline(FLOOR, color="grey", ls=":", lw=1, label="straight-path floor 4.7 s")
    ax.set_xlabel("trial")
    ax.set_ylabel("time to goal (s)")
    ax.set_title(title)
    ax.legend(fontsize=8)
    save(fig, d, name)


def last10(t):
    n = min(10, t.shape[1])
    per = t[:, -n:].mean(1)
    sd = t[:, -n:].std(0, ddof=1).mean() if t.shape[0] > 1 else 0.0
    return per, sd


def config_of(man, c):
    """The resolved parameters of condition c, from the sweep's manifest (never from constants)."""
    try:
        return man["conditions"][c]["config"]
    except KeyError:
        raise SystemExit("figures.py: the manifest has no config for condition %r (made by an older revreplay?)" % c)


def summarise(times, meta, man):
    out = {}
    for c, t in times.items():
        per, sd = last10(t)
        timeout = float(config_of(man, c)["trial.timeout"])
        stuck = int(((t[:, -min(10, t.shape[1]):] >= timeout - 1e-9).sum(1) >= 8).sum())
        out[c] = {"label": label(meta[c]), "preset": meta[c]["preset"], "experiments": int(t.shape[0]),
                  "trials": int(t.shape[1]), "last10_mean": float(per.mean()), "last10_median": float(np.median(per)),
                  "last10_sd": float(sd), "stuck": stuck, "trial1_mean": float(t[:, 0].mean()),
                  "mean_curve": [float(v) for v in t.mean(0)]}
    return out


def paired(times, meta, preset, a_key, b_key):
    a = [c for c in times if meta[c]["preset"] == preset and c.endswith(a_key)]
    b = [c for c in times if meta[c]["preset"] == preset and c.endswith(b_key)]
    return (a[0], b[0]) if a and b else (None, None)


def wilcoxon_per_trial(ta, tb):
    ps = []
    for n in range(ta.shape[1]):
        x, y = ta[:, n], tb[:, n]
        if np.allclose(x, y):
            ps.append(1.0)
            continue
        try:
            ps.append(float(stats.wilcoxon(x, y).pvalue))
        except ValueError:
            ps.append(1.0)
    return ps


def sweep_figures(d):
    man = json.load(open(os.path.join(d, "manifest.json")))
    name = man.get("name") or os.path.basename(d.rstrip("/"))
    times, meta = read_trials(os.path.join(d, "trials_all.csv"))
    fd = os.path.join(d, "figures")
    presets = sorted({meta[c]["preset"] for c in times})
    result = {"name": name, "sweep": d, "conditions": summarise(times, meta, man), "wall_seconds": man.get("run", {}).get("wall_seconds")}
    for preset in presets:
        conds = [c for c in times if meta[c]["preset"] == preset]
        if config_of(man, conds[0]).get("task.kind") == "reversal":
            result.setdefault("reversal", {})[preset] = reversal(times, meta, man, conds, preset, fd, name)
            continue
        if name == "fig5_grid":
            fig5(times, meta, conds, preset, fd)
            continue
        if name.startswith("fig3"):
            etas = sorted({meta[c]["learn.eta"] for c in conds}, key=float)
            fig, axs = plt.subplots(1, len(etas), figsize=(3.2 * len(etas), 3.4), sharey=True)
            for ax, eta in zip(np.atleast_1d(axs), etas):
                for c in [c for c in conds if meta[c]["learn.eta"] == eta]:
                    t = times[c]
                    m, s = moving(t.mean(0), 3), moving(t.std(0, ddof=1), 3)
                    x = np.arange(2, len(m) + 2)
                    line, = ax.plot(x, m, lw=2, label=label(meta[c]).split(",")[0])
                    ax.fill_between(x, np.maximum(m - s, 0), m + s, color=line.get_color(), alpha=0.18)
                ax.set_title("η = %s" % eta)
                ax.set_xlabel("trial")
            np.atleast_1d(axs)[0].set_ylabel("time to goal (s), 3-trial moving average")
            np.atleast_1d(axs)[0].legend(fontsize=8)
            tau = man["conditions"][conds[0]]["config"]["learn.tau_e"]
            fig.suptitle("%s, τe = %s s (%s preset)" % (name, tau, preset))
            save(fig, fd, "%s_%s" % (name, preset))
            continue
        curves(times, meta, conds, "%s (%s preset)" % (name, preset), fd, "%s_%s" % (name, preset))
        a, b = paired(times, meta, preset, "__replay", "__no_replay")
        if not a:
            a, b = paired(times, meta, preset, "replay.enabled=true", "replay.enabled=false")
        if a and b and times[a].shape == times[b].shape:
            ps = wilcoxon_per_trial(times[a], times[b])
            per_a, _ = last10(times[a])
            per_b, _ = last10(times[b])
            try:
                p_last = float(stats.wilcoxon(per_a, per_b).pvalue)
            except ValueError:
                p_last = 1.0
            result.setdefault("tests", {})[preset] = {
                "replay": a, "no_replay": b, "p_per_trial": ps, "significant_trials": [i + 1 for i, p in enumerate(ps) if p < 0.05],
                "p_last10": p_last, "ratio_last10": float(per_a.mean() / per_b.mean())}
            with open(os.path.join(fd, "wilcoxon_%s_%s.csv" % (name, preset)), "w") as f:
                f.write("trial,replay_mean_s,no_replay_mean_s,p\n")
                for i, p in enumerate(ps):
                    f.write("%d,%.4g,%.4g,%.4g\n" % (i + 1, times[a][:, i].mean(), times[b][:, i].mean(), p))
    json.dump(result, open(os.path.join(d, "stats.json"), "w"), indent=1)
    return result


def reversal_parts(c):
    """'reference__best_forward' -> ('best', 'forward'); old names: '..._replay' -> 'reverse',
    '..._no_replay' -> 'none'."""
    tail = c.split("__")[-1]
    for old, mech in (("_no_replay", "none"), ("_replay", "reverse")):
        if tail.endswith(old):
            return tail[: -len(old)], mech
    case, _, mech = tail.rpartition("_")
    return case, mech


def reversal(times, meta, man, conds, preset, fd, name):
    """Reversal learning: median and quartiles of time to goal per trial, one panel per learning
    case, one line per replay mechanism, the move marked; per-trial paired Wilcoxon tests (each
    mechanism against no replay) and the relearning summaries (trials just before and after the
    move, the last 10); the order-vs-content contrasts between the mechanisms after the move."""
    cfg = config_of(man, conds[0])
    move = int(cfg["goal.move_after_trial"])
    timeout = float(cfg["trial.timeout"])
    cases = sorted({reversal_parts(c)[0] for c in conds})
    fig, axs = plt.subplots(1, len(cases), figsize=(6.0 * len(cases), 4.2), sharey=True, squeeze=False)
    for ax, case in zip(axs[0], cases):
        for c in [c for c in conds if reversal_parts(c)[0] == case]:
            t = times[c]
            q1, med, q3 = np.percentile(t, [25, 50, 75], axis=0)
            x = np.arange(1, t.shape[1] + 1)
            line, = ax.plot(x, med, lw=2, label=reversal_parts(c)[1])
            ax.fill_between(x, q1, q3, color=line.get_color(), alpha=0.12)
        ax.axvline(move + 0.5, color="k", ls="--", lw=1)
        ax.axhline(timeout, color="grey", ls=":", lw=1)
        c0 = next(c for c in conds if reversal_parts(c)[0] == case)
        ax.set_title("%s: τe = %s s, η = %s" % (case, config_of(man, c0)["learn.tau_e"], config_of(man, c0)["learn.eta"]), fontsize=9)
        ax.set_xlabel("trial")
        ax.legend(fontsize=8, title="replay")
    axs[0][0].set_ylabel("time to goal (s): median, quartiles")
    fig.suptitle("%s (%s preset): goal (%s, %s) until trial %d, then (%s, %s) (dashed line)" % (
        name, preset, cfg["goal.x"], cfg["goal.y"], move, cfg["goal.moved_x"], cfg["goal.moved_y"]), fontsize=10)
    save(fig, fd, "%s_%s" % (name, preset))
    out = {"move_after_trial": move, "timeout": timeout, "conditions": {}, "tests": {}, "contrasts": {}}
    n_after = min(5, next(iter(times.values())).shape[1] - move)
    after = lambda t: t[:, move:move + n_after].mean(1)  # noqa: E731
    for c in conds:
        t = times[c]
        out["conditions"][c] = {
            "label": "%s, %s" % reversal_parts(c),
            "before_mean": float(t[:, max(0, move - 5):move].mean()),
            "after_mean": float(t[:, move:move + n_after].mean()),
            "first_after_timeouts": int((t[:, move] >= timeout - 1e-9).sum()),
            "last10_mean": float(last10(t)[0].mean()),
            "experiments": int(t.shape[0]),
        }
    by = {reversal_parts(c): c for c in conds}
    for (case, mech), c in sorted(by.items()):  # each mechanism against no replay
        twin = by.get((case, "none"))
        if mech == "none" or not twin or times[twin].shape != times[c].shape:
            continue
        ta, tb = times[c], times[twin]
        ps = wilcoxon_per_trial(ta, tb)
        out["tests"][c] = {"against": twin, "p_per_trial": ps,
                           "significant_trials": [i + 1 for i, p in enumerate(ps) if p < 0.05],
                           "after_ratio": float(after(ta).mean() / after(tb).mean()),
                           "p_after": paired_p(after(ta), after(tb))}
        with open(os.path.join(fd, "wilcoxon_%s_%s.csv" % (name, c)), "w") as f:
            f.write("trial,replay_median_s,no_replay_median_s,p\n")
            for i, p in enumerate(ps):
                f.write("%d,%.4g,%.4g,%.4g\n" % (i + 1, np.median(ta[:, i]), np.median(tb[:, i]), p))
    for case in cases:  # order (reverse vs forward) and content (vs shuffled)
        for m1, m2 in (("reverse", "forward"), ("reverse", "shuffled"), ("forward", "shuffled")):
            c1, c2 = by.get((case, m1)), by.get((case, m2))
            if not c1 or not c2:
                continue
            out["contrasts"]["%s: %s vs %s" % (case, m1, m2)] = {
                "ratio_after": float(after(times[c1]).mean() / after(times[c2]).mean()),
                "p_after": paired_p(after(times[c1]), after(times[c2])),
                "ratio_last10": float(last10(times[c1])[0].mean() / last10(times[c2])[0].mean()),
                "p_last10": paired_p(last10(times[c1])[0], last10(times[c2])[0])}
    return out


def paired_p(a, b):
    try:
        return float(stats.wilcoxon(a, b).pvalue)
    except ValueError:
        return 1.0


def fig5(times, meta, conds, preset, fd):
    taus = sorted({meta[c]["learn.tau_e"] for c in conds}, key=float)
    etas = sorted({meta[c]["learn.eta"] for c in conds}, key=float)
    fig, axs = plt.subplots(1, len(taus), figsize=(3.4 * len(taus), 3.6), sharey=True)
    for ax, tau in zip(np.atleast_1d(axs), taus):
        for j, rep in enumerate(("true", "false")):
            ms, ss = [], []
            for eta in etas:
                c = [c for c in conds if meta[c]["learn.tau_e"] == tau and meta[c]["learn.eta"] == eta and meta[c]["replay.enabled"] == rep]
                per, sd = last10(times[c[0]]) if c else (np.array([np.nan]), np.nan)
                ms.append(per.mean())
                ss.append(sd)
            x = np.arange(len(etas)) + (j - 0.5) * 0.38
            ax.bar(x, ms, 0.38, yerr=ss, capsize=2, label="replay" if rep == "true" else "non-replay")
        ax.axhline(FLOOR, color="grey", ls=":", lw=1)
        ax.set_xticks(np.arange(len(etas)))
        ax.set_xticklabels(etas)
        ax.set_xlabel("η")
        ax.set_title("τe = %s s" % tau)
    np.atleast_1d(axs)[0].set_ylabel("mean time to goal, last 10 trials (s)")
    np.atleast_1d(axs)[0].legend(fontsize=8)
    fig.suptitle("Fig. 5 grid (%s preset)" % preset)
    save(fig, fd, "fig5_grid_%s" % preset)


def popvec(W):
    th = np.radians(5.0 * np.arange(72))
    wx = (W * np.cos(th)[:, None]).sum(0)
    wy = (W * np.sin(th)[:, None]).sum(0)
    return wx, wy


def quiver(ax, W, title, goal, path=None):
    c = np.arange(10)
    X = np.tile(-0.9 + 0.2 * c, 10)
    Y = np.repeat(0.9 - 0.2 * c, 10)
    wx, wy = popvec(W)
    m = np.hypot(wx, wy)
    q = ax.quiver(X, Y, wx, wy, m, cmap="Blues", angles="xy", scale_units="xy", scale=max(m.max(), 1e-9) / 0.18)
    ax.plot(*goal, "ro")
    if path is not None:
        ax.plot(path[:, 0], path[:, 1], "k-", lw=0.7, alpha=0.6)
    ax.add_patch(plt.Circle((0, 0), 1.0, fill=False, color="grey"))
    ax.set_aspect("equal")
    ax.set_xlim(-1.05, 1.05)
    ax.set_ylim(-1.05, 1.05)
    ax.set_title(title)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    plt.colorbar(q, ax=ax, fraction=0.046, label="|population weight vector|")


def goal_of(d):
    """(x, y) of the goal from DIR/manifest.json's config."""
    cfg = json.load(open(os.path.join(d, "manifest.json")))["config"]
    return (float(cfg["goal.x"]), float(cfg["goal.y"]))


def weights_figure(d):
    goal = goal_of(d)
    wd = os.path.join(d, "weights")
    files = sorted(f for f in os.listdir(wd) if f.startswith("exp_00000_trial_"))
    first, last = files[0], files[-1]
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.8))
    quiver(axs[0], np.loadtxt(os.path.join(wd, first), delimiter=","), "start of trial 1", goal)
    quiver(axs[1], np.loadtxt(os.path.join(wd, last), delimiter=","), "end of trial %d" % int(last[-6:-4]), goal)
    save(fig, os.path.join(d, "figures"), "weight_vectors")


def fig4(d):
    """DIR holds path.csv, replay/ and no_replay/ traces (experiments/fig4.sh)."""
    path = np.loadtxt(os.path.join(d, "path.csv"), delimiter=",", skiprows=1)
    w0 = np.loadtxt(os.path.join(d, "weights0.csv"), delimiter=",")
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.8))
    for ax, sub, title in ((axs[0], "no_replay", "A: non-replay"), (axs[1], "replay", "B: replay")):
        W = np.loadtxt(os.path.join(d, sub, "weights_final.csv"), delimiter=",")
        quiver(ax, W - w0, title + " (weight change)", goal_of(os.path.join(d, sub)), path=path[:, 1:3])
    fig.suptitle("Fig. 4: population weight vectors of one reward retrieval, τe = 1 s, η = 0.1")
    save(fig, os.path.join(d, "figures"), "fig4_weight_change")


if __name__ == "__main__":
    args = sys.argv[1:]
    if not args:
        print(__doc__)
        sys.exit(2)
    if args[0] == "--weights":
        weights_figure(args[1])
    elif args[0] == "--fig4":
        fig4(args[1])
    else:
        for a in args:
            r = sweep_figures(a)
            for c, s in r["conditions"].items():
                print("%-60s last10 mean %6.2f s  median %6.2f s  stuck %d" % (c, s["last10_mean"], s["last10_median"], s["stuck"]))
            for preset, rv in r.get("reversal", {}).items():
                for c, t in rv["tests"].items():
                    print("%s: %s vs %s after the move (trials %d-%d): ratio %.2f, p = %.3g; significant trials %s" % (
                        preset, c, t["against"], rv["move_after_trial"] + 1, rv["move_after_trial"] + 5,
                        t["after_ratio"], t["p_after"], t["significant_trials"]))
            for preset, t in r.get("tests", {}).items():
                print("%s: replay/no-replay last-10 ratio %.2f, p = %.3g, significant trials %s" % (
                    preset, t["ratio_last10"], t["p_last10"], t["significant_trials"]))
