"""Plots of results (matplotlib): learning_curves(df), time to goal per trial.

    import revreplay
    a = revreplay.run(replay=True, tau_e=0.04, eta=1, body="kinematic", integrator="euler")
    b = revreplay.run(replay=False, tau_e=0.04, eta=1, body="kinematic", integrator="euler")
    ax = revreplay.plot.learning_curves({"replay": a, "no replay": b})
"""
from __future__ import annotations


def learning_curves(runs, ax=None, quantiles=(0.25, 0.5, 0.75), title: str | None = None):
    """Time to goal per trial: the median over experiments (a line) and the band between the
    outer quantiles, for one run or several.

    runs       a DataFrame of revreplay.run (or of a trials.csv), or {label: DataFrame}.
    ax         the matplotlib Axes to draw in (default: a new figure's).
    quantiles  (low, middle, high), default the quartiles and the median.
    The axes: trials from 1 on x (whole numbers), time to goal in seconds from 0 on y, up to the
    highest band plus 10 %, at most the trial's time-out (df.attrs["config"]["trial.timeout"],
    when the run carries it; drawn as a dashed line when the bands reach it). Returns the Axes.
    """
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    if hasattr(runs, "groupby"):
        runs = {None: runs}
    if not isinstance(runs, dict) or not runs:
        raise TypeError("learning_curves(): runs must be a DataFrame or a non-empty dict {label: DataFrame}")
    lo, mid, hi = quantiles
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 3.8))
    timeout, top = None, 0.0
    for label, df in runs.items():
        for col in ("trial", "time_to_goal_s"):
            if col not in df.columns:
                raise ValueError("learning_curves(): %r has no column %r (a run's DataFrame or trials.csv)" % (label, col))
        q = df.groupby("trial")["time_to_goal_s"].quantile([lo, mid, hi]).unstack()
        (line,) = ax.plot(q.index, q[mid], marker="o", ms=3, label=label)
        ax.fill_between(q.index, q[lo], q[hi], color=line.get_color(), alpha=0.2, lw=0)
        top = max(top, float(q[hi].max()))
        t = (getattr(df, "attrs", {}).get("config") or {}).get("trial.timeout")
        timeout = t if timeout is None and t is not None else timeout
    top = top * 1.1 if timeout is None else min(top * 1.1, timeout * 1.05)
    if timeout is not None and timeout <= top:
        ax.axhline(timeout, color="#888888", lw=0.8, ls="--")
        ax.text(ax.get_xlim()[0], timeout, " time-out", va="bottom", fontsize=8, color="#666666")
    ax.set_ylim(0, top if top > 0 else 1.0)
    ax.set_xlim(left=0.5)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("trial")
    ax.set_ylabel("time to goal (s): median, %g-%g quantiles" % (lo, hi))
    if title:
        ax.set_title(title)
    if any(label is not None for label in runs):
        ax.legend(frameon=False)
    return ax
