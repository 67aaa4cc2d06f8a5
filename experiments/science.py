#!/usr/bin/python3
"""The science sections of docs/results.md: both engines on every figure, the best cases at
scale, the text-vs-code switch ablation and the sensitivity study of the residual differences.

usage: science.py SWEEPS_DIR [VALIDATION_DIR]  -> prints the markdown; figures into docs/figures/
(experiments/report.py calls sections(); this entry point is for a quick look.)

Every number is computed here from the sweep directories scripts/results.sh writes (configs in
experiments/), with revreplay.results (python/revreplay/results.py: the reading of a sweep, the
last-10 mean, stuck, the comparison of two conditions, the Wilcoxon tests and their corrections,
defined once for every report). Paired tests pair experiment k of two conditions (the sweeps are
paired: same initial weights and start poses).
"""
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "python"))
from revreplay import results  # noqa: E402  (pure Python: the reports' one definition of each number)
# The statistics are revreplay.results' (named here too, for the reports and their tests).
from revreplay.results import Sweep, bh, bootstrap_ci, holm, last10, last10_test, per_trial_p, rank_biserial, stuck, wilcoxon  # noqa: E402,F401

FIGS = os.path.join(ROOT, "docs", "figures")
TAUS = ("0.04", "0.2", "1", "5")
ETAS = ("0.001", "0.01", "0.1", "1", "10")
ENGINES = (("fast", "fast engine (kinematic body, published 10 ms loop)"),
           ("default", "default engine (ODE body, continuous model, CVODE)"))


# ---------------------------------------------------------------------------------------------
# Data
def open_sweep(sweeps, name):
    d = os.path.join(sweeps, name)
    if not os.path.exists(os.path.join(d, "trials_all.csv")) or not os.path.exists(os.path.join(d, "manifest.json")):
        return None
    return Sweep(d)


# ---------------------------------------------------------------------------------------------
# Statistics
def compare(sw, a, b, n=None):
    """replay condition a against non-replay b (their first n experiments): last-10 means,
    medians, stuck, ratio, paired p, timeout fractions (revreplay.results.compare)."""
    return results.compare(sw.t[a][:n], sw.t[b][:n], sw.out[a][:n], sw.out[b][:n])


def save(fig, name):
    os.makedirs(FIGS, exist_ok=True)
    fig.savefig(os.path.join(FIGS, name + ".png"), dpi=130, bbox_inches="tight")
    plt.close(fig)
    return name


def figure_md(name, caption):
    return "\n![%s](figures/%s.png)\n\n*%s*\n" % (caption, name, caption)


# ---------------------------------------------------------------------------------------------
# 1. Both engines, every figure
def grid_cell(sw, tau, eta):
    a = sw.find(**{"learn.tau_e": tau, "learn.eta": eta, "replay.enabled": "true"})
    b = sw.find(**{"learn.tau_e": tau, "learn.eta": eta, "replay.enabled": "false"})
    return (a, b) if a and b else None


def fig2_row(sw, c):
    t = sw.t[c]
    mc = results.trial_means(t)
    target = results.mean(last10(t))
    k = next((i + 1 for i in range(len(mc)) if all(v <= 1.25 * target for v in mc[i:])), len(mc))
    return mc[0], k, target, results.median(last10(t)), stuck(sw.out[c])


def best_case(sw, n):
    """Fig. 6 on the first n experiments of a best-case sweep: per-trial p, significance, spread."""
    a, b = sw.find(**{"replay.enabled": "true"}), sw.find(**{"replay.enabled": "false"})
    ta, tb = sw.t[a][:n], sw.t[b][:n]
    p = per_trial_p(ta, tb)
    ma, mb = results.trial_means(ta), results.trial_means(tb)
    better = [k + 1 for k in range(len(p)) if p[k] < 0.05 and ma[k] < mb[k]]
    r = compare(sw, a, b, n)
    return dict(a=a, b=b, p=p, better=better, late=[k for k in better if k >= 19], early=[k for k in better if k < 19],
                sig_any=[k + 1 for k in range(len(p)) if p[k] < 0.05], ratio=r["ratio"], ra=r["ra"],
                nb=r["nb"], sd_early=results.mean_sd(tb, 12, 18), sd_late=results.mean_sd(tb, 18, None), pl=r["p"],
                sa=r["sa"], sb=r["sb"])


def claims_for(grid, best):
    """The paper's claims, evaluated on one engine's Fig. 5 grid (seed 5) and best-case sweep's
    first 40 experiments (seed 6). Same criteria as report.py's claims table."""
    out = []
    c = grid_cell(grid, "1", "0.01")
    if c:
        r = compare(grid, *c)
        out.append(("At τe = 1 s, η = 0.01 replay and non-replay do not differ significantly", r["p"] > 0.05,
                    "ratio %.2f, p = %.2g" % (r["ratio"], r["p"])))
        f2 = fig2_row(grid, c[1])
        out.append(("Without replay (τe = 1 s, η = 0.01) the time to goal nears its asymptote after about 5 trials",
                    f2[1] <= 8, "within 25 %% from trial %d" % f2[1]))
    rs = {e: compare(grid, *grid_cell(grid, "0.04", e)) for e in ("0.01", "1", "10") if grid_cell(grid, "0.04", e)}
    if "1" in rs and "10" in rs:
        ok = all(rs[e]["ratio"] < 0.8 and rs[e]["p"] < 0.05 for e in ("1", "10"))
        out.append(("At τe = 0.04 s, as η grows replay learns and non-replay does not", ok,
                    "η = 1: %.2f, η = 10: %.2f" % (rs["1"]["ratio"], rs["10"]["ratio"])))
    if "0.01" in rs:
        r = rs["0.01"]
        out.append(("At τe = 0.04 s, η = 0.01 neither model learns", r["ra"] > 30 and r["nb"] > 30,
                    "%.1f s / %.1f s" % (r["ra"], r["nb"])))
    small, large = [], []
    for tau in TAUS:
        for eta in ETAS:
            c = grid_cell(grid, tau, eta)
            if c:
                r = compare(grid, *c)
                (small if tau in ("0.04", "0.2") else large).append(r)
    if small:
        med = np.median([r["ratio"] for r in small])
        out.append(("Across the grid, replay helps most at small τe (0.04, 0.2 s)", med < 0.85, "median ratio %.2f" % med))
    if large:
        hurt = [r for r in large if r["ratio"] > 1.15 and r["p"] < 0.05]
        out.append(("Replay never hurts at large τe (1, 5 s)", not hurt, "%d of %d cells significantly worse" % (len(hurt), len(large))))
    if best:
        b = best_case(best, 40)
        out.append(("Best cases (40 × 30): replay significantly better in most of trials 19–30 (published 8 of 12), none of 1–18",
                    len(b["late"]) >= 6 and len(b["early"]) <= 2, "%d of 12 late, %d early" % (len(b["late"]), len(b["early"]))))
        out.append(("Best cases: the non-replay model becomes unstable in late trials", b["sd_late"] > 1.2 * b["sd_early"],
                    "s.d. %.1f s (13–18) vs %.1f s (19–30)" % (b["sd_early"], b["sd_late"])))
    return out


