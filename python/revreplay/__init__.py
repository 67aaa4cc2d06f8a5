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

import difflib
import inspect
import json
import math
import numbers
import operator
import os

import numpy as np

try:
    from . import _core
except ImportError as _missing:  # the compiled core is not built here; revreplay.results needs none
    _core, _CORE_MISSING = None, _missing

__all__ = ["params", "trace", "run", "MazeEnv", "NumericalError", "results", "__version__"]

if _core is not None:
    __version__ = _core.__version__
    git_revision = _core.git_revision
    NumericalError = _core.NumericalError
    N_PLACE = _core.n_place
    N_ACTION = _core.n_action
    # The command line's tables (src/experiment/arguments.hpp, the parameter table): keyword
    # shortcut -> parameter key (--tau-e is tau_e=), and each parameter's kind.
    _SHORTCUTS = dict(_core.shortcuts())
    _KINDS = dict(_core.param_kinds())
else:
    __version__ = git_revision = None

    class NumericalError(ArithmeticError):
        """An integration failure (raised by the compiled core, which is not built here)."""

    _SHORTCUTS, _KINDS = {}, {}


def _need_core():
    if _core is None:
        raise ImportError("revreplay's compiled core (_core) is not in %s: build it (cmake --build build) and use "
                          "PYTHONPATH=build/python, or install it; revreplay.results works without it"
                          % os.path.dirname(os.path.abspath(__file__))) from _CORE_MISSING
    return _core


# ---- arguments: Python's types, the command line's meaning ---------------------------------------
# Every argument is checked before anything runs: a misspelt keyword, a float or a bool for an
# integer, a non-bool for a bool is a TypeError naming the argument; a value out of its range a
# ValueError naming it and the range (from the core's tables); a key given twice, under any
# spelling, a ValueError.

def _what(value):
    return "%s %r" % (type(value).__name__, value)


def _integer(func, name, value):
    """An integer argument as a Python int (int or numpy integer; a bool is not one)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError("%s(): %s must be an integer, not %s" % (func, name, _what(value)))
    return operator.index(value)


def _real(func, name, value):
    """A real argument as a float (int, float or numpy number; a bool is not one)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError("%s(): %s must be a number, not %s" % (func, name, _what(value)))
    return float(value)


def _boolean(func, name, value):
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError("%s(): %s must be True or False, not %s" % (func, name, _what(value)))
    return bool(value)


def _text_arg(func, name, value):
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if not isinstance(value, str):
        raise TypeError("%s(): %s must be a str, not %s" % (func, name, _what(value)))
    return value


def _unknown_keywords(func, given, signature_of):
    """TypeError for the first extra keyword (one that **shortcuts caught) that is no shortcut."""
    for name in given:
        if name not in _SHORTCUTS:
            named = [n for n, p in inspect.signature(signature_of).parameters.items()
                     if n != "self" and p.kind not in (p.VAR_KEYWORD, p.VAR_POSITIONAL)]
            every = sorted(set(named) | set(_SHORTCUTS))
            near = difflib.get_close_matches(name, every, n=1, cutoff=0.6)
            raise TypeError("%s() got an unexpected keyword argument %r (%s)" % (
                func, name, "did you mean %r?" % near[0] if near else "its keywords: " + ", ".join(every)))


def _value_text(func, where, key, value):
    """A parameter value as the command line's text, after checking its Python type against the
    parameter's kind (a str is passed on as the command line's own text)."""
    if isinstance(value, str):
        return value
    kind = _KINDS.get(key)
    if kind == "boolean" or (kind is None and isinstance(value, (bool, np.bool_))):
        if not isinstance(value, (bool, np.bool_)):
            raise TypeError("%s(): %s (%s, a bool) must be True or False, not %s" % (func, where, key, _what(value)))
        return "true" if value else "false"
    if kind == "choice":
        raise TypeError("%s(): %s (%s, a choice) must be a str, not %s" % (func, where, key, _what(value)))
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError("%s(): %s (%s) must be a number, not %s" % (func, where, key, _what(value)))
    if isinstance(value, numbers.Integral):
        return str(operator.index(value))
    if kind == "integer":
        raise TypeError("%s(): %s (%s, an integer) must be an int, not %s" % (func, where, key, _what(value)))
    return repr(float(value))  # round-trips exactly


