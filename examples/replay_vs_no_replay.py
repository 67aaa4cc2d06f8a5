"""Replay against no replay from Python, in a notebook or as a script.

    PYTHONPATH=build/python /usr/bin/python3 examples/replay_vs_no_replay.py [--experiments 8] [--trials 20]

Runs the paper's best cases (replay: tau_e = 0.04 s, eta = 1; no replay: tau_e = 1 s, eta = 0.01)
on the fast engine (kinematic body, the published 10 ms loop), compares their last 10 trials with
revreplay.results (the reports' definitions: the last-10 means, the stuck experiments, the paired
Wilcoxon test - experiment k of both runs starts from the same weights and poses), plots time to
goal per trial (median and quartiles), and drives the robot with an outside agent through MazeEnv.
"""
import argparse
import os

import matplotlib.pyplot as plt
import numpy as np

import revreplay
from revreplay import results

ap = argparse.ArgumentParser()
ap.add_argument("--experiments", type=int, default=8)
ap.add_argument("--trials", type=int, default=20)
ap.add_argument("--out", default="out/example")
a = ap.parse_args()
os.makedirs(a.out, exist_ok=True)

fast = dict(body="kinematic", integrator="euler", experiments=a.experiments, trials=a.trials, seed=1)
runs = {
    "replay (τe = 0.04 s, η = 1)": revreplay.run(replay=True, tau_e=0.04, eta=1, **fast),
    "no replay (τe = 1 s, η = 0.01)": revreplay.run(replay=False, tau_e=1, eta=0.01, **fast),
}

fig, ax = plt.subplots(figsize=(6, 3.5))
for label, df in runs.items():
    by_trial = df.groupby("trial")["time_to_goal_s"]
    q = by_trial.quantile([0.25, 0.5, 0.75]).unstack()
    ax.plot(q.index, q[0.5], label=label)
    ax.fill_between(q.index, q[0.25], q[0.75], alpha=0.25)
ax.set_xlabel("trial")
ax.set_ylabel("time to goal (s)")
ax.legend()
fig.tight_layout()
fig.savefig(os.path.join(a.out, "replay_vs_no_replay.png"), dpi=120)

(r_label, r_df), (n_label, n_df) = runs.items()
(ta, oa), (tb, ob) = results.times(r_df), results.times(n_df)
c = results.compare(ta, tb, oa, ob)
print(f"last {results.last_n(a.trials)} trials, mean time to goal: {r_label} {c['ra']:.1f} s (stuck {c['sa']}), "
      f"{n_label} {c['nb']:.1f} s (stuck {c['sb']}); ratio {c['ratio']:.2f}, paired Wilcoxon p = {c['p']:.3g}")

# An outside agent on the same robot: head for the goal (a cheat, to show the API; where trial 1's
# goal is comes from the run's own trial records, whatever the task).
goal = np.array(results.goal_of(r_df, 0, 1))
with revreplay.MazeEnv(seed=1, body="kinematic", integrator="euler") as env:
    obs, info = env.reset()
    while True:
        dx, dy = goal - obs["pose"][:2]
        obs, reward, terminated, truncated, info = env.step(np.arctan2(dy, dx))
        if terminated or truncated:
            break
    print(f"goal-seeking agent: trial 1 took {info['trial_record']['time_to_goal_s']:.2f} s "
          f"(reward {reward}); the network alone took {runs[r_label].time_to_goal_s[0]:.2f} s")
print("figure:", os.path.join(a.out, "replay_vs_no_replay.png"))
