#!/usr/bin/python3
"""docs/results.md, "Replay's advantage against path length": replay vs non-replay against the
arena radius (sweeps experiments/radius_*.ini; issue 24).

usage: radius.py SWEEPS_DIR   -> prints the section's markdown; its figure into docs/figures/

The paper argues that replay matters when the eligibility trace cannot span the path to the goal
(small tau_e). In a larger arena the path is longer (in metres, in place cells and in seconds at
the robot's fixed speed) while tau_e stays, so the argument predicts that replay's advantage
(replay / non-replay last-10 time to goal, smaller = better) grows with the radius at small tau_e.
Each radius is its own paired sweep (experiment k of the replay and non-replay conditions share
their initial weights and start poses). The numbers:
  - per (radius, tau_e): last-10 means, ratio of means with a paired bootstrap 95 % interval,
    paired Wilcoxon p (Holm-corrected over the 12 cells), matched-pairs rank-biserial r, stuck;
  - per tau_e, the trend: Kendall's tau between the radius and the per-experiment log ratio
    log(last-10 replay / last-10 non-replay) over every experiment of every radius (Holm over
    the three tau_e); tau < 0 = replay's advantage grows with the radius.
Times are in the reference preset's clock (network iterations x 0.01 s).
"""
import math
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "python"))
from revreplay import results  # noqa: E402
from science import open_sweep, save  # noqa: E402  (the reports' one way to open a sweep, to save a figure)

SWEEPS = ("radius_1", "radius_1_5", "radius_2", "radius_3")
TAUS = (("0.04", "1"), ("0.2", "0.1"), ("1", "0.01"))


def _ratio_ci(la, lb):
    return results.bootstrap_ci(la, lb, lambda x, y: np.mean(x) / np.mean(y))


def cells(sweeps):
    """[(radius, grid_n, timeout, tau, eta, r)] for every radius sweep found, r = results.compare
    plus the ratio's interval, rank-biserial, log ratios and the sweep's wall time."""
    out = []
    for name in SWEEPS:
        sw = open_sweep(sweeps, name)
        if sw is None:
            continue
        for tau, eta in TAUS:
            a = sw.find(**{"learn.tau_e": tau, "learn.eta": eta, "replay.enabled": "true"})
            b = sw.find(**{"learn.tau_e": tau, "learn.eta": eta, "replay.enabled": "false"})
            if not a or not b:
                continue
            cfg = sw.config(a)
            r = results.compare(sw.t[a], sw.t[b], sw.out[a], sw.out[b])
            r["ci"] = _ratio_ci(r["la"], r["lb"])
            r["rb"] = results.rank_biserial(r["la"], r["lb"])
            r["log"] = np.log(r["la"] / r["lb"])
            r["first_a"] = results.mean(np.asarray(sw.t[a])[:, 0])
            r["first_b"] = results.mean(np.asarray(sw.t[b])[:, 0])
            out.append(dict(radius=float(cfg["arena.radius"]), n=int(float(cfg.get("place.grid_n", 10))),
                            timeout=float(cfg["trial.timeout"]), trials=int(np.asarray(sw.t[a]).shape[1]), tau=tau, eta=eta, r=r, wall=sw.wall(), sweep=name))
    return out


def trends(rows):
    """Per tau_e: Kendall's tau (radius vs per-experiment log ratio) and its p, Holm over tau_e."""
    from scipy import stats

    t = {}
    for tau, _ in TAUS:
        xs, ys = [], []
        for c in rows:
            if c["tau"] == tau:
                xs += [c["radius"]] * len(c["r"]["log"])
                ys += list(c["r"]["log"])
        if len(set(xs)) >= 2:
            k = stats.kendalltau(xs, ys)
            t[tau] = dict(tau_k=float(k.statistic if hasattr(k, "statistic") else k.correlation), p=float(k.pvalue))
    if t:
        adj = results.holm([v["p"] for v in t.values()])
        for v, a in zip(t.values(), adj):
            v["p_holm"] = float(a)
    return t


def figure(rows):
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    for tau, _ in TAUS:
        rs = sorted((c for c in rows if c["tau"] == tau), key=lambda c: c["radius"])
        if not rs:
            continue
        x = [c["radius"] for c in rs]
        y = [c["r"]["ratio"] for c in rs]
        lo = [c["r"]["ratio"] - c["r"]["ci"][0] for c in rs]
        hi = [c["r"]["ci"][1] - c["r"]["ratio"] for c in rs]
        ax[0].errorbar(x, y, yerr=[lo, hi], marker="o", capsize=3, label="τe = %s s" % tau)
        ax[1].plot(x, [c["r"]["ra"] for c in rs], marker="o", label="replay, τe = %s s" % tau)
        ax[1].plot(x, [c["r"]["nb"] for c in rs], marker="s", ls="--", color=ax[1].lines[-1].get_color(),
                   label="non-replay, τe = %s s" % tau)
    ax[0].axhline(1.0, color="k", lw=0.8)
    ax[0].set_xlabel("arena radius (m)")
    ax[0].set_ylabel("replay / non-replay, last-10 mean")
    ax[0].legend(fontsize=8)
    ax[1].set_xlabel("arena radius (m)")
    ax[1].set_ylabel("last-10 mean time to goal (s)")
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    save(fig, "radius_ratio")