def _overrides(func, overrides, shortcuts) -> list[str]:
    """'key=value' strings from an overrides dict and shortcut keywords (None: not given). A key
    given twice, however spelt (" learn.eta" and "learn.eta", eta= and "learn.eta"), is refused."""
    out, where = [], {}

    def add(spelling, value, label, shown):
        key = _core.param_key(spelling)  # what the core reads the spelling as (None: no such key)
        meaning = key if key is not None else spelling.strip()
        if meaning in where:
            raise ValueError("%s and %s both set '%s'; give it once" % (where[meaning], shown, meaning))
        where[meaning] = shown
        out.append("%s=%s" % (spelling, _value_text(func, label, meaning, value)))

    if overrides is not None:
        if not hasattr(overrides, "items"):
            raise TypeError("%s(): overrides must be a dict {'section.key': value}, not %s" % (func, _what(overrides)))
        for k, value in overrides.items():
            if not isinstance(k, str):
                raise TypeError("%s(): overrides keys must be str ('section.key'), not %s" % (func, _what(k)))
            add(k, value, "overrides[%r]" % k, "overrides[%r]" % k)
    for name, value in shortcuts.items():
        if value is not None:
            add(_SHORTCUTS[name], value, "%s=" % name, "%s=%r" % (name, value))
    return out