def heatmaps(grids, name):
    fig, axes = plt.subplots(1, len(grids), figsize=(5.4 * len(grids), 3.9), squeeze=False)
    for ax, (title, g) in zip(axes[0], grids):
        m = np.full((len(TAUS), len(ETAS)), np.nan)
        ps = np.ones_like(m)
        for i, tau in enumerate(TAUS):
            for j, eta in enumerate(ETAS):
                c = grid_cell(g, tau, eta)
                if c:
                    r = compare(g, *c)
                    m[i, j], ps[i, j] = r["ratio"], r["p"]
        im = ax.imshow(np.log2(m), cmap="RdBu_r", vmin=-1.5, vmax=1.5, origin="upper")
        for i in range(len(TAUS)):
            for j in range(len(ETAS)):
                if np.isfinite(m[i, j]):
                    ax.text(j, i, "%.2f%s" % (m[i, j], "*" if ps[i, j] < 0.05 else ""), ha="center", va="center", fontsize=8)
        ax.set_xticks(range(len(ETAS)), ETAS)
        ax.set_yticks(range(len(TAUS)), TAUS)
        ax.set_xlabel("η")
        ax.set_ylabel("τe (s)")
        ax.set_title(title.replace(" (", "\n("), fontsize=9)
    cb = fig.colorbar(im, ax=axes[0].tolist(), shrink=0.85)
    cb.set_label("log2 replay / non-replay\n(blue: replay faster)", fontsize=8)
    return save(fig, name)


def engines_section(sweeps, validation):
    grids = {"fast": open_sweep(sweeps, "fig5_grid"), "default": open_sweep(sweeps, "fig5_grid_default")}
    bests = {"fast": open_sweep(sweeps, "best_1000"), "default": open_sweep(sweeps, "best_1000_default")}
    if not grids["default"]:
        return ["## Both engines\n", "The default engine's sweeps (`experiments/fig5_grid_default.ini`, "
                "`experiments/best_1000_default.ini`) have not been run.\n"], {}
    w = []
    w.append("## Both engines: every figure on the fast engine and on the design card's engine\n")
    w.append("The **fast engine** is the kinematic body on the published 10 ms loop; the **default engine** is the "
             "design card's: the ODE MiRo body, the continuous model with its event-located protocol, CVODE "
             "(rtol 1e-6). Reference preset. Each engine ran the same Fig. 5 grid (`experiments/fig5_grid.ini` and "
             "`experiments/fig5_grid_default.ini`: seed 5, 40 × 20) and the same best-case sweep "
             "(`experiments/best_1000.ini`, `experiments/best_1000_default.ini`: seed 6, paired, 1,000 × 30, of which "
             "Fig. 6 is the first 40), so experiment k starts from the same weights and poses on both. Fig. 2, "
             "Fig. 3 and the reported τe = 1 s comparison are the grid's cells (for the fast engine they also have "
             "their own sweeps, with other seeds, in the sections above). Times are the protocols' clocks: network "
             "iterations × 0.01 s (fast), robot seconds of exploration (default).\n")
    ge = {k: v for k, v in grids.items() if v}
    # Fig. 2 and the reported comparison
    w.append("**Fig. 2 and the reported comparison (τe = 1 s, η = 0.01)**\n")
    w.append("| engine | non-replay: trial 1 | trials to within 25 % of the asymptote | last-10 mean (median) | stuck | replay last-10 mean | ratio | p |\n|---|---|---|---|---|---|---|---|")
    for k, g in ge.items():
        c = grid_cell(g, "1", "0.01")
        if not c:
            continue
        f2 = fig2_row(g, c[1])
        r = compare(g, *c)
        w.append("| %s | %.1f s | %d | %.2f s (%.2f) | %d | %.2f s | %.2f | %.2g |" % (k, f2[0], f2[1], f2[2], f2[3], f2[4], r["ra"], r["ratio"], r["p"]))
    w.append("\nPublished: asymptote after about 5 trials; 6.92 s (replay) vs 6.21 s (non-replay), not significant.\n")
    # Fig. 3
    w.append("**Fig. 3 (τe = 0.04 s and 0.2 s across η): replay / non-replay last-10 ratio (p; stuck replay/non-replay)**\n")
    w.append("| τe | η | fast engine | default engine |\n|---|---|---|---|")
    for tau in ("0.04", "0.2"):
        for eta in ("0.01", "0.1", "1", "10"):
            cells = []
            for k in ("fast", "default"):
                g = grids.get(k)
                c = grid_cell(g, tau, eta) if g else None
                if not c:
                    cells.append("–")
                    continue
                r = compare(g, *c)
                cells.append("%.2f (p %.2g; %d/%d)" % (r["ratio"], r["p"], r["sa"], r["sb"]))
            w.append("| %s | %s | %s |" % (tau, eta, " | ".join(cells)))
    # Fig. 4
    w.append("")
    for k, sub in (("fast", "fig4"), ("default", "fig4_default")):
        d4 = os.path.join(sweeps, sub)
        mags = fig4_magnitudes(d4)
        if mags:
            w.append("- Fig. 4, %s (`%s`): summed population weight-change magnitude %.2f (non-replay) vs %.2f (replay)." % (
                k, "experiments/fig4.sh" + ("" if k == "fast" else " OUT default"), mags["no_replay"].sum(), mags["replay"].sum()))
    w.append("")
    # Fig. 5
    w.append("**Fig. 5: the grid on both engines** (replay / non-replay last-10 mean; * p < 0.05)\n")
    w.append("| τe \\ η | " + " | ".join(ETAS) + " |\n|---|---|---|---|---|---|")
    for tau in TAUS:
        cells = []
        for eta in ETAS:
            txt = []
            for k in ("fast", "default"):
                g = grids.get(k)
                c = grid_cell(g, tau, eta) if g else None
                if c:
                    r = compare(g, *c)
                    txt.append("%.2f%s" % (r["ratio"], "*" if r["p"] < 0.05 else ""))
                else:
                    txt.append("–")
            cells.append(" / ".join(txt))
        w.append("| %s | %s |" % (tau, " | ".join(cells)))
    w.append("\nEach cell: fast / default. Stuck experiments (replay + non-replay, all cells): %s.\n" % ", ".join(
        "%s %d" % (k, sum(compare(g, *grid_cell(g, t, e))["sa"] + compare(g, *grid_cell(g, t, e))["sb"]
                          for t in TAUS for e in ETAS if grid_cell(g, t, e))) for k, g in ge.items()))
    name = heatmaps([(lab, grids[k]) for k, lab in ENGINES if grids.get(k)], "engines_fig5_heatmap")
    w.append(figure_md(name, "Fig. 5 on both engines: replay / non-replay ratio of the last-10 means (reference preset, 40 × 20; * p < 0.05)"))
    # Fig. 6
    w.append("**Fig. 6: the best cases, first 40 experiments**\n")
    w.append("| engine | replay last-10 | non-replay last-10 | ratio | p (last-10) | replay significantly better, trials 19–30 | trials 1–18 | non-replay s.d. 13–18 / 19–30 |\n|---|---|---|---|---|---|---|---|")
    b40 = {}
    for k, sw in bests.items():
        if not sw:
            continue
        b = best_case(sw, 40)
        b40[k] = b
        w.append("| %s | %.2f s | %.2f s | %.2f | %.2g | %d of 12 | %d | %.1f / %.1f s |" % (
            k, b["ra"], b["nb"], b["ratio"], b["pl"], len(b["late"]), len(b["early"]), b["sd_early"], b["sd_late"]))
    # wall times
    w.append("\n**Wall time of the sweeps (2 threads, this 2-core machine)**\n")
    w.append("| sweep | engine | items | simulated | wall time | real-time factor |\n|---|---|---|---|---|---|")
    for k, g in list(grids.items()) + list(bests.items()):
        if g:
            nm = os.path.basename(g.dir)
            items = g.manifest.get("run", {}).get("items", 0)
            eng = "default" if nm.endswith("_default") else "fast"
            w.append("| %s | %s | %d | %.0f s | %.0f s (%.1f min) | %.0f× |" % (nm, eng, items, g.simulated(), g.wall(), g.wall() / 60, g.simulated() / g.wall()))
    w.append("\n(fig5_grid runs both presets; the others the reference preset only. A sweep's wall time is that of its "
             "own run: when `scripts/results.sh` runs alone it has the 2 cores to itself; sweeps run side by side share them, "
             "and the real-time factor falls accordingly — the README's speed table gives the uncontended speeds.)\n")
    claims = {k: claims_for(grids[k], bests.get(k)) for k in ("fast", "default") if grids.get(k)}
    w.append("**The paper's claims on each engine** (criteria as in the claims table below; grid seed 5, best cases seed 6)\n")
    w.append("| claim | fast engine | default engine |\n|---|---|---|")
    texts = [c[0] for c in claims.get("fast", claims.get("default", []))]
    for i, t in enumerate(texts):
        cells = []
        for k in ("fast", "default"):
            if k in claims and i < len(claims[k]):
                _, ok, ev = claims[k][i]
                cells.append("%s (%s)" % ("yes" if ok else "**no**", ev))
            else:
                cells.append("–")
        w.append("| %s | %s |" % (t, " | ".join(cells)))
    w.append("")
    w.extend(engine_reading(grids, b40, validation, sweeps))
    return w, claims


