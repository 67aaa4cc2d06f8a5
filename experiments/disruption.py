#!/usr/bin/python3
"""The replay-disruption section of docs/results.md (new; beyond the paper).

usage: disruption.py SWEEPS_DIR  -> prints the markdown; figures into docs/figures/disruption_*.png
(experiments/report.py calls section(); this entry point is for a quick look.)

The sweeps (configs in experiments/, run by scripts/results.sh): disruption_best (replay tau_e =
0.04 s, eta = 1, 30 trials, fast engine), disruption_tau02 (tau_e = 0.2 s, eta = 0.1, 20 trials,
fast engine) and disruption_best_default (the best case on the default engine). Each has the
replay model with every goal visit's replay blocked with probability p (replay.disruption,
docs/model.md) at p = 0, 0.25, 0.5, 0.75, 1 and the non-replay model at the same tau_e and eta,
paired (experiment k has the same initial weights, start poses and disruption uniforms in every
condition).

Per experiment, two numbers: the last-10 mean time to goal (revreplay.results.last10: how well it
has learnt) and the mean over all trials (how fast: the area under its learning curve). Then
- the trend across p: Page's L test for an increasing trend over the ordered p on the paired
  experiments (scipy.stats.page_trend_test; each experiment a block), and Kendall's tau of p
  against the per-experiment values (all experiments pooled, a descriptive slope sign);
- where each p sits between replay (p = 0) and no replay: the fraction of the replay benefit
  kept, f(p) = (mean_noreplay - mean_p) / (mean_noreplay - mean_p0) (1: all of it, 0: none),
  with a paired percentile bootstrap 95 % interval over experiments (seed 14, 9999 resamples, as
  revreplay.results.bootstrap_ci);
- paired Wilcoxon tests of each p against p = 0 and against no replay, Holm-corrected over the
  family of those nine tests per measure, with the matched-pairs rank-biserial correlation
  (negative: the first condition faster) and the ratio of means.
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
from revreplay.results import Sweep, holm, last10, rank_biserial, wilcoxon  # noqa: E402
from science import figure_md, open_sweep, save  # noqa: E402  (the reports' one way to show and save a figure, to open a sweep)

SWEEPS = (("disruption_best", "best case, fast engine (kinematic body, published 10 ms loop)"),
          ("disruption_tau02", "second learning case, fast engine (kinematic body, published 10 ms loop)"),
          ("disruption_best_default", "best case, default engine (ODE body, continuous model, CVODE)"))
ALPHA = 0.05


# ---------------------------------------------------------------------------------------------
# Data
def cap(text):
    return text[:1].upper() + text[1:]


def conditions(sw):
    """(the replay conditions as [(p, condition)] by increasing p, the non-replay condition), from
    each condition's resolved configuration (not from its name)."""
    rep, none = [], None
    for c in sw.conditions:
        cfg = sw.config(c)
        if results.same(cfg.get("replay.enabled"), True) and cfg.get("replay.mechanism", "reverse") != "none":
            rep.append((float(cfg.get("replay.disruption", 0)), c))
        else:
            none = c
    rep.sort()
    return rep, none


def all_mean(t):
    """Per experiment, the mean time to goal over all its trials."""
    t = np.asarray(t, dtype=float)
    return t.mean(axis=1)


MEASURES = (("last-10 mean", last10), ("mean over all trials", all_mean))


def disrupted_fraction(sw, c):
    """The fraction of goal visits whose replay was disrupted (trials_all.csv's replays_disrupted
    over the goal visits), or nan without the column."""
    g = sw.frame[sw.frame["condition"] == c]
    if "replays_disrupted" not in g.columns:
        return float("nan")
    visits = int((g["timed_out"] == 0).sum())
    return float(g["replays_disrupted"].sum()) / visits if visits else float("nan")


