"""Replay against no replay from Python, in a notebook or as a script.

    PYTHONPATH=build/python /usr/bin/python3 examples/replay_vs_no_replay.py [--experiments 8] [--trials 20] [--best-case]

The headline effect: the same network, the same tau_e = 0.04 s and eta = 1, with replay and
without (the only difference is replay.enabled), on the fast engine (kinematic body, the
published 10 ms loop). Both runs use the same seed, so experiment k of each starts from the same
weights and poses, and the last 10 trials are compared with revreplay.results (the reports'
definitions: the last-10 means, the stuck experiments, the paired Wilcoxon test). At 40 x 20 the
ratio of the last-10 means is about 0.47 (README, docs/results.md): replay halves the time to
the goal. --best-case adds no replay at its own best setting, tau_e = 1 s, eta = 0.01 (the
pairing of the paper's Fig. 6), to the figure. Then an outside agent drives the same robot
through MazeEnv.

The script checks what it prints: the printed ratio is the ratio of the two printed means, and
at 8 experiments x 20 trials or more, that replay is faster (ratio < 1).
"""
import argparse
import math
import os

import matplotlib

matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import revreplay  # noqa: E402
from revreplay import results  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--experiments", type=int, default=8)
ap.add_argument("--trials", type=int, default=20)
ap.add_argument("--best-case", action="store_true", help="also no replay at tau_e = 1 s, eta = 0.01")
ap.add_argument("--out", default="out/example")
a = ap.parse_args()
os.makedirs(a.out, exist_ok=True)

fast = dict(body="kinematic", integrator="euler", experiments=a.experiments, trials=a.trials, seed=1, progress=True)
same = dict(tau_e=0.04, eta=1)  # the same learning for both: only replay differs
runs = {
    "replay (τe = 0.04 s, η = 1)": revreplay.run(replay=True, **same, **fast),
    "no replay (τe = 0.04 s, η = 1)": revreplay.run(replay=False, **same, **fast),
}
if a.best_case:
    runs["no replay, its best case (τe = 1 s, η = 0.01)"] = revreplay.run(replay=False, tau_e=1, eta=0.01, **fast)

ax = revreplay.plot.learning_curves(runs, title="the same τe and η, with and without replay (%d experiments)"
                                    % a.experiments)
ax.figure.tight_layout()
figure = os.path.join(a.out, "replay_vs_no_replay.png")
ax.figure.savefig(figure, dpi=120)
plt.close(ax.figure)

(r_label, r_df), (n_label, n_df) = list(runs.items())[:2]
(ta, oa), (tb, ob) = results.times(r_df), results.times(n_df)
c = results.compare(ta, tb, oa, ob)
n = results.last_n(a.trials)
print(f"last {n} trials, mean time to goal: {r_label} {c['ra']:.2f} s (stuck {c['sa']}), {n_label} {c['nb']:.2f} s "
      f"(stuck {c['sb']}); ratio {c['ratio']:.2f} (the same τe and η, only replay differs), paired Wilcoxon p = "
      f"{c['p']:.3g}")
# What was printed is what was computed: the ratio of the two means printed beside it ...
assert math.isclose(c["ratio"], c["ra"] / c["nb"], rel_tol=1e-12), (c["ratio"], c["ra"], c["nb"])
assert results.mean(results.last10(ta)) == c["ra"] and results.mean(results.last10(tb)) == c["nb"]
# ... and, at a size where it is not noise, replay is faster (0.47 at 40 x 20).
if a.experiments >= 8 and a.trials >= 20:
    assert c["ratio"] < 1, "replay was not faster at tau_e = 0.04 s, eta = 1: ratio %.2f" % c["ratio"]
print(f"simulated {r_df.attrs['run']['simulated_seconds']:.0f} s with replay in {r_df.attrs['run']['wall_seconds']:.1f} s "
      f"({r_df.attrs['run']['real_time_factor']:.0f}x real time; revreplay {r_df.attrs['version']})")

# An outside agent on the same robot: head for the goal (a cheat, to show the API; where trial 1's
# goal is comes from MazeEnv's info, whatever the task).
with revreplay.MazeEnv(seed=1, body="kinematic", integrator="euler") as env:
    obs, info = env.reset()
    goal = np.array(info["goal"][:2])
    while True:
        dx, dy = goal - obs["pose"][:2]
        obs, reward, terminated, truncated, info = env.step(np.arctan2(dy, dx))
        if terminated or truncated:
            break
    print(f"goal-seeking agent: trial 1 took {info['trial_record']['time_to_goal_s']:.2f} s "
          f"(reward {reward}); the network alone took {r_df.time_to_goal_s[0]:.2f} s")
print("figure:", figure)