def fig4_magnitudes(d4):
    """Fig. 4's population weight-change magnitude per place cell, {"no_replay": array,
    "replay": array}, from a fig4.sh output directory; None when it is missing or unreadable."""
    try:
        w0 = np.loadtxt(os.path.join(d4, "weights0.csv"), delimiter=",")
        th = np.radians(5.0 * np.arange(72))
        out = {}
        for sub in ("no_replay", "replay"):
            dw = np.loadtxt(os.path.join(d4, sub, "weights_final.csv"), delimiter=",") - w0
            out[sub] = np.hypot((dw * np.cos(th)[:, None]).sum(0), (dw * np.sin(th)[:, None]).sum(0))
        return out
    except (OSError, ValueError):
        return None


def engine_reading(grids, b40, validation, sweeps):
    """Where a conclusion changes with the engine, and which part of the engine moves it."""
    w = ["**Where the engines disagree, and why.**\n"]
    f, d = grids.get("fast"), grids.get("default")
    if not (f and d):
        return w
    flips = []
    for tau in TAUS:
        for eta in ETAS:
            cf, cd = grid_cell(f, tau, eta), grid_cell(d, tau, eta)
            if not (cf and cd):
                continue
            rf, rd = compare(f, *cf), compare(d, *cd)
            sf = "helps" if rf["p"] < 0.05 and rf["ratio"] < 1 else ("hurts" if rf["p"] < 0.05 else "n.s.")
            sd_ = "helps" if rd["p"] < 0.05 and rd["ratio"] < 1 else ("hurts" if rd["p"] < 0.05 else "n.s.")
            if sf != sd_:
                flips.append("τe = %s, η = %s: fast %.2f (%s), default %.2f (%s)" % (tau, eta, rf["ratio"], sf, rd["ratio"], sd_))
    w.append("Grid cells whose verdict (replay significantly helps / hurts / no significant difference) differs "
             "between the engines: %s.\n" % ("; ".join(flips) if flips else "none"))
    # Attribution: body alone (sensitivity ode_body vs baseline, published loop) and integration /
    # clock model alone (validation fig6 kinematic + CVODE vs the published loop).
    sens = open_sweep(sweeps, "sensitivity")
    if sens:
        rows = []
        for tau, eta in (("0.2", "0.1"), ("1", "0.01"), ("5", "10")):
            r0 = sens_ratio(sens, "baseline", tau, eta)
            r1 = sens_ratio(sens, "ode_body", tau, eta)
            if r0 and r1:
                rows.append("τe = %s, η = %s: %.2f → %.2f" % (tau, eta, r0["ratio"], r1["ratio"]))
        if rows:
            w.append("- *Body alone* (ODE against kinematic body, both on the published loop; the sensitivity sweep, 100 × 20): %s.\n" % "; ".join(rows))
    if validation:
        e, c = open_sweep(validation, "fig6_euler"), open_sweep(validation, "fig6_cvode")
        if e and c:
            be, bc = best_case(e, 40), best_case(c, 40)
            w.append("- *Clock model and integration alone* (kinematic body: the published loop against the continuous model "
                     "on CVODE, best cases 40 × 30, `validation/fig6_engines.ini`): ratio %.2f → %.2f, replay significantly "
                     "better in %d → %d of trials 19–30.\n" % (be["ratio"], bc["ratio"], len(be["late"]), len(bc["late"])))
    if "fast" in b40 and "default" in b40:
        w.append("- *Both together* (best cases, first 40): ratio %.2f (fast) → %.2f (default).\n" % (b40["fast"]["ratio"], b40["default"]["ratio"]))
    return w


