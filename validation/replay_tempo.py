"""How many cells the emergent reverse replay reactivates, and how fast (docs/model.md, "Replay
mechanisms": the measurement behind replay.cells and replay.cell_duration).

Closed-loop runs of the reference preset (kinematic body, seed 11) with the activity recorded,
for the two learning cases of experiments/reversal.ini. For every reward period with replay, the
criteria of sim/replay_analysis.hpp: a cell is visited if it fired at >= 10 Hz since the last
psi reset (trial start, wall, end of a reward period, timeout), replayed if visited, not driven
directly by the injection (< 10 A) and above 1 Hz after the injection onset. Tempo: the span of
the replayed cells' peak times over (cells - 1). The path is the engines' own: the nearest
place-field centre of each exploration sample, consecutive duplicates removed.

    PYTHONPATH=build/python /usr/bin/python3 validation/replay_tempo.py --integrator euler \
        --experiments 16 --trials 15 --activity-dt 0.01
    PYTHONPATH=build/python /usr/bin/python3 validation/replay_tempo.py --integrator cvode \
        --experiments 4 --trials 10 --activity-dt 0.002
"""
import argparse

import numpy as np
import revreplay

RESETS = ("wall", "reset", "timeout", "stuck_at_wall", "wall_reset")


def grid(p):
    s = p["place.grid_spacing"]
    k = np.arange(100)
    return (k % 10 - 4.5) * s, (4.5 - k // 10) * s


def measure(activity, p):
    """One row per replay: replayed, on the path (with the injected cell), path length, span, s per cell."""
    cx, cy = grid(p)
    d2 = 2 * p["place.field_width"] ** 2
    t, pose, rates, reward = activity["t"], activity["pose"], activity["rates"], activity["reward"]
    events = list(zip(activity["event_t"], activity["event_name"]))
    rows, last_reset = [], t[0]
    for i, (te, name) in enumerate(events):
        if name in RESETS:
            last_reset = te
        if name != "reward_on":
            continue
        starts = [u for u, n in events[i:] if n == "replay_injection_start"]
        explore = np.where((t >= last_reset) & (t < te) & (reward == 0))[0]
        if not starts or len(explore) < 3:
            continue
        q = pose[explore[-1]]
        injection = p["place.I_max"] * np.exp(-((q[0] - cx) ** 2 + (q[1] - cy) ** 2) / d2)
        after = np.where((t >= starts[0] - 1e-9) & (t < te + p["reward.goal_duration"]))[0]
        peak_t = t[after[np.argmax(rates[after], 0)]]
        visited = rates[explore].max(0) >= 10
        replayed = visited & (injection < 10) & (rates[after].max(0) > 1)
        path = []
        for j in explore:
            c = int(np.argmin((pose[j, 0] - cx) ** 2 + (pose[j, 1] - cy) ** 2))
            if not path or path[-1] != c:
                path.append(c)
        n = int(replayed.sum())
        span = float(np.ptp(peak_t[replayed])) if n else 0.0
        rows.append((n, int(sum(replayed[c] for c in set(path))) + 1, len(path), span, span / (n - 1) if n > 1 else np.nan))
        last_reset = te + p["reward.goal_duration"]
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--integrator", default="euler", help="euler (the published loop) or cvode")
    ap.add_argument("--experiments", type=int, default=16)
    ap.add_argument("--trials", type=int, default=15)
    ap.add_argument("--activity-dt", type=float, default=0.01)
    ap.add_argument("--seed", type=int, default=11)
    a = ap.parse_args()
    rows = []
    for tau_e, eta in ((0.04, 1.0), (1.0, 0.01)):
        p = revreplay.params("reference", tau_e=tau_e, eta=eta)
        df = revreplay.run(trials=a.trials, experiments=a.experiments, seed=a.seed, body="kinematic",
                           integrator=a.integrator, tau_e=tau_e, eta=eta, record_activity=True,
                           activity_dt=a.activity_dt)
        for act in df.attrs["activity"]:
            rows += measure(act, p)
    r = np.array(rows, dtype=float)
    print("%d replays (%s)" % (len(r), a.integrator))
    for name, col in (("cells the replay reactivates", 0), ("  of them on the path, with the injected cell", 1),
                      ("path cells since the last reset", 2), ("span of their peak times (s)", 3),
                      ("time per cell (s)", 4)):
        v = r[:, col][np.isfinite(r[:, col])]
        print("%-46s median %.3g, quartiles %.3g-%.3g" % (name, np.median(v), *np.percentile(v, [25, 75])))


if __name__ == "__main__":
    main()
