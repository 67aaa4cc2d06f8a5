"""revreplay from Python: the hippocampal reverse-replay model of Whelan, Prescott & Vasilaki.

A thin layer over revreplay's C++ core (the same code as the ``revreplay`` command line, so the
same arguments give the same numbers to the last bit):

    import revreplay
    p = revreplay.params("reference", {"learn.tau_e": 0.2})        # resolved parameters (dict)
    df = revreplay.run(replay=True, tau_e=0.04, eta=1, trials=20, experiments=8,
                       body="kinematic", integrator="euler")       # pandas.DataFrame, trials.csv's columns
    tr = revreplay.trace(trajectory)                                # dict of numpy arrays
    env = revreplay.MazeEnv(seed=1)                                 # your own agent on the same robot

Bad parameters raise ValueError with the command line's message; an integration failure raises
revreplay.NumericalError. Long calls release the GIL and stop cleanly on Ctrl-C
(KeyboardInterrupt). Parameter keys and their ranges: ``revreplay params`` on the command line,
or ``revreplay.params()``; docs/parameters.md.
"""
from __future__ import annotations

import json
import math

import numpy as np

from . import _core

__version__ = _core.__version__
git_revision = _core.git_revision
NumericalError = _core.NumericalError
N_PLACE = _core.n_place
N_ACTION = _core.n_action

__all__ = ["params", "trace", "run", "MazeEnv", "NumericalError", "__version__"]

# Keyword shortcuts -> parameter keys (as the command line's --replay, --tau-e, ...).
_SHORTCUTS = {
    "replay": "replay.enabled",
    "tau_e": "learn.tau_e",
    "eta": "learn.eta",
    "body": "body.model",
    "integrator": "numerics.integrator",
    "method": "numerics.method",
    "dt": "numerics.dt",
    "rtol": "numerics.rtol",
    "atol": "numerics.atol",
}