def verdict(rows, tr):
    """One paragraph from the numbers: which tau_e show a growing advantage."""
    parts = []
    for tau, _ in TAUS:
        rs = sorted((c for c in rows if c["tau"] == tau), key=lambda c: c["radius"])
        if len(rs) < 2 or tau not in tr:
            continue
        k = tr[tau]
        first, last = rs[0], rs[-1]
        if k["p_holm"] < 0.05 and k["tau_k"] < 0:
            what = "replay's advantage **grows** with the radius"
        elif k["p_holm"] < 0.05 and k["tau_k"] > 0:
            what = "replay's advantage **shrinks** with the radius"
        else:
            what = "no significant trend with the radius"
        level = ""
        if len(rs) >= 3:
            prev = rs[-2]
            if prev["r"]["ci"][0] <= last["r"]["ci"][1] and last["r"]["ci"][0] <= prev["r"]["ci"][1]:
                level = " (levelling off: the intervals at %.3g m and %.3g m overlap)" % (prev["radius"], last["radius"])
        parts.append("τe = %s s: ratio %.2f at %.3g m → %.2f at %.3g m; Kendall τ = %.2f (Holm p = %.2g): %s%s."
                     % (tau, first["r"]["ratio"], first["radius"], last["r"]["ratio"], last["radius"], k["tau_k"],
                        k["p_holm"], what, level))
    # How each model's time grows against the path (R times longer): growth factor of the last-10
    # mean from the smallest to the largest radius, against the radius factor.
    grow = []
    for tau, _ in TAUS:
        rs = sorted((c for c in rows if c["tau"] == tau), key=lambda c: c["radius"])
        if len(rs) >= 2 and "ra" in rs[0]["r"]:
            f = rs[-1]["radius"] / rs[0]["radius"]
            grow.append("τe = %s s: replay ×%.2f, non-replay ×%.2f" % (
                tau, rs[-1]["r"]["ra"] / rs[0]["r"]["ra"], rs[-1]["r"]["nb"] / rs[0]["r"]["nb"]))
    if grow:
        parts.append("From the smallest to the largest radius (paths ×%.3g) the last-10 means grow: %s."
                     % (f, "; ".join(grow)))
    return " ".join(parts)


def section(sweeps):
    rows = cells(sweeps)
    if not rows:
        return ""
    tr = trends(rows)
    adj = results.holm([c["r"]["p"] for c in rows])
    figure(rows)
    w = []
    n = sorted({c["r"]["n"] for c in rows})
    trials = sorted({c["trials"] for c in rows})
    w.append("## Replay's advantage against path length: larger arenas (new; beyond the paper)\n")
    w.append("Sweeps `experiments/radius_*.ini` (%s paired experiments × %s trials per condition; fast engine, reference "
             "preset). The task is scaled geometrically with the radius R (goal centre and half width, start region, "
             "trial time-out 120 s × R); the place-field grid grows with it at the default spacing and width "
             "(`place.grid_n` = 10 R: constant field density, docs/model.md's size rule); speed, manoeuvres, replay "
             "length (`replay.cells`) and every network constant are unchanged, so paths to the goal are R times longer "
             "in metres, place cells and seconds while τe stays. Each τe at its best η of Fig. 5; replay against "
             "non-replay at the same τe and η. Ratio = replay / non-replay last-10 mean (< 1: replay better), with a "
             "paired bootstrap 95 %% interval; p: paired Wilcoxon on the per-experiment last-10 means, Holm over the "
             "%d cells; r: matched-pairs rank-biserial (negative: replay faster).\n"
             % ("/".join(map(str, n)), "/".join(map(str, trials)), len(rows)))
    w.append("| R (m) | grid | τe (s) | η | replay last-10 (median) | stuck | non-replay (median) | stuck | ratio [95 % CI] | p (Holm) | r |")
    w.append("|---|---|---|---|---|---|---|---|---|---|---|")
    for c, p in zip(rows, adj):
        r = c["r"]
        w.append("| %.3g | %d × %d | %s | %s | %.2f s (%.2f) | %d | %.2f s (%.2f) | %d | %.2f [%.2f, %.2f] | %.2g | %.2f |"
                 % (c["radius"], c["n"], c["n"], c["tau"], c["eta"], r["ra"], r["rma"], r["sa"], r["nb"], r["nmb"], r["sb"],
                    r["ratio"], r["ci"][0], r["ci"][1], p, r["rb"]))
    w.append("\n**Trend with the radius** (Kendall's τ between R and the per-experiment log ratio over all "
             "experiments of all radii, Holm over the three τe; τ < 0: the advantage grows with R):\n")
    w.append("| τe (s) | Kendall τ | p | p (Holm) |\n|---|---|---|---|")
    for tau, k in tr.items():
        w.append("| %s | %.3f | %.2g | %.2g |" % (tau, k["tau_k"], k["p"], k["p_holm"]))
    w.append("\n**Verdict.** " + verdict(rows, tr) + "\n")
    w.append("\n![Replay / non-replay ratio (left, 95 % bootstrap intervals) and last-10 means (right) against the arena "
             "radius](figures/radius_ratio.png)\n\n*Replay / non-replay ratio (left, 95 % bootstrap intervals) and last-10 "
             "means (right) against the arena radius*\n")
    walls = []
    for name in SWEEPS:
        c = next((c for c in rows if c["sweep"] == name), None)
        if c is not None and not math.isnan(c["wall"]):
            walls.append("%s %.0f s" % (name, c["wall"]))
    if walls:
        w.append("Wall time (2 threads): " + ", ".join(walls) + ".\n")
    return "\n".join(w)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    print(section(sys.argv[1]))