# ---------------------------------------------------------------------------------------------
# Statistics
def page_trend(blocks):
    """Page's L test for values increasing with the columns' order (rows: paired experiments);
    (L, p). Ties within a row get mid-ranks."""
    from scipy import stats

    r = stats.page_trend_test(np.asarray(blocks, float), predicted_ranks=list(range(1, np.asarray(blocks).shape[1] + 1)))
    return float(r.statistic), float(r.pvalue)


def kendall(ps, blocks):
    """Kendall's tau (tau-b) of p against the per-experiment values, every experiment pooled; (tau, p)."""
    from scipy import stats

    blocks = np.asarray(blocks, float)
    x = np.repeat(np.asarray(ps, float)[None, :], blocks.shape[0], axis=0).ravel()
    r = stats.kendalltau(x, blocks.ravel())
    return float(r.statistic if hasattr(r, "statistic") else r.correlation), float(r.pvalue)


def benefit_fraction(xp, x0, xn):
    """The fraction of the replay benefit kept at p: (mean no-replay - mean p) / (mean no-replay - mean p0)."""
    d = np.mean(xn) - np.mean(x0)
    return float((np.mean(xn) - np.mean(xp)) / d) if d != 0 else float("nan")


def benefit_ci(xp, x0, xn, seed=14, n=9999):
    """Paired percentile bootstrap 95 % interval of benefit_fraction (experiments resampled)."""
    return results.resample_ci((np.asarray(xp, float), np.asarray(x0, float), np.asarray(xn, float)), benefit_fraction,
                               seed=seed, n=n)


def mean_ci(x, seed=14, n=9999):
    """Percentile bootstrap 95 % interval of the mean of x."""
    return results.resample_ci((np.asarray(x, float),), np.mean, paired=False, seed=seed, n=n)


def analyse(sw, n_boot=9999):
    """Every number of one sweep's part of the section, as a dict."""
    rep, none = conditions(sw)
    ps = [p for p, _ in rep]
    out = {"ps": ps, "none": none, "conds": [c for _, c in rep], "n": int(sw.t[rep[0][1]].shape[0]),
           "trials": int(sw.t[rep[0][1]].shape[1]), "measures": {}, "wall": sw.wall(),
           "disrupted": [disrupted_fraction(sw, c) for _, c in rep],
           "stuck": [results.stuck(sw.out[c]) for _, c in rep] + [results.stuck(sw.out[none])]}
    for name, f in MEASURES:
        xs = [f(sw.t[c]) for _, c in rep]
        xn = f(sw.t[none])
        x0 = xs[0]
        L, pL = page_trend(np.column_stack(xs))
        tau, ptau = kendall(ps, np.column_stack(xs))
        raw = [wilcoxon(x, x0) for x in xs[1:]] + [wilcoxon(x, xn) for x in xs]
        adj = holm(np.array(raw))
        rows = []
        for k, (p, c) in enumerate(rep):
            x = xs[k]
            row = {"p": p, "mean": results.mean(x), "median": results.median(x), "ci": mean_ci(x, n=n_boot),
                   "ratio_p0": results.mean(x) / results.mean(x0), "ratio_none": results.mean(x) / results.mean(xn),
                   "frac": benefit_fraction(x, x0, xn), "frac_ci": benefit_ci(x, x0, xn, n=n_boot) if k else (1.0, 1.0),
                   "p_vs_p0": raw[k - 1] if k else float("nan"), "p_vs_p0_holm": adj[k - 1] if k else float("nan"),
                   "r_vs_p0": rank_biserial(x, x0) if k else float("nan"),
                   "p_vs_none": raw[len(xs) - 1 + k], "p_vs_none_holm": adj[len(xs) - 1 + k], "r_vs_none": rank_biserial(x, xn)}
            rows.append(row)
        means = [r["mean"] for r in rows]
        out["measures"][name] = {
            "rows": rows, "none_mean": results.mean(xn), "none_median": results.median(xn), "none_ci": mean_ci(xn, n=n_boot),
            "page": (L, pL), "kendall": (tau, ptau),
            "monotone_means": bool(all(b >= a for a, b in zip(means, means[1:]))),
            "gap_p": wilcoxon(x0, xn), "gap_r": rank_biserial(x0, xn)}
    # Does the model learn at all without replay (and at p = 1)? Trial 1 against the last-10 mean,
    # paired per experiment.
    out["learns"] = {}
    for key, c in (("none", none), ("p0", rep[0][1]), ("p1", rep[-1][1])):
        t = np.asarray(sw.t[c], float)
        l10 = last10(t)
        out["learns"][key] = {"first": results.mean(t[:, 0]), "last10": results.mean(l10), "p": wilcoxon(t[:, 0], l10),
                              "r": rank_biserial(l10, t[:, 0])}
    out["curves"] = {p: results.trial_means(sw.t[c]) for p, c in rep}
    out["curves"]["none"] = results.trial_means(sw.t[none])
    return out