# ---------------------------------------------------------------------------------------------
# 2. The best cases at scale
NS = (40, 100, 300, 1000)


def scale_section(sweeps):
    w = ["## The best cases at scale: 1,000 paired experiments × 30 trials\n"]
    sws = [(k, open_sweep(sweeps, n)) for k, n in (("fast", "best_1000"), ("default", "best_1000_default"))]
    sws = [(k, s) for k, s in sws if s]
    if not sws:
        return w + ["Not run.\n"]
    w.append("Fig. 6's conditions (replay τe = 0.04 s, η = 1 against non-replay τe = 1 s, η = 0.01), reference preset, "
             "paired (experiment k of both conditions shares its initial weights and start poses). Per trial a Wilcoxon "
             "signed-rank test of the paired times, with Holm (family-wise error) and Benjamini–Hochberg (false "
             "discovery rate) corrections over the 30 trials. The single pre-specified test: the paired Wilcoxon "
             "test of the per-experiment means of the last 10 trials (21–30), with the ratio of means, the "
             "mean paired difference (replay − non-replay, s) and its bootstrap 95 % interval (9,999 paired "
             "resamples, percentile), and the matched-pairs rank-biserial correlation (−1: replay faster in every "
             "pair).\n")
    w.append("| engine | N | replay last-10 | non-replay last-10 | ratio | mean difference [95 % CI] | rank-biserial | p (last-10) | significant trials 19–30: raw / Holm / BH (replay better) | trials 1–18: raw / Holm / BH |\n|---|---|---|---|---|---|---|---|---|---|")
    curves = {}
    verdict = []
    for k, sw in sws:
        a, b = sw.find(**{"replay.enabled": "true"}), sw.find(**{"replay.enabled": "false"})
        ntot = min(sw.t[a].shape[0], sw.t[b].shape[0])  # the paired experiments both conditions finished
        planned = int(sw.manifest.get("experiments", ntot))
        if ntot < planned:
            w.append("*%s engine: %d of the planned %d paired experiments finished (the sweep was stopped for time; "
                     "`scripts/results.sh` runs all %d); N = %d below is what finished.*\n" % (k, ntot, planned, planned, ntot))
        curves[k] = []
        for n in sorted({n for n in NS if n <= ntot} | {ntot}):
            ta, tb = sw.t[a][:n], sw.t[b][:n]
            p = per_trial_p(ta, tb)
            better = results.trial_means(ta) < results.trial_means(tb)
            sets = {}
            for lab, q in (("raw", p), ("holm", holm(p)), ("bh", bh(p))):
                sig = (q < 0.05) & better
                sets[lab] = ([i + 1 for i in range(len(q)) if sig[i] and i + 1 >= 19], [i + 1 for i in range(len(q)) if sig[i] and i + 1 < 19])
            la, lb, pl, (lo, hi), rb = last10_test(ta, tb)
            curves[k].append((n, pl, [len(sets[x][0]) for x in ("raw", "holm", "bh")], p))
            ra, rb_ = results.mean(la), results.mean(lb)
            w.append("| %s | %d | %.2f s | %.2f s | %.3f | %.2f s [%.2f, %.2f] | %.2f | %.2g | %d / %d / %d | %d / %d / %d |" % (
                k, n, ra, rb_, ra / rb_, (la - lb).mean(), lo, hi, rb, pl,
                len(sets["raw"][0]), len(sets["holm"][0]), len(sets["bh"][0]),
                len(sets["raw"][1]), len(sets["holm"][1]), len(sets["bh"][1])))
            if n == ntot:
                verdict.append((k, n, ra / rb_, (la - lb).mean(), lo, hi, pl, sets, p))
        # 25 disjoint blocks of 40: how often does a 40-experiment study see >= 8 of 12?
        if ntot >= 80:
            counts = []
            for s0 in range(0, ntot - 39, 40):
                pb = per_trial_p(sw.t[a][s0:s0 + 40], sw.t[b][s0:s0 + 40])
                bb = results.trial_means(sw.t[a][s0:s0 + 40]) < results.trial_means(sw.t[b][s0:s0 + 40])
                counts.append(sum(1 for i in range(18, 30) if pb[i] < 0.05 and bb[i]))
            curves[k + "_blocks"] = counts
    w.append("")
    for k, n, ratio, diff, lo, hi, pl, sets, p in verdict:
        raw, hl, b_ = sets["raw"], sets["holm"], sets["bh"]
        blocks = curves.get(k + "_blocks", [])
        w.append("- **%s engine, N = %d.** Pre-specified test: replay's last-10 mean is %.1f %% %s (difference %.2f s, "
                 "95 %% CI [%.2f, %.2f]), p = %.2g. Per trial, replay is significantly better (Holm) in trials %s; "
                 "with BH in %s. In disjoint blocks of 40 experiments (the paper's size) the number of significant late "
                 "trials (uncorrected, replay better) was %s (median %s; %d of %d blocks reach the published 8 of 12)." % (
                     k, n, abs(1 - ratio) * 100, "shorter" if ratio < 1 else "longer", diff, lo, hi, pl,
                     fmt_trials(hl[1] + hl[0]), fmt_trials(b_[1] + b_[0]),
                     ", ".join(map(str, blocks)) if blocks else "–", ("%g" % np.median(blocks)) if blocks else "–",
                     sum(1 for c in blocks if c >= 8), len(blocks)))
    w.append("")
    w.extend(scale_verdict(verdict))
    name = pvalue_plot(curves)
    w.append(figure_md(name, "Significance against the number of experiments: left, p of the pre-specified last-10 test; "
                             "right, significant trials among 19–30 (raw, Holm, BH), first N of the 1,000 paired experiments"))
    name = per_trial_plot(sws)
    w.append(figure_md(name, "Per-trial p-values over all the paired experiments (Wilcoxon, Holm-adjusted) and mean times, both engines"))
    return w