def _text(value) -> str:
    """A parameter value as the command line would write it (floats round-trip exactly)."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, str):
        return value
    raise ValueError(f"parameter value {value!r} must be a number, a bool or a string")


def _overrides(overrides, shortcuts) -> list[str]:
    """'key=value' strings from an overrides dict and shortcut keywords; a key set twice is refused."""
    out, where = [], {}
    if overrides is not None:
        if not isinstance(overrides, dict):
            raise ValueError("overrides must be a dict {'section.key': value}")
        for key, value in overrides.items():
            key = str(key).strip()
            where[key] = f"overrides[{key!r}]"
            out.append(f"{key}={_text(value)}")
    for name, value in shortcuts.items():
        if value is None:
            continue
        key = _SHORTCUTS[name]
        if key in where:
            raise ValueError(f"{where[key]} and {name}={value!r} both set '{key}'; give it once")
        where[key] = f"{name}="
        out.append(f"{key}={_text(value)}")
    return out


def params(preset: str = "reference", overrides: dict | None = None, **shortcuts) -> dict:
    """Every parameter of a preset after overrides, as a dict {"section.key": value}.

    preset     "reference" (the published implementation), "paper" (the paper's text) or the
               path of an .ini file.
    overrides  {"learn.tau_e": 0.2, "replay.enabled": False, ...}: any key of ``revreplay params``.
    shortcuts  replay=, tau_e=, eta=, body=, integrator=, method=, dt=, rtol=, atol= (the command
               line's --replay, --tau-e, ...).
    Raises ValueError naming the key and the allowed range for a bad key or value.
    """
    return json.loads(_core.params_json(preset, _overrides(overrides, shortcuts)))


def trace(trajectory, weights=None, preset: str = "reference", integrator: str | None = None,
          sample_dt: float = 0.01, seed: int = 1, overrides: dict | None = None,
          snapshot_at=None, **shortcuts) -> dict:
    """The network driven along a prescribed trajectory (``revreplay trace`` without files).

    trajectory  array (n, 5): t, x, y, theta, reward (reward +1 at the goal, -1 at a wall, else 0),
                as in a trajectory CSV; checked like one (messages name its CSV line, row k = line k + 2).
    weights     initial weights, array (72, 100) (action cell x place cell); default: drawn from seed.
    integrator  "cvode" (default of the presets) or "euler" (with the reference preset: the
                published 10 ms stepper).
    preset      "reference", "paper" or an .ini path; overrides: {"key": value} as in params();
                shortcuts: replay=, tau_e=, eta=, dt=, rtol=, atol=, method= as in params().
    sample_dt   sampling interval (s); seed: initial weights and decision sampling.
    snapshot_at times at which weights and eligibility are also returned.
    Raises ValueError for a bad trajectory (naming its row), NumericalError if a value turns
    non-finite.
    Returns a dict of numpy arrays: t (T), rates, currents, psi, stp_d, stp_f, place_input (T, 100),
    action_mean (y~) and action (y) (T, 72), weights_final and elig_final (72, 100), event_t and
    event_name (the events), snapshots [(t, W, e)], stats. Equal, bit for bit, to the CSVs
    ``revreplay trace`` writes for the same trajectory and arguments.
    """
    ov = _overrides(overrides, dict(shortcuts, integrator=integrator))
    traj = np.ascontiguousarray(trajectory, dtype=np.float64)
    w = None if weights is None else np.ascontiguousarray(weights, dtype=np.float64)
    snaps = [] if snapshot_at is None else [float(s) for s in snapshot_at]
    return _core.trace(preset, ov, traj, w, int(seed), float(sample_dt), snaps)


def _threads(threads):
    return int(threads) if threads is not None else _core.default_threads()


def run(preset: str = "reference", replay: bool | None = None, tau_e: float | None = None,
        eta: float | None = None, trials: int = 20, experiments: int = 40, seed: int = 1,
        body: str | None = None, integrator: str | None = None, threads: int | None = None,
        overrides: dict | None = None, record_activity: bool = False, activity_dt: float = 0.01,
        **shortcuts):
    """Independent experiments of the water-maze task (``revreplay run`` without files).

    preset         "reference", "paper" or an .ini path; overrides: {"key": value} as in params().
    replay         replay on (True) or off (False); default: the preset's. Which replay:
                   overrides={"replay.mechanism": "reverse" | "forward" | "shuffled" | "none"}.
    tau_e, eta     eligibility-trace time constant (s) and learning rate; default: the preset's.
    trials         trials per experiment; experiments: independent experiments (new random weights).
    seed           seed of every random stream (experiment k's streams depend on (seed, k) only).
    body           "ode" (the rigid-body MiRo, default) or "kinematic".
    integrator     "cvode" (default) or "euler" (reference preset: the published 10 ms loop).
    threads        worker threads (default: the CPUs this process may use, capped by
                   SLURM_CPUS_PER_TASK); results do not depend on it.
    record_activity  also record pose, place-cell rates and the action population vector every
                   activity_dt seconds of the experiment clock, in every phase, with the events:
                   df.attrs["activity"][k] is a dict of numpy arrays for experiment k (trial, t,
                   pose (T, 3), reward, action (T, 2): angle and magnitude, rates (T, 100),
                   event_trial, event_t, event_name). With CVODE, recording moves event times within
                   the solver tolerance (see docs/cli.md); the published loop and Euler are unchanged.
    Returns a pandas.DataFrame with the columns of trials.csv (experiment, trial, time_to_goal_s,
    timed_out, wall_hits, random_walk_fraction, mean_action_magnitude, replays, robot_time_s,
    pinned_s), equal bit for bit to ``revreplay run``'s trials.csv for the same arguments.
    df.attrs holds "config" (every resolved parameter) and "failures" [(experiment, message)]
    (experiments stopped by a numerical failure, absent from the rows). The GIL is released while
    it runs; Ctrl-C raises KeyboardInterrupt.
    """
    import pandas as pd

    ov = _overrides(overrides, dict(shortcuts, replay=replay, tau_e=tau_e, eta=eta, body=body,
                                    integrator=integrator))
    out = _core.run(preset, ov, int(trials), int(experiments), int(seed), _threads(threads),
                    bool(record_activity), float(activity_dt))
    df = pd.DataFrame(out["columns"])
    df.attrs["config"] = json.loads(out["config"])
    df.attrs["failures"] = list(out["failures"])
    if record_activity:
        df.attrs["activity"] = list(out["activity"])
    return df


class MazeEnv:
    """The robot and arena of the paper as an environment for your own agent (Gymnasium-style,
    without depending on Gymnasium).

        env = revreplay.MazeEnv(seed=1)
        obs, info = env.reset()                    # the first decision point of trial 1
        while True:
            heading = my_agent(obs)                # target heading in rad (or info["network_heading"])
            obs, reward, terminated, truncated, info = env.step(heading)
            if terminated or truncated:
                obs, info = env.reset()            # the next trial, same network (it keeps learning)

    An episode is one trial. The agent acts at the network's decision points (every
    decision.interval seconds of exploration): the heading it returns replaces the target heading
    the network chose (info["network_heading"], which the network's own random draws still
    produce, so driving the robot with it reproduces ``run`` exactly). The network keeps running
    and learning underneath (replay at the goal, eligibility from the heading actually taken).

    obs: {"pose": array [x, y, theta], "rates": array (100,) place-cell rates in Hz}.
    reward: 1.0 when the robot reaches the goal, else 0.0. terminated: the goal was reached;
    truncated: the trial timed out or the robot stayed stuck at the wall.
    info: trial, t (experiment clock), explore_time, network_heading, network_magnitude,
    network_random_walk; at the end of a trial also trial_record (the trials.csv row).
    reset(seed=s) starts a new experiment (new random weights) with seed s; reset() continues with
    the next trial (only after the current one is over).
    """

    def __init__(self, preset: str = "reference", seed: int = 1, overrides: dict | None = None,
                 body: str | None = None, integrator: str | None = None, replay: bool | None = None,
                 tau_e: float | None = None, eta: float | None = None, **shortcuts):
        ov = _overrides(overrides, dict(shortcuts, replay=replay, tau_e=tau_e, eta=eta, body=body,
                                        integrator=integrator))
        self._env = _core.Env(preset, ov, int(seed))
        self.config = params(preset, overrides, **dict(shortcuts, replay=replay, tau_e=tau_e,
                                                       eta=eta, body=body, integrator=integrator))
        self.action_space = {"type": "heading", "low": 0.0, "high": 2 * math.pi}
        self._over = True

    @staticmethod
    def _split(d):
        obs = {"pose": np.array(d["pose"], dtype=np.float64), "rates": d["rates"]}
        info = {k: v for k, v in d.items() if k not in ("pose", "rates", "kind")}
        return obs, info

    def reset(self, seed: int | None = None, options=None):
        """Start the next trial (or, with seed, a new experiment). Returns (obs, info)."""
        d = self._env.reset(None if seed is None else int(seed))
        self._over = d["kind"] != "decision"
        obs, info = self._split(d)
        info["trial_over"] = self._over
        return obs, info

    def step(self, heading: float):
        """Steer towards `heading` (rad) until the next decision point or the end of the trial.
        Returns (obs, reward, terminated, truncated, info)."""
        d = self._env.step(float(heading))
        obs, info = self._split(d)
        if d["kind"] == "decision":
            return obs, 0.0, False, False, info
        self._over = True
        rec = d["trial_record"]
        reached = bool(d.get("reached_goal")) and not rec["timed_out"]
        return obs, (1.0 if reached else 0.0), reached, not reached, info

    def close(self):
        """Stop the simulation thread."""
        self._env.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