# ---------------------------------------------------------------------------------------------
# Words
def fmt_p(p):
    if p != p:
        return "–"
    return "< 1e-300" if p == 0 else ("%.2g" % p)


def verdict(a, name):
    """One sentence: is this measure monotone in p, and where do the intermediate p sit."""
    m = a["measures"][name]
    L, pL = m["page"]
    trend = pL < ALPHA
    rows = m["rows"]
    mid = ", ".join("%.2f at p = %g" % (r["frac"], r["p"]) for r in rows[1:-1])
    s = ("%s %s with p (Page's L = %.0f, %s; Kendall's τ = %.2f; the means %s in p)"
         % (cap(name), "rises" if trend else "shows no significant trend", L, eq_p(pL), m["kendall"][0],
            "are monotone" if m["monotone_means"] else "are not monotone"))
    s += "; the replay benefit kept is %s, and %.2f at p = 1" % (mid, rows[-1]["frac"])
    last = rows[-1]
    s += (" (p = 1 against no replay: Holm %s, r = %.2f)." % (eq_p(last["p_vs_none_holm"]), last["r_vs_none"]))
    if last["p_vs_none_holm"] < ALPHA:
        s += (" p = 1 is the non-replay model by construction (the two conditions differ only in their decision-noise "
              "stream), so this difference, of size r = %.2f, is one of chance." % last["r_vs_none"])
    return s


def table(a, name):
    m = a["measures"][name]
    lines = ["| condition | mean (95 % CI) | median | ratio to p = 0 | ratio to no replay | replay benefit kept (95 % CI) | "
             "vs p = 0: Holm p, r | vs no replay: Holm p, r | visits disrupted |",
             "|---|---|---|---|---|---|---|---|---|"]
    for k, r in enumerate(m["rows"]):
        lines.append("| p = %g | %.2f s (%.2f–%.2f) | %.2f s | %.2f | %.2f | %s | %s | %s, %.2f | %.3f |" % (
            r["p"], r["mean"], r["ci"][0], r["ci"][1], r["median"], r["ratio_p0"], r["ratio_none"],
            "1 (by definition)" if k == 0 else "%.2f (%.2f–%.2f)" % (r["frac"], r["frac_ci"][0], r["frac_ci"][1]),
            "–" if k == 0 else "%s, %.2f" % (fmt_p(r["p_vs_p0_holm"]), r["r_vs_p0"]),
            fmt_p(r["p_vs_none_holm"]), r["r_vs_none"], a["disrupted"][k]))
    lines.append("| no replay | %.2f s (%.2f–%.2f) | %.2f s | %.2f | 1 | 0 (by definition) | – | – | – |" % (
        m["none_mean"], m["none_ci"][0], m["none_ci"][1], m["none_median"], m["none_mean"] / m["rows"][0]["mean"]))
    return "\n".join(lines)


def engines_agree(a, b):
    """Do two sweeps give the same verdict: the same trend decision on both measures and the same
    significance pattern of p = 0 against no replay and p = 1 against no replay?"""
    def key(x):
        out = []
        for name, _ in MEASURES:
            m = x["measures"][name]
            out += [m["page"][1] < ALPHA, m["rows"][-1]["p_vs_none_holm"] < ALPHA, m["rows"][0]["p_vs_none_holm"] < ALPHA]
        return out
    return key(a) == key(b)


