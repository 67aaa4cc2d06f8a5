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
import json
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "python"))
from revreplay import results  # noqa: E402  (pure Python: the reports' one definition of each number)

FLOOR = 4.7  # s, a straight path from a random start to the goal at 0.2 m/s (paper)


def save(fig, d, name):
    os.makedirs(d, exist_ok=True)
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(d, name + "." + ext), dpi=130, bbox_inches="tight")
    plt.close(fig)


def label(sw, c):
    """A condition's legend: its swept settings as the sweep file wrote them, else its name."""
    st, parts = sw.settings[c], []
    if st.get("replay.enabled") not in (None, ""):
        parts.append("replay" if results.same(st["replay.enabled"], True) else "non-replay")
    for k, short in (("learn.tau_e", "τe"), ("learn.eta", "η"), ("protocol.robot_time_per_iteration", "robot dt")):
        if st.get(k):
            parts.append("%s=%s" % (short, st[k]))
    if not parts:
        parts.append(c.split("__", 1)[-1])
    return ", ".join(parts)


def moving(a, w):
    if w <= 1:
        return a
    k = np.ones(w) / w
    return np.convolve(a, k, mode="valid")


def curves(sw, conds, title, d, name, window=1):
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for c in conds:
        t = sw.t[c]
        m, s = moving(results.trial_means(t), window), moving(results.trial_sd(t), window)
        x = np.arange(1, len(m) + 1) + (window - 1) / 2
        line, = ax.plot(x, m, lw=2, label=label(sw, c))
        ax.fill_between(x, np.maximum(m - s, 0), m + s, color=line.get_color(), alpha=0.18)
    ax.axhline(FLOOR, color="grey", ls=":", lw=1, label="straight-path floor 4.7 s")
    ax.set_xlabel("trial")
    ax.set_ylabel("time to goal (s)")
    ax.set_title(title)
    ax.legend(fontsize=8)
    save(fig, d, name)


def summarise(sw):
    """Per condition: summary.csv's numbers (revreplay.results.summary), its label and mean curve."""
    out = {}
    for c in sw.conditions:
        t = sw.t[c]
        r = results.summary(t, sw.out[c])
        out[c] = {"label": label(sw, c), "preset": sw.preset[c], "experiments": r["experiments"],
                  "trials": int(t.shape[1]), "last10_mean": r["last10_mean_s"], "last10_median": r["last10_median_s"],
                  "last10_sd": r["last10_sd_mean_s"], "stuck": r["stuck"], "trial1_mean": r["first_trial_mean_s"],
                  "mean_curve": [float(v) for v in results.trial_means(t)]}
    return out


def paired(sw, preset, a_key, b_key):
    a = [c for c in sw.of_preset(preset) if c.endswith(a_key)]
    b = [c for c in sw.of_preset(preset) if c.endswith(b_key)]
    return (a[0], b[0]) if a and b else (None, None)


def write_wilcoxon(path, ta, tb, centre="mean"):
    """The per-trial Wilcoxon table (revreplay.results.wilcoxon_table) as figures/wilcoxon_*.csv."""
    tab = results.wilcoxon_table(ta, tb)
    with open(path, "w") as f:
        f.write("trial,replay_%s_s,no_replay_%s_s,p\n" % (centre, centre))
        for i, p in enumerate(tab["p"]):
            a, b = (tab["a_mean_s"][i], tab["b_mean_s"][i]) if centre == "mean" else (np.median(ta[:, i]), np.median(tb[:, i]))
            f.write("%d,%.4g,%.4g,%.4g\n" % (i + 1, a, b, p))
    return [float(p) for p in tab["p"]]


