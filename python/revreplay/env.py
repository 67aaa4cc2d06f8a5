"""MazeEnv: the robot and arena of the paper as a Gymnasium environment for your own agent.

When the `gymnasium` package is importable, MazeEnv is a gymnasium.Env with gymnasium.spaces and
is registered as "revreplay/MazeEnv-v0" (gymnasium.make("revreplay/MazeEnv-v0")); without it,
the same class on revreplay.spaces (Box, Dict and an Env base with the same API). See
docs/python.md, "Your own agent", and help(MazeEnv).
"""
from __future__ import annotations

import json
import math

import numpy as np

from . import _args as A

try:
    import gymnasium
    from gymnasium import spaces
    from gymnasium.utils.seeding import np_random as _np_random

    _Base = gymnasium.Env
except ImportError:
    gymnasium = None
    from . import spaces
    from .spaces import np_random as _np_random

    _Base = spaces.Env

ENV_ID = "revreplay/MazeEnv-v0"
TWO_PI = 2 * math.pi
OPTIONS = ("start", "goal")


def _restore(kwargs, history, rng_state):
    env = MazeEnv(**kwargs)
    env._replay(history)
    if rng_state is not None:
        env.np_random.bit_generator.state = rng_state
    return env


class MazeEnv(_Base):
    """The robot and arena of the paper as an environment for your own agent (the Gymnasium API).

        env = revreplay.MazeEnv(seed=1)            # or gymnasium.make("revreplay/MazeEnv-v0")
        obs, info = env.reset()                    # the first decision point of trial 1
        while True:
            action = my_agent(obs)                 # a heading in rad: array (1,) or a number
            obs, reward, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                obs, info = env.reset()            # the next trial, same network (it keeps learning)

    An episode is one trial. The agent acts at the network's decision points (every
    decision.interval seconds of exploration): the heading it gives (wrapped to [0, 2 pi))
    replaces the target heading the network chose (info["network_heading"], which the network's
    own random draws still produce, so driving the robot with it reproduces revreplay.run
    exactly). The network keeps running and learning underneath (replay at the goal, eligibility
    from the heading actually taken).

    preset, overrides, body, integrator, replay, tau_e, eta, shortcuts: as revreplay.run.
    seed         the experiment's seed (an integer in [0, 2**63 - 1]) for the first reset() without
                 one; None: drawn from np_random (fresh entropy) at that reset.
    render_mode  None or "rgb_array" (render() returns the animation's frame, (600, 800, 3) uint8).
    dtype        of the observations and the action space: np.float32 (default) or np.float64.

    observation_space  Dict(pose = Box([-R, -R, 0], [R, R, 2 pi]) (x, y in m, theta in rad),
                       rates = Box(0, place.rate_max, (N,)) (place-cell rates, Hz; N = place.grid_n^2,
                       100 by default; cell = row * n + col, row 0 north, col 0 west: env.cells
                       holds the centres)).
    action_space       Box(0, 2 pi, (1,)): the target heading (any finite angle is taken, wrapped).
    reward             1.0 when the robot reaches the goal, else 0.0.
    terminated         the goal was reached (the reward period, with replay, has run);
    truncated          the trial timed out (task.timeout) or the robot stayed stuck at the wall.
    info               trial, t (experiment clock, s), step_duration (s of the experiment clock
                       since the last observation: decision.interval, more when a wall manoeuvre
                       or the reward period came in between), events [(t, name)] in that time,
                       wall_contact (a wall hit in it), wall_hits, reward_period (the goal's
                       reward period ran), goal (x, y, half width of this trial's goal),
                       experiment_seed; at a decision explore_time, network_heading,
                       network_magnitude, network_random_walk; at the end of a trial
                       trial_record (the trials.csv row) and reached_goal.
    reset(seed=s)      a new experiment (new random weights) with seed s, and np_random seeded
                       with s; reset() the next trial of this experiment: a trial not yet over is
                       abandoned at its decision point (as a time-out: psi and e reset, the event
                       "abandoned", the trial recorded as timed out; info["abandoned_record"]).
    reset(options=)    {"start": (x, y, theta)}: the next trial's start pose; {"goal": (x, y)}:
                       the goal square (half width goal.half_width) from the next trial on (a new
                       experiment forgets it). Checked: where the robot can stand, can reach.
    env.weights        the weights (A, N) (action.count x place.grid_n^2; (72, 100) by default) at the last trial boundary (its start, or the end
                       of the trial just over). close() stops the simulation; afterwards reset()
                       and step() raise RuntimeError. A MazeEnv pickles and copies (copy.deepcopy)
                       by replaying its seed and actions: the copy is in the same state, bit for bit.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(self, preset: str = "reference", seed: int | None = 1, overrides: dict | None = None,
                 body: str | None = None, integrator: str | None = None, replay: bool | None = None,
                 tau_e: float | None = None, eta: float | None = None, render_mode: str | None = None,
                 dtype=np.float32, **shortcuts):
        f, core = "MazeEnv", A.need_core()
        A.unknown_keywords(f, shortcuts, MazeEnv.__init__)
        kwargs = dict(preset=preset, seed=seed, overrides=overrides, body=body, integrator=integrator, replay=replay,
                      tau_e=tau_e, eta=eta, render_mode=render_mode, dtype=dtype, **shortcuts)
        preset = A.text_arg(f, "preset", preset)
        ov = A.overrides(f, overrides, dict(shortcuts, replay=replay, tau_e=tau_e, eta=eta, body=body,
                                            integrator=integrator))
        self._seed = None if seed is None else A.integer(f, "seed", seed)
        if render_mode is not None and not isinstance(render_mode, str):
            raise TypeError("%s(): render_mode must be None or a str, not %s" % (f, A.what(render_mode)))
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError("%s(): render_mode %r is not one of %s" % (f, render_mode, self.metadata["render_modes"]))
        try:
            self.dtype = np.dtype(dtype)
        except TypeError:
            raise TypeError("%s(): dtype must be np.float32 or np.float64, not %s" % (f, A.what(dtype))) from None
        if self.dtype not in (np.float32, np.float64):
            raise ValueError("%s(): dtype %s must be float32 or float64" % (f, self.dtype))
        self._core = core.Env(preset, ov, 0 if self._seed is None else self._seed)
        self._kwargs = kwargs
        self.render_mode = render_mode
        self.config = json.loads(core.params_json(preset, ov))
        self.cells = core.cells(preset, ov)
        R, top = self.config["arena.radius"], self.config["place.rate_max"]
        self.observation_space = spaces.Dict({
            "pose": spaces.Box(np.array([-R, -R, 0.0]), np.array([R, R, TWO_PI]), dtype=self.dtype),
            "rates": spaces.Box(0.0, top, shape=(len(self.cells),), dtype=self.dtype)})
        self.action_space = spaces.Box(0.0, TWO_PI, shape=(1,), dtype=self.dtype)
        if self._seed is not None:
            self._np_random, self._np_random_seed = _np_random(self._seed)
        self.experiment_seed = None  # the seed of the experiment running (set by reset)
        self._history = []  # what was done since the experiment began, for pickling
        self._rows = []     # this trial's observations, for render()
        self._over = True
        self._closed = False
        self._t = 0.0

    # ---- the Gymnasium API

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """A new experiment (seed given, or the first reset) or the next trial. Returns (obs, info)."""
        f = "MazeEnv.reset"
        if seed is not None:
            seed = A.integer(f, "seed", seed)
        start, goal = self._options(f, options)
        new = seed if seed is not None else None
        if new is None and self.experiment_seed is None:
            new = self._seed if self._seed is not None else int(self.np_random.integers(0, 2**63 - 1))
        obs, info = self._do_reset(new, start, goal)
        if seed is not None:
            super().reset(seed=seed)
        return obs, info

    def step(self, heading):
        """Steer towards `heading` (rad; a number or an array of one number, as action_space.sample()
        gives) until the next decision point or the end of the trial. Returns (obs, reward,
        terminated, truncated, info)."""
        return self._do_step(self._heading(heading))

    def render(self):
        """render_mode "rgb_array": the animation's frame of the trial so far (revreplay.animation),
        an array (600, 800, 3) of uint8; render_mode None: None."""
        if self.render_mode is None:
            return None
        if self._closed:
            raise RuntimeError("render() after close(): make a new MazeEnv")
        from . import animation
        return animation.rgb_frame(self._trial_activity(), self.config)

    def close(self):
        """Stops the simulation thread; the environment cannot be used afterwards (again: no effect)."""
        self._core.close()
        self._closed = True

    @property
    def weights(self):
        """The weights (action.count x place.grid_n^2: 72 action cells x 100 place cells by default) at the last trial boundary (None before reset)."""
        return self._core.weights()

    # ---- copies: the same seed and actions again

    def __reduce__(self):
        state = self._np_random.bit_generator.state if self._np_random is not None else None
        return (_restore, (self._kwargs, list(self._history), state))

    def _replay(self, history):
        for entry in history:
            if entry[0] == "reset":
                self._do_reset(*entry[1:])
            else:
                self._do_step(entry[1])

    # ---- internals

    def _options(self, f, options):
        if options is None:
            return None, None
        if not isinstance(options, dict):
            raise TypeError("%s(): options must be a dict or None, not %s" % (f, A.what(options)))
        for k in options:
            if k not in OPTIONS:
                raise TypeError("%s(): options has an unknown key %r (its keys: %s)" % (f, k, ", ".join(OPTIONS)))

        def point(key, n, names):
            v = options.get(key)
            if v is None:
                return None
            if isinstance(v, (str, bytes)) or not hasattr(v, "__len__") or len(v) != n:
                raise TypeError("%s(): options[%r] must be a sequence (%s), not %s" % (f, key, names, A.what(v)))
            return [A.real(f, "options[%r][%d]" % (key, i), x) for i, x in enumerate(v)]

        return point("start", 3, "x, y, theta"), point("goal", 2, "x, y")

    def _heading(self, heading):
        f = "MazeEnv.step"
        if isinstance(heading, np.ndarray) and heading.size == 1 and heading.ndim <= 1 and heading.dtype.kind in "iuf":
            heading = heading.reshape(()).item()
        return A.real(f, "heading", heading)

    def _obs(self, d):
        x, y, th = d["pose"]
        return {"pose": np.array([x, y, th % TWO_PI], dtype=self.dtype), "rates": d["rates"].astype(self.dtype)}

    def _info(self, d):
        events = [(float(t), str(n)) for t, n in d["events"]]
        names = [n for _, n in events]
        info = {"trial": int(d["trial"]), "t": float(d["t"]), "step_duration": float(d["t"]) - self._t,
                "events": events, "wall_contact": "wall" in names, "wall_hits": names.count("wall"),
                "reward_period": "reward_on" in names, "goal": tuple(float(v) for v in d["goal"]),
                "experiment_seed": self.experiment_seed}
        if d["kind"] == "decision":
            for k in ("explore_time", "network_heading", "network_magnitude", "network_random_walk"):
                info[k] = d[k]
        else:
            info["trial_record"] = d["trial_record"]
            info["reached_goal"] = bool(d["reached_goal"])
        self._t = float(d["t"])
        return info

    def _remember(self, d, info):
        if not self._rows or self._rows[-1]["trial"] != info["trial"]:
            self._rows = []
        self._rows.append({"trial": info["trial"], "t": info["t"], "pose": tuple(d["pose"]), "rates": d["rates"],
                           "heading": info.get("network_heading", 0.0), "magnitude": info.get("network_magnitude", 0.0),
                           "events": info["events"], "goal": info["goal"]})

    def _do_reset(self, new_seed, start, goal):
        d = self._core.reset(new_seed, start, goal)
        if new_seed is not None:
            self.experiment_seed = new_seed
            self._history = []
            self._t = 0.0
        self._history.append(("reset", new_seed, start, goal))
        self._over = d["kind"] != "decision"
        obs, info = self._obs(d), self._info(d)
        info["trial_over"] = self._over
        info["abandoned_record"] = d["abandoned_record"] if "abandoned_record" in d else None
        self._rows = []
        self._remember(d, info)
        return obs, info

    def _do_step(self, heading):
        d = self._core.step(heading)
        self._history.append(("step", heading))
        obs, info = self._obs(d), self._info(d)
        self._remember(d, info)
        if d["kind"] == "decision":
            return obs, 0.0, False, False, info
        self._over = True
        reached = info["reached_goal"] and not d["trial_record"]["timed_out"]
        return obs, (1.0 if reached else 0.0), bool(reached), not reached, info

    def _trial_activity(self):
        """This trial's observations as an activity dict (revreplay.animation): one row each."""
        rows = self._rows
        n = len(rows)
        trial = rows[0]["trial"] if rows else 1
        return {
            "path": "MazeEnv", "experiment": 0, "trial": np.full(n, trial), "t": np.array([r["t"] for r in rows]),
            "pose": np.array([r["pose"] for r in rows]).reshape(n, 3), "reward": np.zeros(n, dtype=int),
            "action": np.array([(r["heading"], r["magnitude"]) for r in rows]).reshape(n, 2),
            "rates": np.array([r["rates"] for r in rows]).reshape(n, -1), "cells": self.cells,
            "events": [(trial, t, name) for r in rows for t, name in r["events"]],
            "goal": rows[-1]["goal"][:2] if rows else (self.config["goal.x"], self.config["goal.y"]),
        }


if gymnasium is not None and ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="revreplay.env:MazeEnv")