# ---------------------------------------------------------------------------------------------
# Figures
def plot(a, name, title):
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
    cmap = plt.get_cmap("viridis")
    ps = a["ps"]
    for k, p in enumerate(ps):
        c = a["curves"][p]
        ax1.plot(np.arange(1, len(c) + 1), c, color=cmap(0.85 * k / max(1, len(ps) - 1)), label="p = %g" % p)
    c = a["curves"]["none"]
    ax1.plot(np.arange(1, len(c) + 1), c, color="k", ls="--", label="no replay")
    ax1.set_xlabel("trial")
    ax1.set_ylabel("mean time to goal (s)")
    ax1.set_title("learning curves (%d experiments)" % a["n"])
    ax1.legend(fontsize=8)
    for j, (mname, _) in enumerate(MEASURES):
        m = a["measures"][mname]
        mu = [r["mean"] for r in m["rows"]]
        lo = [r["mean"] - r["ci"][0] for r in m["rows"]]
        hi = [r["ci"][1] - r["mean"] for r in m["rows"]]
        col = ("C0", "C1")[j]
        ax2.errorbar(ps, mu, yerr=[lo, hi], marker="o", capsize=3, color=col, label=mname)
        ax2.axhspan(m["none_ci"][0], m["none_ci"][1], color=col, alpha=0.15)
        ax2.axhline(m["none_mean"], color=col, ls="--", lw=1)
    ax2.set_xlabel("replay disruption p")
    ax2.set_ylabel("time to goal (s), mean and 95 % CI")
    ax2.set_title("against p (dashed, band: no replay)")
    ax2.legend(fontsize=8)
    fig.suptitle(title)
    return save(fig, name)


# ---------------------------------------------------------------------------------------------
# The section
def section(sweeps_dir, n_boot=9999):
    """The markdown of the section (between its marker comments); figures into science.FIGS."""
    w = []
    w.append("<!-- disruption:begin -->")
    w.append("## Replay disruption (new; beyond the paper)\n")
    w.append("After Jadhav et al. (2012), who disrupted awake sharp-wave ripples in rats learning a spatial alternation: "
             "here each goal visit's replay is blocked with probability p (`replay.disruption`, docs/model.md: the "
             "injection does not happen, the reward period is otherwise unchanged; one uniform per visit, shared by the "
             "conditions of a paired sweep, so the visits disrupted at a smaller p are a subset of those at a larger one). "
             "p ∈ {0, 0.25, 0.5, 0.75, 1} against the non-replay model at the same τe and η; reference preset; paired "
             "experiments (same initial weights, start poses and disruption uniforms). Per experiment: the last-10 mean "
             "time to goal (how well it has learnt) and the mean over all trials (how fast: the area under the learning "
             "curve). Trend: Page's L test for times increasing with p over the paired experiments. Where p sits: the "
             "fraction of the replay benefit kept, (no replay − p) / (no replay − p = 0), with a paired bootstrap 95 % "
             "interval. Pairwise: paired Wilcoxon against p = 0 and against no replay, Holm over those nine tests per "
             "measure; r = matched-pairs rank-biserial correlation (negative: the row's condition faster). Computed by "
             "`experiments/disruption.py` from the sweeps `experiments/disruption_*.ini`.\n")
    found = {}
    for name, label in SWEEPS:
        sw = open_sweep(sweeps_dir, name)
        if sw is None:
            w.append("### %s\n\n(`%s` was not run.)\n" % (label, name))
            continue
        a = analyse(sw, n_boot)
        found[name] = a
        cfg = sw.config(a["conds"][0])
        w.append("### %s: τe = %s s, η = %s, %d trials, %d paired experiments\n" % (
            cap(label), cfg.get("learn.tau_e"), cfg.get("learn.eta"), a["trials"], a["n"]))
        for mname, _ in MEASURES:
            w.append("**%s**\n" % (mname[0].upper() + mname[1:]))
            w.append(table(a, mname) + "\n")
        for mname, _ in MEASURES:
            w.append("- " + verdict(a, mname))
        w.append("- Stuck experiments (last 10 trials mostly timed out): %s; wall time %.0f s.\n" % (
            ", ".join("%d at p = %g" % (s, p) for s, p in zip(a["stuck"], a["ps"])) + ", %d without replay" % a["stuck"][-1],
            a["wall"]))
        fname = plot(a, "disruption_" + name.replace("disruption_", ""), label)
        w.append(figure_md(fname, "Replay disruption, %s: mean time to goal per trial for each p and without replay (left); "
                           "the last-10 mean and the mean over all trials against p with bootstrap 95 %% intervals, the "
                           "non-replay model's as dashed lines and bands (right)" % label))
    w.append(reading(found))
    w.append("<!-- disruption:end -->")
    return "\n".join(w) + "\n"