def params(preset: str = "reference", overrides: dict | None = None, **shortcuts) -> dict:
    """Every parameter of a preset after overrides, as a dict {"section.key": value}.

    preset     "reference" (the published implementation), "paper" (the paper's text) or the
               path of an .ini file.
    overrides  {"learn.tau_e": 0.2, "replay.enabled": False, ...}: any key of ``revreplay params``.
    shortcuts  replay=, tau_e=, eta=, body=, integrator=, method=, precond=, dt=, rtol=, atol= (the
               command line's --replay, --tau-e, ...; the table is src/experiment/arguments.hpp).
    Raises TypeError for an unknown keyword or a value of the wrong type for its parameter (a
    float for an integer, a number for a bool), ValueError naming the key and the allowed range
    for a bad key or value, or for a key given twice (as an override and a shortcut, or under two
    spellings).
    """
    core = _need_core()
    _unknown_keywords("params", shortcuts, params)
    preset = _text_arg("params", "preset", preset)
    return json.loads(core.params_json(preset, _overrides("params", overrides, shortcuts)))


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
                shortcuts: replay=, tau_e=, eta=, dt=, rtol=, atol=, method=, precond= as in params().
    sample_dt   sampling interval (s); seed: initial weights and decision sampling (an integer in
                [0, 2**64 - 1]).
    snapshot_at times at which weights and eligibility are also returned.
    Raises TypeError for an unknown keyword or an argument of the wrong type, ValueError for a bad
    trajectory (naming its row) or an argument out of range, NumericalError if a value turns
    non-finite.
    Returns a dict of numpy arrays: t (T), rates, currents, psi, stp_d, stp_f, place_input (T, 100),
    action_mean (y~) and action (y) (T, 72), weights_final and elig_final (72, 100), event_t and
    event_name (the events), snapshots [(t, W, e)], stats. Equal, bit for bit, to the CSVs
    ``revreplay trace`` writes for the same trajectory and arguments.
    """
    f, core = "trace", _need_core()
    _unknown_keywords(f, shortcuts, trace)
    preset = _text_arg(f, "preset", preset)
    ov = _overrides(f, overrides, dict(shortcuts, integrator=integrator))
    seed = _integer(f, "seed", seed)
    sample_dt = _real(f, "sample_dt", sample_dt)
    if snapshot_at is not None and not hasattr(snapshot_at, "__iter__"):
        raise TypeError("%s(): snapshot_at must be a sequence of times, not %s" % (f, _what(snapshot_at)))
    snaps = [] if snapshot_at is None else [_real(f, "snapshot_at[%d]" % k, v) for k, v in enumerate(snapshot_at)]
    traj = np.ascontiguousarray(trajectory, dtype=np.float64)
    w = None if weights is None else np.ascontiguousarray(weights, dtype=np.float64)
    return core.trace(preset, ov, traj, w, seed, sample_dt, snaps)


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
    seed           seed of every random stream (experiment k's streams depend on (seed, k) only);
                   trials, experiments, seed and threads are integers (not floats, not bools) in
                   the command line's ranges: [1, 100000], [1, 10000000], [0, 2**64 - 1], [1, 1024].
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
    pinned_s, goal_x, goal_y), equal bit for bit to ``revreplay run``'s trials.csv for the same
    arguments; revreplay.results reads and summarises it (last-10 mean, stuck, comparisons).
    Raises TypeError for an unknown keyword or an argument of the wrong type, ValueError for a
    bad or out-of-range value or a key given twice (see params()).
    df.attrs holds "config" (every resolved parameter) and "failures" [(experiment, message)]
    (experiments stopped by a numerical failure, absent from the rows). The GIL is released while
    it runs; Ctrl-C raises KeyboardInterrupt.
    """
    import pandas as pd

    f, core = "run", _need_core()
    _unknown_keywords(f, shortcuts, run)
    preset = _text_arg(f, "preset", preset)
    ov = _overrides(f, overrides, dict(shortcuts, replay=replay, tau_e=tau_e, eta=eta, body=body,
                                       integrator=integrator))
    trials, experiments, seed = (_integer(f, n, v) for n, v in (("trials", trials), ("experiments", experiments),
                                                                ("seed", seed)))
    threads = core.default_threads() if threads is None else _integer(f, "threads", threads)
    record_activity = _boolean(f, "record_activity", record_activity)
    activity_dt = _real(f, "activity_dt", activity_dt)
    out = core.run(preset, ov, trials, experiments, seed, threads, record_activity, activity_dt)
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
        f, core = "MazeEnv", _need_core()
        _unknown_keywords(f, shortcuts, MazeEnv.__init__)
        preset = _text_arg(f, "preset", preset)
        ov = _overrides(f, overrides, dict(shortcuts, replay=replay, tau_e=tau_e, eta=eta, body=body,
                                           integrator=integrator))
        self._env = core.Env(preset, ov, _integer(f, "seed", seed))
        self.config = json.loads(core.params_json(preset, ov))
        self.action_space = {"type": "heading", "low": 0.0, "high": 2 * math.pi}
        self._over = True

    @staticmethod
    def _split(d):
        obs = {"pose": np.array(d["pose"], dtype=np.float64), "rates": d["rates"]}
        info = {k: v for k, v in d.items() if k not in ("pose", "rates", "kind")}
        return obs, info

    def reset(self, seed: int | None = None, options=None):
        """Start the next trial (or, with seed, a new experiment). Returns (obs, info)."""
        d = self._env.reset(None if seed is None else _integer("MazeEnv.reset", "seed", seed))
        self._over = d["kind"] != "decision"
        obs, info = self._split(d)
        info["trial_over"] = self._over
        return obs, info

    def step(self, heading: float):
        """Steer towards `heading` (rad) until the next decision point or the end of the trial.
        Returns (obs, reward, terminated, truncated, info)."""
        d = self._env.step(_real("MazeEnv.step", "heading", heading))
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


from . import results  # noqa: E402  (pure Python: reading and summarising outputs)