# ---------------------------------------------------------------------------------------------
# 2b. The reported "no difference" comparison at scale
def tau1_scale_section(sweeps):
    """tau_e = 1 s, eta = 0.01 with and without replay, 1,000 paired experiments (tau1_1000)."""
    w = ["## τe = 1 s, η = 0.01 at scale: 1,000 paired experiments × 20 trials\n"]
    sw = open_sweep(sweeps, "tau1_1000")
    if not sw:
        return w + ["Not run (`experiments/tau1_1000.ini`).\n"]
    a, b = sw.find(**{"replay.enabled": "true"}), sw.find(**{"replay.enabled": "false"})
    n = min(sw.t[a].shape[0], sw.t[b].shape[0])
    la, lb, pl, (lo, hi), rb = last10_test(sw.t[a][:n], sw.t[b][:n])
    w.append("The paper reports no significant difference between replay and no replay at τe = 1 s, η = 0.01 "
             "(6.92 s with, 6.21 s without). At 40 experiments our verdict depended on the seed and the engine "
             "(above). `experiments/tau1_1000.ini`: fast engine, reference preset, seed 5, paired (experiment k of "
             "both conditions shares its initial weights and start poses; the grid's conditions do not), 1,000 × 20. "
             "Same tests as the best cases at scale.\n")
    w.append("| N | replay last-10 | non-replay last-10 | ratio | mean difference [95 % CI] | rank-biserial | p (last-10) | stuck (replay / non-replay) |\n"
             "|---|---|---|---|---|---|---|---|")
    ra, rb_ = results.mean(la), results.mean(lb)
    w.append("| %d | %.2f s | %.2f s | %.3f | %.2f s [%.2f, %.2f] | %.2f | %.2g | %d / %d |" % (
        n, ra, rb_, ra / rb_, (la - lb).mean(), lo, hi, rb, pl,
        stuck(sw.out[a][:n]), stuck(sw.out[b][:n])))
    ratios, ps = [], []
    for s0 in range(0, n - 39, 40):
        xa, xb = la[s0:s0 + 40], lb[s0:s0 + 40]
        ratios.append(results.mean(xa) / results.mean(xb))
        ps.append(wilcoxon(xa, xb))
    ratios, ps = np.array(ratios), np.array(ps)
    w.append("")
    if len(ps):
        w.append("In %d disjoint paired blocks of 40 experiments (the paper's size) the ratio ranged %.2f–%.2f "
                 "(median %.2f), and replay was significantly better (p < 0.05) in %d of them, significantly worse in %d.\n" % (
                     len(ps), ratios.min(), ratios.max(), np.median(ratios), int(((ps < 0.05) & (ratios < 1)).sum()),
                     int(((ps < 0.05) & (ratios > 1)).sum())))
    holds = not (pl < 0.05)
    w.append("**Does \"no difference at τe = 1 s, η = 0.01\" hold (fast engine)?** %s\n" % (
        "**It holds**: p = %.2g at N = %d." % (pl, n) if holds else
        "**No.** Replay is %.1f %% %s over the last 10 trials (p = %.2g at N = %d). The effect is small, so unpaired "
        "40-experiment comparisons like the grid's often miss it; paired ones of the same size find it most of the time."
        % (abs(1 - ra / rb_) * 100, "faster" if ra < rb_ else "slower", pl, n)))
    return w


def fmt_trials(ks):
    ks = sorted(ks)
    return ", ".join(map(str, ks)) if ks else "none"


def scale_verdict(verdict):
    w = []
    for k, n, ratio, diff, lo, hi, pl, sets, p in verdict:
        late_h, early_h = sets["holm"]
        holds = len(late_h) >= 6 and not early_h
        w.append("**Does the best-case claim hold (%s engine)?** The claim is: replay significantly better in most of "
                 "trials 19–30 and in none of 1–18. At N = %d with Holm's correction: %d of 12 late trials and %d early "
                 "ones (%s). %s\n" % (
                     k, n, len(late_h), len(early_h), fmt_trials(early_h + late_h),
                     "**It holds.**" if holds else
                     ("**It does not hold as stated**: replay's advantage %s, but it is %s rather than confined to the late trials."
                      % ("is real (the last-10 test)" if pl < 0.05 and ratio < 1 else "is not significant in the last-10 test",
                         "present early too" if early_h else "small")
                      if (early_h or len(late_h) < 6) else "")))
    return w


def pvalue_plot(curves):
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    for k, rows in curves.items():
        if k.endswith("_blocks") or not rows:
            continue
        ns = [r[0] for r in rows]
        ax[0].plot(ns, [max(r[1], 1e-300) for r in rows], "o-", label=k + " engine")
        for j, (lab, ls) in enumerate((("raw", "-"), ("Holm", "--"), ("BH", ":"))):
            ax[1].plot(ns, [r[2][j] for r in rows], ls, marker="o", label="%s, %s" % (k, lab))
    ax[0].axhline(0.05, color="grey", lw=1)
    ax[0].set_xscale("log")
    ax[0].set_yscale("log")
    ax[0].set_xlabel("experiments N")
    ax[0].set_ylabel("p, last-10 test")
    ax[0].legend(fontsize=8)
    ax[1].axhline(8, color="grey", lw=1, ls=":")
    ax[1].text(1000, 8.2, "published: 8 of 12", fontsize=8, color="grey", ha="right")
    ax[1].set_xscale("log")
    ax[1].set_ylim(-0.3, 12.3)
    ax[1].set_xlabel("experiments N")
    ax[1].set_ylabel("significant trials among 19–30")
    ax[1].legend(fontsize=7, loc="upper left")
    return save(fig, "scale_significance_vs_n")