def sweep_figures(d):
    sw = results.read_sweep(d)
    man = sw.manifest
    name = man.get("name") or os.path.basename(d.rstrip("/"))
    fd = os.path.join(d, "figures")
    presets = sorted(set(sw.preset.values()))
    result = {"name": name, "sweep": d, "conditions": summarise(sw), "wall_seconds": man.get("run", {}).get("wall_seconds")}
    for preset in presets:
        conds = sw.of_preset(preset)
        if any(results.goal_changes(sw, c) for c in conds):  # the goal moves within the trials (reversal)
            result.setdefault("reversal", {})[preset] = reversal(sw, conds, preset, fd, name)
            continue
        if name == "fig5_grid":
            fig5(sw, conds, preset, fd)
            continue
        if name.startswith("fig3"):
            etas = sorted({sw.settings[c]["learn.eta"] for c in conds}, key=float)
            fig, axs = plt.subplots(1, len(etas), figsize=(3.2 * len(etas), 3.4), sharey=True)
            for ax, eta in zip(np.atleast_1d(axs), etas):
                for c in [c for c in conds if results.same(sw.config(c)["learn.eta"], eta)]:
                    t = sw.t[c]
                    m, s = moving(results.trial_means(t), 3), moving(results.trial_sd(t), 3)
                    x = np.arange(2, len(m) + 2)
                    line, = ax.plot(x, m, lw=2, label=label(sw, c).split(",")[0])
                    ax.fill_between(x, np.maximum(m - s, 0), m + s, color=line.get_color(), alpha=0.18)
                ax.set_title("η = %s" % eta)
                ax.set_xlabel("trial")
            np.atleast_1d(axs)[0].set_ylabel("time to goal (s), 3-trial moving average")
            np.atleast_1d(axs)[0].legend(fontsize=8)
            tau = sw.config(conds[0])["learn.tau_e"]
            fig.suptitle("%s, τe = %s s (%s preset)" % (name, tau, preset))
            save(fig, fd, "%s_%s" % (name, preset))
            continue
        curves(sw, conds, "%s (%s preset)" % (name, preset), fd, "%s_%s" % (name, preset))
        a, b = paired(sw, preset, "__replay", "__no_replay")
        if not a:
            a, b = paired(sw, preset, "replay.enabled=true", "replay.enabled=false")
        if a and b and sw.t[a].shape == sw.t[b].shape:
            r = results.compare(sw.t[a], sw.t[b])
            ps = write_wilcoxon(os.path.join(fd, "wilcoxon_%s_%s.csv" % (name, preset)), sw.t[a], sw.t[b])
            result.setdefault("tests", {})[preset] = {
                "replay": a, "no_replay": b, "p_per_trial": ps, "significant_trials": [i + 1 for i, p in enumerate(ps) if p < 0.05],
                "p_last10": r["p"], "ratio_last10": r["ratio"]}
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


def reversal(sw, conds, preset, fd, name):
    """Reversal learning: median and quartiles of time to goal per trial, one panel per learning
    case, one line per replay mechanism, the move marked; per-trial paired Wilcoxon tests (each
    mechanism against no replay) and the relearning summaries (trials just before and after the
    move, the last 10); the order-vs-content contrasts between the mechanisms after the move. Where
    the goal is and when it moves is read from the trials' goal columns (trials_all.csv), not from
    the task's rule."""
    moves = results.goal_changes(sw, conds[0])
    move = moves[0][0] - 1  # the last trial before the goal moved
    first_goal = sw.goals[conds[0]][0][1:]
    cases = sorted({reversal_parts(c)[0] for c in conds})
    fig, axs = plt.subplots(1, len(cases), figsize=(6.0 * len(cases), 4.2), sharey=True, squeeze=False)
    for ax, case in zip(axs[0], cases):
        for c in [c for c in conds if reversal_parts(c)[0] == case]:
            t = sw.t[c]
            q1, med, q3 = np.percentile(t, [25, 50, 75], axis=0)
            x = np.arange(1, t.shape[1] + 1)
            line, = ax.plot(x, med, lw=2, label=reversal_parts(c)[1])
            ax.fill_between(x, q1, q3, color=line.get_color(), alpha=0.12)
        ax.axvline(move + 0.5, color="k", ls="--", lw=1)
        ax.axhline(float(sw.config(conds[0])["trial.timeout"]), color="grey", ls=":", lw=1)
        c0 = next(c for c in conds if reversal_parts(c)[0] == case)
        ax.set_title("%s: τe = %s s, η = %s" % (case, sw.config(c0)["learn.tau_e"], sw.config(c0)["learn.eta"]), fontsize=9)
        ax.set_xlabel("trial")
        ax.legend(fontsize=8, title="replay")
    axs[0][0].set_ylabel("time to goal (s): median, quartiles")
    fig.suptitle("%s (%s preset): goal (%g, %g) until trial %d, then %s (dashed line)" % (
        name, preset, first_goal[0], first_goal[1], move,
        ", ".join("(%g, %g) from trial %d" % (x, y, n) for n, x, y in moves)), fontsize=10)
    save(fig, fd, "%s_%s" % (name, preset))
    out = {"move_after_trial": move, "timeout": float(sw.config(conds[0])["trial.timeout"]), "conditions": {}, "tests": {},
           "contrasts": {}}
    n_after = min(5, sw.t[conds[0]].shape[1] - move)
    after = lambda t: t[:, move:move + n_after].mean(1)  # noqa: E731
    for c in conds:
        t = sw.t[c]
        out["conditions"][c] = {
            "label": "%s, %s" % reversal_parts(c),
            "before_mean": float(t[:, max(0, move - 5):move].mean()),
            "after_mean": float(t[:, move:move + n_after].mean()),
            "first_after_timeouts": int(sw.out[c][:, move].sum()),
            "last10_mean": results.mean(results.last10(t)),
            "experiments": int(t.shape[0]),
        }
    by = {reversal_parts(c): c for c in conds}
    for (case, mech), c in sorted(by.items()):  # each mechanism against no replay
        twin = by.get((case, "none"))
        if mech == "none" or not twin or sw.t[twin].shape != sw.t[c].shape:
            continue
        ta, tb = sw.t[c], sw.t[twin]
        ps = write_wilcoxon(os.path.join(fd, "wilcoxon_%s_%s.csv" % (name, c)), ta, tb, centre="median")
        out["tests"][c] = {"against": twin, "p_per_trial": ps,
                           "significant_trials": [i + 1 for i, p in enumerate(ps) if p < 0.05],
                           "after_ratio": float(after(ta).mean() / after(tb).mean()),
                           "p_after": results.wilcoxon(after(ta), after(tb))}
    for case in cases:  # order (reverse vs forward) and content (vs shuffled)
        for m1, m2 in (("reverse", "forward"), ("reverse", "shuffled"), ("forward", "shuffled")):
            c1, c2 = by.get((case, m1)), by.get((case, m2))
            if not c1 or not c2:
                continue
            r = results.compare(sw.t[c1], sw.t[c2])
            out["contrasts"]["%s: %s vs %s" % (case, m1, m2)] = {
                "ratio_after": float(after(sw.t[c1]).mean() / after(sw.t[c2]).mean()),
                "p_after": results.wilcoxon(after(sw.t[c1]), after(sw.t[c2])),
                "ratio_last10": r["ratio"], "p_last10": r["p"]}
    return out