def reading(found):
    """What the sweeps say, in words computed from their tests."""
    if "disruption_best" not in found:
        return ""
    w = ["### Reading\n"]
    for name, label in SWEEPS:
        if name not in found:
            continue
        a = found[name]
        m = a["measures"]["last-10 mean"]
        s = a["measures"]["mean over all trials"]
        gap = m["gap_p"] < ALPHA and m["rows"][0]["mean"] < m["none_mean"]
        w.append("- **%s.** Replay %s the non-replay model (p = 0 against no replay: last-10 ratio %.2f, %s; all trials "
                 "ratio %.2f, %s). Disruption %s (Page: last-10 %s, all trials %s), and its effect is %s: at p = 0.5 the "
                 "replay benefit kept is %.2f (%.2f–%.2f) on the last-10 mean and %.2f (%.2f–%.2f) on the mean over all "
                 "trials, at p = 0.75 %.2f and %.2f, at p = 1 %.2f (%.2f–%.2f) and %.2f (%.2f–%.2f). %s" % (
                     cap(label), "beats" if gap else "does not beat",
                     m["rows"][0]["mean"] / m["none_mean"], eq_p(m["gap_p"]), s["rows"][0]["mean"] / s["none_mean"], eq_p(s["gap_p"]),
                     "slows and worsens learning monotonically in p" if m["page"][1] < ALPHA and s["page"][1] < ALPHA
                     else "has no consistent monotone effect", eq_p(m["page"][1]), eq_p(s["page"][1]),
                     shape(m), *_frac_at(m, 0.5), *_frac_at(s, 0.5), _frac_at(m, 0.75)[0], _frac_at(s, 0.75)[0],
                     *_frac_at(m, 1.0), *_frac_at(s, 1.0), learning_share(a)))
    w.append(jadhav(found))
    if "disruption_best_default" in found:
        agree = engines_agree(found["disruption_best"], found["disruption_best_default"])
        w.append("- **Engines.** The fast and the default engine %s on the best case (the same trend decision on both "
                 "measures and the same significance of p = 0 and of p = 1 against no replay; the default engine's "
                 "benefit kept at p = 0.5: %.2f on the last-10 mean, %.2f on all trials, against the fast engine's %.2f and "
                 "%.2f)." % ("give the same verdict" if agree else "do **not** give the same verdict",
                             _frac_at(found["disruption_best_default"]["measures"]["last-10 mean"], 0.5)[0],
                             _frac_at(found["disruption_best_default"]["measures"]["mean over all trials"], 0.5)[0],
                             _frac_at(found["disruption_best"]["measures"]["last-10 mean"], 0.5)[0],
                             _frac_at(found["disruption_best"]["measures"]["mean over all trials"], 0.5)[0]))
    return "\n".join(w) + "\n"


def eq_p(p):
    """'p = x' for the text ('p < 1e-300' when it underflows)."""
    return "p < 1e-300" if p == 0 else "p = " + fmt_p(p)