def per_trial_plot(sws):
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    for k, sw in sws:
        a, b = sw.find(**{"replay.enabled": "true"}), sw.find(**{"replay.enabled": "false"})
        n = min(sw.t[a].shape[0], sw.t[b].shape[0])
        ta, tb = sw.t[a][:n], sw.t[b][:n]
        p = holm(per_trial_p(ta, tb))
        x = np.arange(1, ta.shape[1] + 1)
        ax[0].semilogy(x, np.maximum(p, 1e-300), "o-", ms=3, label="%s engine (N = %d)" % (k, n))
        l1, = ax[1].plot(x, results.trial_means(ta), lw=2, label="%s, replay" % k)
        ax[1].plot(x, results.trial_means(tb), lw=2, ls="--", color=l1.get_color(), label="%s, non-replay" % k)
    ax[0].axhline(0.05, color="grey", lw=1)
    ax[0].axvspan(18.5, 30.5, color="grey", alpha=0.1)
    ax[0].set_xlabel("trial")
    ax[0].set_ylabel("Holm-adjusted p")
    ax[0].legend(fontsize=8)
    ax[1].set_xlabel("trial")
    ax[1].set_ylabel("mean time to goal (s)")
    ax[1].legend(fontsize=7)
    return save(fig, "scale_per_trial")


# ---------------------------------------------------------------------------------------------
# 3. Text vs code, switch by switch
CASE_LABEL = {"best": "τe = 0.04 s, η = 1", "tau1": "τe = 1 s, η = 0.01"}


def ablation_rows(sw):
    """{variant: {case: compare(...)}} from conditions named <preset>__<variant>__<case>__<replay|no_replay>."""
    rows = {}
    for c in sw.t:
        parts = c.split("__")
        if len(parts) != 4 or parts[3] != "replay":
            continue
        b = "__".join(parts[:3] + ["no_replay"])
        if b in sw.t:
            rows.setdefault(parts[1], {})[parts[2]] = compare(sw, c, b)
    return rows


def published_like(case):
    """The published behaviour: best case replay clearly better (ratio < 0.8, p < 0.05); tau1 no
    significant difference (p > 0.05) or a ratio within 0.85-1.15."""
    best, tau1 = case.get("best"), case.get("tau1")
    if not best or not tau1:
        return False
    return best["ratio"] < 0.8 and best["p"] < 0.05 and (tau1["p"] > 0.05 or 0.85 <= tau1["ratio"] <= 1.15)


def ablation_section(sweeps):
    w = ["## Text vs code, switch by switch\n"]
    sws = [(frm, open_sweep(sweeps, "ablation_from_" + frm)) for frm in ("paper", "reference")]
    sws = [(f, s) for f, s in sws if s]
    if not sws:
        return w + ["Not run.\n"]
    w.append("Each difference between the paper's text and the published code (docs/model.md §N2 and the deviations "
             "table; each is a switch) flipped one at a time: from the `paper` preset towards `reference` "
             "(`experiments/ablation_from_paper.ini`) and from `reference` towards `paper` "
             "(`experiments/ablation_from_reference.ini`); both written by `experiments/make_studies.py`. Fast "
             "engine (kinematic body; Euler dt = 0.01 s: plain Euler of the continuous model, or the published loop "
             "where the switch `published_loop` says so), 40 paired experiments × 20 trials per condition. Cells: "
             "replay / non-replay ratio of the last-10 means (paired Wilcoxon p) and stuck experiments "
             "(replay / non-replay). **Published behaviour** = replay clearly better at τe = 0.04 s, η = 1 (ratio < 0.8, "
             "p < 0.05; published 0.51) and no significant difference at τe = 1 s, η = 0.01 (p > 0.05 or ratio "
             "0.85–1.15; published 1.11).\n")
    w.append("`published_loop` moves the network onto the published stepper and the reference protocol (with it the frozen "
             "wall procedure, the only one the published loop has; from `reference` the wall procedure cannot be flipped "
             "alone). `random_walk` is §N2 row 7 (both its parameters).\n")
    allrows = {}
    for frm, sw in sws:
        rows = ablation_rows(sw)
        allrows[frm] = rows
        w.append("**From `%s`**\n" % frm)
        w.append("| switch flipped | %s | %s | published behaviour? |\n|---|---|---|---|" % (CASE_LABEL["best"], CASE_LABEL["tau1"]))
        singles = sorted(v for v in rows if v != "none" and "+" not in v)
        combos = sorted((v for v in rows if "+" in v), key=lambda v: (v.count("+"), v))
        for v in ["none"] + singles + combos:
            cells = []
            for case in ("best", "tau1"):
                r = rows[v].get(case)
                cells.append("%.2f (p %.2g; %d/%d)" % (r["ratio"], r["p"], r["sa"], r["sb"]) if r else "–")
            name = "none (the preset)" if v == "none" else (v.replace("+", " + ") + " (together)" if "+" in v else v)
            w.append("| %s | %s | %s |" % (name, " | ".join(cells), "yes" if published_like(rows[v]) else "no"))
        w.append("")
    w.extend(ablation_reading(allrows, sweeps))
    name = ablation_plot(allrows)
    w.append(figure_md(name, "Switch ablation: replay / non-replay ratio per switch flipped (bars), for both cases; the "
                             "dashed lines are the unflipped preset, the grey band the published behaviour"))
    return w