def fig5(sw, conds, preset, fd):
    taus = sorted({sw.settings[c]["learn.tau_e"] for c in conds}, key=float)
    etas = sorted({sw.settings[c]["learn.eta"] for c in conds}, key=float)
    fig, axs = plt.subplots(1, len(taus), figsize=(3.4 * len(taus), 3.6), sharey=True)
    for ax, tau in zip(np.atleast_1d(axs), taus):
        for j, rep in enumerate(("true", "false")):
            ms, ss = [], []
            for eta in etas:
                c = sw.find(preset, **{"learn.tau_e": tau, "learn.eta": eta, "replay.enabled": rep})
                ms.append(results.mean(results.last10(sw.t[c])) if c else np.nan)
                ss.append(results.mean_sd(sw.t[c]) if c else np.nan)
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


def weights_figure(d):
    wd = os.path.join(d, "weights")
    files = sorted(f for f in os.listdir(wd) if f.startswith("exp_00000_trial_"))
    first, last = files[0], files[-1]
    n = int(last[-6:-4])
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.8))
    quiver(axs[0], np.loadtxt(os.path.join(wd, first), delimiter=","), "start of trial 1", results.trial_goal(d, 0, 1))
    quiver(axs[1], np.loadtxt(os.path.join(wd, last), delimiter=","), "end of trial %d" % n, results.trial_goal(d, 0, max(1, n)))
    save(fig, os.path.join(d, "figures"), "weight_vectors")


def fig4(d):
    """DIR holds loop/ (the closed-loop trial), path.csv, replay/ and no_replay/ traces (experiments/fig4.sh)."""
    path = np.loadtxt(os.path.join(d, "path.csv"), delimiter=",", skiprows=1)
    w0 = np.loadtxt(os.path.join(d, "weights0.csv"), delimiter=",")
    goal = results.trial_goal(os.path.join(d, "loop"), 0, 1)  # the goal the traced path went to
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.8))
    for ax, sub, title in ((axs[0], "no_replay", "A: non-replay"), (axs[1], "replay", "B: replay")):
        W = np.loadtxt(os.path.join(d, sub, "weights_final.csv"), delimiter=",")
        quiver(ax, W - w0, title + " (weight change)", goal, path=path[:, 1:3])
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