def shape(m):
    """The dose-response at p = 0.5 against a straight line from p = 0 to no replay (benefit kept 0.5)."""
    _, lo, hi = _frac_at(m, 0.5)
    if lo > 0.5:
        return "sublinear (most of the benefit survives partial disruption)"
    if hi < 0.5:
        return "superlinear (partial disruption already removes most of the benefit)"
    return "about linear in p"


def learning_share(a):
    """How much of the replay model's improvement (trial 1 to the last-10 mean) the non-replay model makes."""
    ln, l0 = a["learns"]["none"], a["learns"]["p0"]
    d0 = l0["first"] - l0["last10"]
    share = (ln["first"] - ln["last10"]) / d0 if d0 > 0 else float("nan")
    return ("Without replay the model %s (trial 1 %.1f s, last-10 %.1f s, paired Wilcoxon %s): %.0f %% of the improvement "
            "the replay model makes (trial 1 %.1f s, last-10 %.1f s)." % (
                "still learns" if ln["p"] < ALPHA and ln["last10"] < ln["first"] else "does not learn significantly",
                ln["first"], ln["last10"], eq_p(ln["p"]), 100 * share, l0["first"], l0["last10"]))


def jadhav(found):
    """The comparison with Jadhav et al. (2012), in words decided by the fast best case's tests."""
    a = found["disruption_best"]
    m, s = a["measures"]["last-10 mean"], a["measures"]["mean over all trials"]
    graded = m["page"][1] < ALPHA and s["page"][1] < ALPHA
    one = m["rows"][-1]
    ln, l0 = a["learns"]["none"], a["learns"]["p0"]
    learns = ln["p"] < ALPHA and ln["last10"] < ln["first"]
    d0 = l0["first"] - l0["last10"]
    share = (ln["first"] - ln["last10"]) / d0 if d0 > 0 else float("nan")
    out = ["- **Against Jadhav et al. (2012).** Disrupting awake sharp-wave ripples (when reverse replays occur) in rats "
           "learning a spatial alternation slowed acquisition and lowered performance on the memory-guided outbound "
           "component without abolishing learning, and spared the inbound component. The model agrees qualitatively: "
           "disruption at the goal %s, and even complete disruption (p = 1, the non-replay model by construction: "
           "last-10 %.2f s against %.2f s, Holm %s) %s. Two differences: the model's dose-response is %s (half of the "
           "replays blocked: %.2f of the benefit kept on the last-10 mean, %.2f on the mean over all trials), so in "
           "the model an incomplete disruption costs little; and it has one task component, with nothing like "
           "the spared inbound (visually guided) one." % (
               "slows acquisition (mean over all trials) and lowers the final performance (last-10 mean), more with every "
               "step in p" if graded else "has no consistent graded effect",
               one["mean"], m["none_mean"], eq_p(one["p_vs_none_holm"]),
               "leaves learning in place" if learns else "comes close to abolishing learning",
               shape(m).split(" (")[0], _frac_at(m, 0.5)[0], _frac_at(s, 0.5)[0])]
    ratio = m["rows"][0]["mean"] / m["none_mean"]
    enhances = learns and share > 0.5
    out.append("- **'Enhances rather than provides'?** The paper concludes that replay enhances reinforcement learning "
               "rather than providing its core mechanism. Disruption %s: without replay the model makes %.0f %% of the "
               "replay model's improvement from trial 1 to the last 10, and replay then %s the final time to goal (ratio "
               "%.2f)%s." % (
                   "says the same at this τe" if enhances else "does not say so at this τe",
                   100 * share, "roughly halves" if 0.4 <= ratio <= 0.6 else "changes", ratio,
                   "; the learning itself does not depend on it" if enhances else
                   ": here replay provides most of the learning"))
    return "\n".join(out)


def _frac_at(m, p):
    for r in m["rows"]:
        if abs(r["p"] - p) < 1e-12:
            return r["frac"], r["frac_ci"][0], r["frac_ci"][1]
    return float("nan"), float("nan"), float("nan")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        print(__doc__)
        sys.exit(2)
    print(section(sys.argv[1]))
