"""revreplay.results: one definition of every number the reports give.

Reads what the command line writes - a run directory (``revreplay run``: trials.csv and
manifest.json) or a sweep directory (``revreplay sweep``: trials_all.csv and manifest.json) - and
defines, once, the numbers that experiments/figures.py, report.py, science.py, animate.py and the
examples print: the last-10 mean, the stuck experiments, the comparison of two conditions and the
Wilcoxon tables. Pure Python (numpy, pandas, scipy): it needs no build, so the scripts in
experiments/ import it from the source tree (or share/revreplay/python of an installed copy).

The definitions are those of the sweep's summary.csv (src/experiment/sweep.cpp), computed in the
same order, so the numbers are equal to summary.csv's to the bit:

- the last trials: the last ``last_n(trials) = min(10, trials)`` of every experiment;
- ``last10(t)``: per experiment, the mean of its last n times to goal, summed in trial order as
  t / n (summary.csv's per-experiment mean);
- ``mean(v)``: the mean over experiments, summed in order as v / N (summary.csv's last10_mean_s
  of the last-10 means, first_trial_mean_s of trial 1's times); ``median(v)``;
- ``trial_sd(t)``: per trial, the sample standard deviation over experiments (N - 1; 0 for one
  experiment), its mean and squares summed in order; ``mean_sd`` averages it over trials
  (summary.csv's last10_sd_mean_s over the last n);
- ``stuck(timed_out)``: the experiments that time out (the trials' timed_out flag: a time-out or
  stuck at the wall) in at least 80 % of their last n trials - 8 of 10 (docs/model.md §N8.7);
- ``compare(...)``: the ratio of two conditions' last-10 means, and the p of the two-sided
  Wilcoxon signed-rank test on the per-experiment last-10 means, pairing experiment k of both
  (1 when every pair is equal); the Mann-Whitney U test when their numbers of experiments differ;
- ``wilcoxon_table(ta, tb)``: per trial, the paired Wilcoxon p (1 when every pair is equal), with
  the Holm and Benjamini-Hochberg adjustments over the trials;
- conditions are found by their resolved configuration (the manifest's), with values compared
  by meaning (``same``): as numbers when both read as numbers ("0.10" is 0.1), as booleans for
  true/false/on/off, else as text.
"""
from __future__ import annotations

import json
import os
import warnings

import numpy as np

__all__ = ["Run", "Sweep", "read_run", "read_sweep", "read_trials", "times", "trial_goal", "goal_of", "same", "last_n", "last10", "mean", "median", "trial_means",
           "trial_sd", "mean_sd", "stuck", "summary", "wilcoxon", "mann_whitney", "compare", "per_trial_p",
           "holm", "bh", "wilcoxon_table", "rank_biserial", "bootstrap_ci", "last10_test", "goal_changes",
           "STUCK_FRACTION", "LAST"]

LAST = 10              # "the last 10 trials"
STUCK_FRACTION = 0.8   # stuck: timed out in at least this fraction of the last trials

warnings.filterwarnings("ignore", message="Exact p-value calculation")
warnings.filterwarnings("ignore", message="Sample size too small for normal approximation")


# ---------------------------------------------------------------------------------------------
# Matching values by meaning
def _boolean(v, bits=False):
    """True / False for a bool or a true/false word (and 1/0 with bits), else None."""
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    w = str(v).strip().lower()
    if w in ("true", "on", "yes") or (bits and w == "1"):
        return True
    if w in ("false", "off", "no") or (bits and w == "0"):
        return False
    return None


def same(a, b) -> bool:
    """Whether two parameter values mean the same: as booleans when either is a bool or a
    true/false word (the other may then be 1 or 0), as numbers when both read as numbers
    ("0.10" is 0.1), else as text. None matches nothing."""
    if a is None or b is None:
        return False
    if _boolean(a) is not None or _boolean(b) is not None:
        x, y = _boolean(a, bits=True), _boolean(b, bits=True)
        return x is not None and x == y
    try:
        return float(a) == float(b)
    except (TypeError, ValueError):
        return str(a).strip() == str(b).strip()


# ---------------------------------------------------------------------------------------------
# Reading outputs
def _manifest(d):
    path = os.path.join(d, "manifest.json")
    with open(path) as f:
        return json.load(f)