def ablation_reading(allrows, sweeps):
    w = []
    p = allrows.get("paper", {})
    r = allrows.get("reference", {})
    if r:
        broken = sorted(v for v in r if v != "none" and not published_like(r[v]))
        w.append("- From `reference`: flipping one switch alone to the paper's text loses the published behaviour for: %s; "
                 "the other switches keep it.\n" % (", ".join(broken) or "none"))
    if p:
        base = p.get("none", {}).get("best")
        single = [v for v in p if v != "none" and "+" not in v and published_like(p[v])]
        gains = sorted((p[v]["best"]["ratio"], v) for v in p if v != "none" and "+" not in v and "best" in p[v])
        w.append("- From `paper` (best-case ratio %.2f, τe = 1 s ratio %.2f): switches that alone restore the published "
                 "behaviour: %s. The largest single improvements of the best-case ratio: %s.\n" % (
                     base["ratio"] if base else float("nan"), p.get("none", {}).get("tau1", {}).get("ratio", float("nan")),
                     ", ".join(single) or "none", ", ".join("%s %.2f" % (v, x) for x, v in gains[:3])))
        combos = [v for v in p if "+" in v]
        good = sorted((v for v in combos + single if published_like(p[v])), key=lambda v: (v.count("+"), v))
        if combos:
            if good:
                k = good[0].count("+") + 1
                smallest = [v for v in good if v.count("+") + 1 == k]
                tried = [v for v in p if v != "none"]
                subsets = [v for v in tried if v.count("+") + 1 < k and set(v.split("+")) <= set(smallest[0].split("+"))]
                w.append("- **The smallest set of switches that restores the published behaviour** (of the sets tried): %s "
                         "(%d switches). %s\n" % (
                             " or ".join("{" + v.replace("+", ", ") + "}" for v in smallest), k,
                             ("None of its subsets tried does (%s)." % ", ".join("{" + v.replace("+", ", ") + "}" for v in subsets))
                             if subsets and not any(published_like(p[v]) for v in subsets) else ""))
            else:
                w.append("- None of the sets of switches tried together restores the published behaviour.\n")
    return w


def ablation_plot(allrows):
    frms = [f for f in ("paper", "reference") if f in allrows]
    fig, axes = plt.subplots(len(frms), 1, figsize=(10, 3.4 * len(frms)), squeeze=False)
    for ax, frm in zip(axes[:, 0], frms):
        rows = allrows[frm]
        vs = [v for v in sorted(rows) if v != "none"]
        x = np.arange(len(vs))
        for j, (case, col) in enumerate((("best", "C0"), ("tau1", "C1"))):
            vals = [rows[v].get(case, {}).get("ratio", np.nan) for v in vs]
            ax.bar(x + (j - 0.5) * 0.38, vals, 0.38, color=col, label=CASE_LABEL[case])
            if "none" in rows and case in rows["none"]:
                ax.axhline(rows["none"][case]["ratio"], color=col, ls="--", lw=1)
        ax.axhspan(0.85, 1.15, color="grey", alpha=0.12)
        ax.axhline(0.8, color="C0", ls=":", lw=1)
        ax.set_xticks(x, vs, rotation=35, ha="right", fontsize=8)
        ax.set_yscale("log")
        ax.set_ylabel("replay / non-replay")
        ax.set_title("from `%s`, one switch flipped towards `%s`" % (frm, "reference" if frm == "paper" else "paper"), fontsize=9)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return save(fig, "ablation_switches")


# ---------------------------------------------------------------------------------------------
# 4. The residual differences
CELLS_A = (("0.2", "0.1"), ("0.2", "1"), ("0.2", "10"), ("1", "0.01"))
CELLS_B = (("1", "1"), ("1", "10"), ("5", "1"), ("5", "10"))
MECH_TEXT = {
    "baseline": "baseline: kinematic body, 0.01 s of robot time per iteration",
    "clock_0p015": "robot time per iteration 0.015 s (decisions every 50 iterations)",
    "clock_0p015_robot_decisions": "robot time per iteration 0.015 s, decisions every 0.5 s of robot time",
    "driving_at_goal": "the robot keeps driving through the 2 s reward period",
    "wall_sonar_0p1": "wall procedure: sonar threshold 0.1 m instead of 0.03 m",
    "wall_turn_90deg": "wall procedure: turn of about 90° instead of 180° (wall.turn_until 1.75 s)",
    "ode_body": "ODE body (footprint disc) instead of the kinematic one",
    "ode_body_box_contact": "ODE body, the chassis box meets the wall",
}


def sens_ratio(sw, mech, tau, eta, n=None):
    tag = "tau%s_eta%s" % (tau.replace(".", "p"), eta.replace(".", "p"))
    a, b = "reference__%s__%s__replay" % (mech, tag), "reference__%s__%s__no_replay" % (mech, tag)
    if sw and a in sw.t and b in sw.t:
        return compare(sw, a, b, n)
    return None