def _arrays(g, trials=None):
    """(times, timed_out) arrays [experiment, trial] of one condition's rows, in experiment and
    trial order; experiments missing trials (a failure) are left out."""
    g = g.sort_values(["experiment", "trial"], kind="stable")
    nt = int(g["trial"].max()) if trials is None else trials
    full = g.groupby("experiment")["trial"].transform("size") == nt
    g = g[full]
    ne = g["experiment"].nunique()
    t = g["time_to_goal_s"].to_numpy(dtype=float).reshape(ne, nt)
    out = g["timed_out"].to_numpy().reshape(ne, nt).astype(bool)
    return t, out


def _read_csv(path, text_columns=()):
    """A trials CSV as a DataFrame: numbers read back exactly (they are shortest round-trip
    texts), `text_columns` as the strings written ("" where empty)."""
    import pandas as pd

    return pd.read_csv(path, dtype={c: str for c in text_columns}, keep_default_na=False, float_precision="round_trip",
                       low_memory=False)


def read_trials(path):
    """A trials.csv (or a part's rows) as a pandas.DataFrame, its numbers read back exactly."""
    return _read_csv(path)


def times(trials):
    """(time to goal, timed_out): arrays [experiment, trial] from a trials DataFrame (trials.csv,
    or revreplay.run's result), the experiments in order; experiments without every trial are left
    out."""
    if len(trials) == 0:
        return np.zeros((0, 0)), np.zeros((0, 0), bool)
    return _arrays(trials)


class Run:
    """A ``revreplay run`` directory: ``trials`` (the DataFrame of trials.csv), ``t`` and ``out``
    (time to goal and timed_out, arrays [experiment, trial] of the finished experiments), the
    manifest and its ``config`` (every resolved parameter)."""

    def __init__(self, d):
        self.dir = d
        self.manifest = _manifest(d)
        self.config = self.manifest.get("config", {})
        self.trials = read_trials(os.path.join(d, "trials.csv"))
        self.t, self.out = times(self.trials)

    def goal(self, experiment: int, trial: int):
        """(x, y) of the centre of the goal of that trial, as the task put it (trials.csv's goal_x,
        goal_y); KeyError if the run has no such trial, LookupError if trials.csv has no goal
        columns (written before they existed)."""
        return goal_of(self.trials, experiment, trial, os.path.join(self.dir, "trials.csv"))


def goal_of(trials, experiment: int, trial: int, where="trials.csv"):
    """(goal_x, goal_y) of one trial of a trials DataFrame (see Run.goal)."""
    if "goal_x" not in trials.columns or "goal_y" not in trials.columns:
        raise LookupError("%s has no goal_x, goal_y columns (written by revreplay 0.4.0 or older: run it again)" % where)
    row = trials[(trials["experiment"] == experiment) & (trials["trial"] == trial)]
    if row.empty:
        raise KeyError("%s has no trial %d of experiment %d" % (where, trial, experiment))
    return float(row["goal_x"].iloc[0]), float(row["goal_y"].iloc[0])


def read_run(d) -> Run:
    return Run(d)


def trial_goal(d, experiment: int, trial: int):
    """(x, y) of a trial's goal in run directory d (its trials.csv; see Run.goal)."""
    path = os.path.join(d, "trials.csv")
    return goal_of(read_trials(path), experiment, trial, path)


class Sweep:
    """A ``revreplay sweep`` directory. Per condition (in the sweep's order): ``t[c]`` and
    ``out[c]`` (time to goal and timed_out, arrays [experiment, trial] of the experiments that
    finished), ``preset[c]``, ``settings[c]`` (the swept keys' values as the sweep file wrote
    them), ``config(c)`` (every resolved parameter, from the manifest); ``frame`` is the whole of
    trials_all.csv."""

    def __init__(self, d):
        self.dir = d
        self.manifest = _manifest(d)
        path = os.path.join(d, "trials_all.csv")
        with open(path) as f:
            header = f.readline().rstrip("\n").split(",")
        keys = header[2:header.index("experiment")]  # condition, preset, the swept keys, the trial columns
        self.frame = _read_csv(path, ["condition", "preset"] + keys)
        self.t, self.out, self.preset, self.settings, self.goals = {}, {}, {}, {}, {}
        for c, g in self.frame.groupby("condition", sort=False):
            self.t[c], self.out[c] = _arrays(g)
            self.preset[c] = str(g["preset"].iloc[0])
            row = g.iloc[0]
            self.settings[c] = {k: row[k] for k in keys}
            if "goal_x" in g.columns:
                first = g[g["experiment"] == g["experiment"].iloc[0]].sort_values("trial")
                self.goals[c] = list(zip(first["trial"], first["goal_x"], first["goal_y"]))
        self.conditions = list(self.t)

    def config(self, c):
        try:
            return self.manifest["conditions"][c]["config"]
        except KeyError:
            raise KeyError("%s: the manifest has no config for condition %r (made by an older revreplay?)" % (self.dir, c))

    def find(self, preset=None, **kv):
        """The first condition (of `preset`, if given) whose resolved config has every key = value,
        compared by meaning (``same``), or None."""
        for c in self.conditions:
            if preset is not None and self.preset[c] != preset:
                continue
            cfg = self.config(c)
            if all(same(cfg.get(k), v) for k, v in kv.items()):
                return c
        return None

    def of_preset(self, preset):
        return [c for c in self.conditions if self.preset[c] == preset]

    def wall(self):
        return self.manifest.get("run", {}).get("wall_seconds", float("nan"))

    def simulated(self):
        return self.manifest.get("run", {}).get("simulated_seconds", float("nan"))