def sensitivity_section(sweeps):
    w = ["## The residual differences from the authors' grid: a sensitivity study\n"]
    sw = open_sweep(sweeps, "sensitivity")
    if not sw:
        return w + ["Not run.\n"]
    w.append("Two differences from the authors' Gazebo grid remain: (a) at τe = 0.2 s with η ≥ 0.1, and at τe = 1 s with "
             "η = 0.01, the authors' non-replay model comes within 10–35 % of replay or beats it (ratios ≈ 0.65–1.1), "
             "while ours shows replay helping by 12–50 %; (b) at large τe with large η the authors' robots time out "
             "several times more often than ours. `experiments/sensitivity.ini` (written by "
             "`experiments/make_studies.py`) measures each mechanism that could explain them on the affected cells: "
             "reference preset on the published 10 ms loop, 100 paired experiments × 20 trials per condition (the box "
             "contact: `experiments/sensitivity_box.ini`, 40, on the cells of (b) only: a pinned ODE robot is slow to "
             "simulate).\n")
    mechs = [m for m in MECH_TEXT if sens_ratio(sw, m, *CELLS_A[0])]
    w.append("**(a) replay / non-replay ratio of the last-10 means** (the authors' are closer to 1; * p < 0.05)\n")
    w.append("| mechanism | " + " | ".join("τe %s, η %s" % c for c in CELLS_A) + " | mean shift towards 1 |\n|---|" + "---|" * (len(CELLS_A) + 1))
    base = {c: sens_ratio(sw, "baseline", *c) for c in CELLS_A + CELLS_B}
    shifts = {}
    for m in mechs:
        cells, sh = [], []
        for c in CELLS_A:
            r = sens_ratio(sw, m, *c)
            cells.append("%.2f%s" % (r["ratio"], "*" if r["p"] < 0.05 else ""))
            sh.append(abs(1 - base[c]["ratio"]) - abs(1 - r["ratio"]))
        shifts[m] = float(np.mean(sh))
        w.append("| %s | %s | %s |" % (MECH_TEXT[m], " | ".join(cells), "–" if m == "baseline" else "%+.3f" % shifts[m]))
    w.append("\n**(b) fraction of trials timed out, replay / non-replay** (the authors' are several times higher)\n")
    w.append("| mechanism | " + " | ".join("τe %s, η %s" % c for c in CELLS_B) + " | mean factor over baseline |\n|---|" + "---|" * (len(CELLS_B) + 1))
    factors = {}
    for m in mechs:
        cells, fs = [], []
        for c in CELLS_B:
            r = sens_ratio(sw, m, *c)
            cells.append("%.1f %% / %.1f %%" % (100 * r["toa"], 100 * r["tob"]))
            b0 = base[c]["toa"] + base[c]["tob"]
            fs.append((r["toa"] + r["tob"]) / b0 if b0 > 0 else np.nan)
        factors[m] = float(np.nanmean(fs)) if np.any(np.isfinite(fs)) else float("nan")
        w.append("| %s | %s | %s |" % (MECH_TEXT[m], " | ".join(cells), "–" if m == "baseline" else "%.2f×" % factors[m]))
    box = open_sweep(sweeps, "sensitivity_box")
    if box and sens_ratio(box, "ode_body_box_contact", *CELLS_B[0]):
        nb = sens_ratio(box, "ode_body_box_contact", *CELLS_B[0])["n"]
        for ref in ("ode_body", "baseline"):
            cells, fs = [], []
            for c in CELLS_B:
                r, r0 = sens_ratio(box, "ode_body_box_contact", *c), sens_ratio(sw, ref, *c, n=nb)
                cells.append("%.1f %% / %.1f %%" % (100 * r["toa"], 100 * r["tob"]))
                b0 = r0["toa"] + r0["tob"]
                fs.append((r["toa"] + r["tob"]) / b0 if b0 > 0 else np.nan)
            factors["box_vs_" + ref] = float(np.nanmean(fs)) if np.any(np.isfinite(fs)) else float("nan")
            if ref == "ode_body":
                w.append("| %s (`sensitivity_box.ini`, %d experiments) | %s | %.2f× the ODE disc's first %d, %.2f× the baseline's |" % (
                    MECH_TEXT["ode_body_box_contact"], nb, " | ".join(cells), factors["box_vs_ode_body"], nb, float("nan")))
        w[-1] = w[-1].replace("nan×", "%.2f×" % factors["box_vs_baseline"])
    w.append("")
    w.extend(sensitivity_reading(sw, mechs, shifts, factors, base))
    name = sensitivity_plot(sw, mechs)
    w.append(figure_md(name, "Sensitivity: (a) ratios on the affected cells, (b) timeout fractions, per mechanism"))
    return w


def sensitivity_reading(sw, mechs, shifts, factors, base):
    w = []
    if "driving_at_goal" in mechs:
        w.append("- **The noise yardstick.** Driving on through the reward period leaves the network unchanged by construction "
                 "(the published update order reads no pose then; `Sensitivity.DrivingThroughTheRewardPeriodMovesTheRobotButNotTheNetwork` "
                 "checks it to the bit), but each condition of a sweep draws its own decision noise, so this row differs from "
                 "the baseline only by that noise: a mean shift of %+.3f in (a) (single cells move by up to %.2f) and "
                 "%.2f× the timeouts in (b). Effects of that size are noise.\n" % (
                     shifts["driving_at_goal"],
                     max(abs(sens_ratio(sw, "driving_at_goal", *c)["ratio"] - base[c]["ratio"]) for c in CELLS_A),
                     factors["driving_at_goal"]))
    noise_a = abs(shifts.get("driving_at_goal", 0.0))
    noise_b = abs(np.log(factors.get("driving_at_goal", 1.0))) if np.isfinite(factors.get("driving_at_goal", 1.0)) else 0.0
    towards = [m for m in mechs if m not in ("baseline", "driving_at_goal") and shifts[m] > max(0.03, 3 * noise_a)]
    more_to = [m for m in mechs if m not in ("baseline", "driving_at_goal") and np.isfinite(factors[m])
               and np.log(factors[m]) > max(np.log(1.5), 3 * noise_b)]
    w.append("- (a) Mechanisms that move the ratios towards the authors' (towards 1) by more than three times the noise "
             "(and at least 0.03): %s.\n" % (", ".join("%s (%+.2f)" % (m, shifts[m]) for m in towards) or "**none**"))
    w.append("- (b) Mechanisms that raise the timeouts by more than 1.5× (and three times the noise): %s.\n" % (
        ", ".join("%s (%.1f×)" % (m, factors[m]) for m in more_to) or "**none**"))
    if "box_vs_ode_body" in factors:
        w.append("- (b) The chassis box at the wall instead of the disc: %.1f× the timeouts of the ODE disc body and %.1f× the "
                 "kinematic baseline's on the same experiments.\n" % (factors["box_vs_ode_body"], factors["box_vs_baseline"]))
    return w


def sensitivity_plot(sw, mechs):
    fig, ax = plt.subplots(1, 2, figsize=(11, 3.8))
    xa = np.arange(len(CELLS_A))
    xb = np.arange(len(CELLS_B))
    width = 0.8 / max(1, len(mechs))
    for i, m in enumerate(mechs):
        ax[0].bar(xa + (i - len(mechs) / 2) * width, [sens_ratio(sw, m, *c)["ratio"] for c in CELLS_A], width, label=m)
        ax[1].bar(xb + (i - len(mechs) / 2) * width, [sens_ratio(sw, m, *c)["tob"] + sens_ratio(sw, m, *c)["toa"] for c in CELLS_B],
                  width, label=m)
    ax[0].axhline(1, color="grey", lw=1)
    ax[0].set_xticks(xa, ["τe %s η %s" % c for c in CELLS_A], fontsize=8)
    ax[0].set_ylabel("replay / non-replay (a)")
    ax[1].set_xticks(xb, ["τe %s η %s" % c for c in CELLS_B], fontsize=8)
    ax[1].set_ylabel("timeout fraction, replay + non-replay (b)")
    ax[1].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return save(fig, "sensitivity")


# ---------------------------------------------------------------------------------------------
def sections(sweeps, validation=None):
    """-> (markdown lines, {engine: claims}) for report.py."""
    eng, claims = engines_section(sweeps, validation)
    out = eng + scale_section(sweeps) + tau1_scale_section(sweeps) + ablation_section(sweeps) + sensitivity_section(sweeps)
    return out, claims


if __name__ == "__main__":
    if len(sys.argv) < 2:
        print(__doc__)
        sys.exit(2)
    lines, _ = sections(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else None)
    print("\n".join(lines))