def read_sweep(d) -> Sweep:
    return Sweep(d)


def goal_changes(sweep: Sweep, c):
    """The trials of condition c (its first experiment) whose goal differs from the trial before,
    as [(trial, x, y)], from trials_all.csv's goal columns; [] when the goal never moves or the
    sweep has no goal columns."""
    rows = sweep.goals.get(c, [])
    return [(int(n), float(x), float(y)) for (n, x, y), (_, px, py) in zip(rows[1:], rows[:-1]) if (x, y) != (px, py)]


# ---------------------------------------------------------------------------------------------
# The headline numbers (summary.csv's definitions and arithmetic)
def last_n(trials: int) -> int:
    return min(LAST, trials)


def last10(t):
    """Per experiment, the mean time to goal of its last min(10, trials) trials."""
    t = np.asarray(t, dtype=float)
    n = last_n(t.shape[1])
    m = np.zeros(t.shape[0])
    for j in range(t.shape[1] - n, t.shape[1]):
        m += t[:, j] / n
    return m


def mean(v) -> float:
    """The mean over experiments, summed in order as v / N."""
    v = np.asarray(v, dtype=float)
    m = 0.0
    for x in v:
        m += x / len(v)
    return float(m)


def median(v) -> float:
    s = np.sort(np.asarray(v, dtype=float))
    k = len(s)
    return float(s[k // 2] if k % 2 else 0.5 * (s[k // 2 - 1] + s[k // 2]))


def trial_means(t):
    """Per trial, the mean over experiments (as ``mean``)."""
    t = np.asarray(t, dtype=float)
    m = np.zeros(t.shape[1])
    for row in t:
        m += row / t.shape[0]
    return m


def trial_sd(t):
    """Per trial, the sample standard deviation over experiments (0 with one experiment)."""
    t = np.asarray(t, dtype=float)
    ne = t.shape[0]
    if ne < 2:
        return np.zeros(t.shape[1])
    m = trial_means(t)
    var = np.zeros(t.shape[1])
    for row in t:
        var += (row - m) * (row - m)
    return np.sqrt(var / (ne - 1))


def mean_sd(t, first=None, stop=None) -> float:
    """The per-trial s.d. averaged over trials first .. stop - 1 (0-based; default the last
    min(10, trials)), summed in order then divided."""
    sd = trial_sd(t)
    if first is None:
        first = len(sd) - last_n(len(sd))
    sd = sd[first:stop]
    s = 0.0
    for x in sd:
        s += x
    return float(s / len(sd))


def stuck(timed_out) -> int:
    """The experiments timed out in at least 80 % of their last min(10, trials) trials."""
    o = np.asarray(timed_out, dtype=bool)
    n = last_n(o.shape[1])
    late = o[:, o.shape[1] - n:].sum(1)
    return int((late * 10 >= 8 * n).sum())


def summary(t, timed_out) -> dict:
    """One condition's row of summary.csv: experiments, last10_mean_s, last10_median_s,
    last10_sd_mean_s, stuck, first_trial_mean_s."""
    la = last10(t)
    return {"experiments": int(np.asarray(t).shape[0]), "last10_mean_s": mean(la), "last10_median_s": median(la),
            "last10_sd_mean_s": mean_sd(t), "stuck": stuck(timed_out), "first_trial_mean_s": mean(np.asarray(t)[:, 0])}


# ---------------------------------------------------------------------------------------------
# Tests
def wilcoxon(a, b) -> float:
    """Two-sided Wilcoxon signed-rank p of paired samples (1 when every pair is equal)."""
    from scipy import stats

    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if np.all(a == b):
        return 1.0
    try:
        return float(stats.wilcoxon(a, b).pvalue)
    except ValueError:
        return 1.0


def mann_whitney(a, b) -> float:
    """Two-sided Mann-Whitney U p of independent samples (1 when it cannot be computed)."""
    from scipy import stats

    try:
        return float(stats.mannwhitneyu(a, b).pvalue)
    except ValueError:
        return 1.0


def compare(ta, tb, oa=None, ob=None) -> dict:
    """Condition a against condition b from their arrays [experiment, trial] of times (and, for
    stuck and timeout fractions, timed_out): last-10 means (mean, median per condition), ratio
    a / b, p (paired Wilcoxon on the per-experiment last-10 means, or Mann-Whitney U when the
    numbers of experiments differ), stuck and the fraction of trials timed out."""
    la, lb = last10(ta), last10(tb)
    p = wilcoxon(la, lb) if la.shape == lb.shape else mann_whitney(la, lb)
    ra, rb = mean(la), mean(lb)
    r = dict(ra=ra, rma=median(la), nb=rb, nmb=median(lb), ratio=ra / rb, p=p, n=len(la), la=la, lb=lb)
    if oa is not None and ob is not None:
        r.update(sa=stuck(oa), sb=stuck(ob), toa=float(np.asarray(oa).mean()), tob=float(np.asarray(ob).mean()))
    return r


def per_trial_p(ta, tb):
    """Per trial, the paired Wilcoxon p of experiment k of a against experiment k of b."""
    ta, tb = np.asarray(ta, dtype=float), np.asarray(tb, dtype=float)
    return np.array([wilcoxon(ta[:, k], tb[:, k]) for k in range(ta.shape[1])])


def holm(p):
    """Holm step-down adjusted p-values."""
    p = np.asarray(p, float)
    n = len(p)
    order = np.argsort(p)
    adj = np.empty(n)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, (n - rank) * p[i])
        adj[i] = min(1.0, running)
    return adj


def bh(p):
    """Benjamini-Hochberg adjusted p-values (false discovery rate)."""
    p = np.asarray(p, float)
    n = len(p)
    order = np.argsort(p)[::-1]
    adj = np.empty(n)
    running = 1.0
    for k, i in enumerate(order):
        rank = n - k
        running = min(running, p[i] * n / rank)
        adj[i] = running
    return adj


def wilcoxon_table(ta, tb):
    """Per trial (1-based): the means of a and b, the paired Wilcoxon p, and its Holm and BH
    adjustments over the trials; a pandas.DataFrame."""
    import pandas as pd

    p = per_trial_p(ta, tb)
    return pd.DataFrame({"trial": np.arange(1, len(p) + 1), "a_mean_s": trial_means(ta), "b_mean_s": trial_means(tb),
                         "p": p, "p_holm": holm(p), "p_bh": bh(p)})


def rank_biserial(a, b) -> float:
    """Matched-pairs rank-biserial correlation of a - b: +1 when every a > b, -1 when every a < b."""
    from scipy import stats

    d = np.asarray(a, float) - np.asarray(b, float)
    d = d[d != 0]
    if len(d) == 0:
        return 0.0
    r = stats.rankdata(np.abs(d))
    return float((r[d > 0].sum() - r[d < 0].sum()) / r.sum())


def resample_ci(samples, stat, paired=True, seed=14, n=9999):
    """Percentile bootstrap 95 % interval of stat(*samples) (paired: the samples' experiments
    resampled together)."""
    from scipy import stats

    res = stats.bootstrap(tuple(samples), stat, paired=paired, vectorized=False, n_resamples=n, method="percentile",
                          random_state=np.random.default_rng(seed))
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def bootstrap_ci(a, b, stat, seed=14, n=9999):
    """Paired percentile bootstrap 95 % interval of stat(a, b)."""
    return resample_ci((a, b), stat, seed=seed, n=n)


def last10_test(ta, tb):
    """The pre-specified paired test of the per-experiment last-10 means: (la, lb, p, (lo, hi),
    rank-biserial), with the bootstrap 95 % interval of the mean paired difference."""
    la, lb = last10(ta), last10(tb)
    return la, lb, wilcoxon(la, lb), bootstrap_ci(la, lb, lambda x, y: np.mean(x - y)), rank_biserial(la, lb)
