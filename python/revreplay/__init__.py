"""revreplay from Python: the hippocampal reverse-replay model of Whelan, Prescott & Vasilaki.

A thin layer over revreplay's C++ core (the same code as the ``revreplay`` command line, so the
same arguments give the same numbers to the last bit):

    import revreplay
    p = revreplay.params("reference", {"learn.tau_e": 0.2})        # resolved parameters (dict)
    t = revreplay.param_table()                                     # key, value, unit, range, doc
    df = revreplay.run(replay=True, tau_e=0.04, eta=1, trials=20, experiments=8,
                       body="kinematic", integrator="euler", progress=True)  # pandas.DataFrame
    df.attrs["run"]["simulated_seconds"], df.attrs["config_sha256"]  # provenance, as manifest.json
    tr = revreplay.trace(trajectory)                                # dict of numpy arrays
    env = revreplay.MazeEnv(seed=1)                                 # Gymnasium env on the same robot
    revreplay.plot.learning_curves(df)                              # time to goal per trial
    revreplay.animate(df.attrs["activity"][0], trial=2, out="t.gif")  # with record_activity=True

Bad parameters raise ValueError with the command line's message; an integration failure raises
revreplay.NumericalError. Long calls release the GIL and stop cleanly on Ctrl-C (run raises
revreplay.Interrupted, a KeyboardInterrupt, with the finished experiments). Parameter keys and
their ranges: revreplay.param_table(), ``revreplay params`` on the command line, docs/parameters.md.
"""
from __future__ import annotations

import hashlib
import json
import sys
import time

import numpy as np

from . import _args as A
from ._args import _core

__all__ = ["params", "param_table", "trace", "run", "MazeEnv", "NumericalError", "Interrupted", "animate", "plot",
           "results", "spaces", "__version__", "CELL_GRID", "cell_grid"]

if _core is not None:
    __version__ = _core.__version__
    git_revision = _core.git_revision
    NumericalError = _core.NumericalError
    N_PLACE = _core.n_place
    N_ACTION = _core.n_action
else:
    try:
        from ._version import __version__, git_revision  # written by the build (CMake)
    except ImportError:
        __version__ = git_revision = None

    class NumericalError(ArithmeticError):
        """An integration failure (raised by the compiled core, which is not built here)."""

    N_PLACE, N_ACTION = 100, 72

# The place cells' grid: CELL_GRID[row, col] is the cell at grid row `row` (0 north) and column
# `col` (0 west), so cell = row * 10 + col; the centres (x, y, m) are trace()["cells"],
# activity["cells"] and MazeEnv.cells. N_PLACE, N_ACTION and CELL_GRID are the default network's
# (place.grid_n = 10, action.count = 72); every array follows the parameters of its call, and
# cell_grid(n) is the grid of place.grid_n = n (cell = row * n + col).
CELL_GRID = np.arange(100).reshape(10, 10)


def cell_grid(n=10):
    """cell_grid(n)[row, col]: the place cell at grid row `row` (0 north) and column `col` (0 west)
    of the n x n grid (place.grid_n = n): row * n + col."""
    n = int(n)
    return np.arange(n * n).reshape(n, n)
CELL_ORDER = "cell = row * 10 + col; row 0 is the northernmost (largest y), col 0 the westernmost (smallest x)"


class Interrupted(KeyboardInterrupt):
    """Ctrl-C (or a signal handler's exception) stopped run(): `.result` is the DataFrame of the
    experiments that finished, with the same attrs (attrs["run"]["interrupted"] is True)."""

    def __init__(self, result):
        run_ = result.attrs.get("run", {})
        super().__init__("run interrupted: %d of %d experiments finished (this exception's .result holds them)"
                         % (run_.get("completed", 0), run_.get("experiments", 0)))
        self.result = result


def params(preset: str = "reference", overrides: dict | None = None, **shortcuts) -> dict:
    """Every parameter of a preset after overrides, as a dict {"section.key": value}.

    preset     "reference" (the published implementation), "paper" (the paper's text) or the
               path of an .ini file.
    overrides  {"learn.tau_e": 0.2, "replay.enabled": False, ...}: any key of ``revreplay params``.
    shortcuts  replay=, tau_e=, eta=, body=, integrator=, method=, precond=, dt=, rtol=, atol= (the
               command line's --replay, --tau-e, ...; the table is src/experiment/arguments.hpp).
    Units, ranges and meanings: param_table().
    Raises TypeError for an unknown keyword or a value of the wrong type for its parameter (a
    float for an integer, a number for a bool), ValueError naming the key and the allowed range
    for a bad key or value, or for a key given twice (as an override and a shortcut, or under two
    spellings).
    """
    core = A.need_core()
    A.unknown_keywords("params", shortcuts, params)
    preset = A.text_arg("params", "preset", preset)
    return json.loads(core.params_json(preset, A.overrides("params", overrides, shortcuts)))


def param_table(preset: str = "reference", overrides: dict | None = None, **shortcuts):
    """Every parameter as a pandas.DataFrame, one row each in the parameter table's order: key,
    value (as params() resolves it for these arguments), unit ("" for none), range (the allowed
    range or choices, as the command line's messages give it), default (the table's, as text),
    kind (real, integer, boolean, choice, trials: a range of trials such as "5-10") and doc (its
    meaning). Arguments as params()."""
    import pandas as pd

    values = params(preset, overrides, **shortcuts)
    rows = [{"key": key, "value": values[key], "unit": unit, "range": allowed, "default": default, "kind": kind,
             "doc": doc} for key, kind, unit, default, allowed, doc in A.need_core().param_table()]
    return pd.DataFrame(rows, columns=["key", "value", "unit", "range", "default", "kind", "doc"])


def _provenance(command, preset, ov, seed, config_text):
    """What a manifest.json of `command` records of the inputs (docs/cli.md), for attrs."""
    overrides_ = {}
    for item in ov:
        spelling, value = item.split("=", 1)
        overrides_[_core.param_key(spelling) or spelling.strip()] = value
    build = json.loads(_core.build_json())
    return {"tool": "revreplay", "command": command, "build": build, "version": build["version"],
            "git_revision": build["git_revision"], "preset": preset, "overrides": overrides_, "seed": seed,
            "params_sha256": hashlib.sha256(config_text.encode()).hexdigest(), "config": json.loads(config_text)}


def trace(trajectory, weights=None, preset: str = "reference", integrator: str | None = None,
          sample_dt: float = 0.01, seed: int | None = 1, overrides: dict | None = None,
          snapshot_at=None, resample: bool = False, **shortcuts) -> dict:
    """The network driven along a prescribed trajectory (``revreplay trace`` without files).

    trajectory  array (n, 5): t, x, y, theta, reward (reward +1 at the goal, -1 at a wall, else 0),
                as in a trajectory CSV; checked like one (messages name its CSV line, row k = line k + 2).
    weights     initial weights, array (72, 100) (action cell x place cell); default: drawn from seed.
    integrator  "cvode" (default of the presets) or "euler" (with the reference preset: the
                published 10 ms stepper).
    preset      "reference", "paper" or an .ini path; overrides: {"key": value} as in params();
                shortcuts: replay=, tau_e=, eta=, dt=, rtol=, atol=, method=, precond= as in params().
    sample_dt   sampling interval (s). The published stepper records at most one sample per
                iteration: sample_dt must be a whole number of numerics.dt there (else ValueError).
    seed        initial weights and decision sampling (an integer in [0, 2**63 - 1]; None: fresh
                entropy, recorded in attrs["seed"]).
    snapshot_at times at which weights and eligibility are also returned.
    resample    the published stepper reads row n as iteration n (numerics.dt apart): rows on
                another grid are refused (ValueError) unless resample=True, which resamples them
                onto the dt grid (the pose interpolant, each row's reward; attrs["run"]
                ["resampled_from_rows"] says from how many rows). Other integrators interpolate.
    Raises TypeError for an unknown keyword or an argument of the wrong type, ValueError for a bad
    trajectory (naming its row) or an argument out of range, NumericalError if a value turns
    non-finite.
    Returns a dict of numpy arrays: t (T), rates, currents, psi, stp_d, stp_f, place_input (T, N),
    action_mean (y~) and action (y) (T, A), weights_final and elig_final (A, N), event_t and
    event_name (the events), snapshots [(t, W, e)], stats, cells (N, 2: the place cells' field
    centres, m; column j of the (T, N) arrays is cell j, cell_grid(place.grid_n) gives the grid
    order) and
    attrs (what `revreplay trace`'s manifest.json records: build, preset, overrides, seed,
    config, params_sha256, run: integrator, samples, sample_dt, simulated_seconds,
    exploration_seconds, reward_seconds, wall_seconds, real_time_factor). Equal, bit for bit, to
    the CSVs ``revreplay trace`` writes for the same trajectory and arguments.
    """
    f, core = "trace", A.need_core()
    A.unknown_keywords(f, shortcuts, trace)
    preset = A.text_arg(f, "preset", preset)
    ov = A.overrides(f, overrides, dict(shortcuts, integrator=integrator))
    seed = A.seed_or_entropy(f, seed)
    sample_dt = A.real(f, "sample_dt", sample_dt)
    resample = A.boolean(f, "resample", resample)
    if snapshot_at is not None and not hasattr(snapshot_at, "__iter__"):
        raise TypeError("%s(): snapshot_at must be a sequence of times, not %s" % (f, A.what(snapshot_at)))
    snaps = [] if snapshot_at is None else [A.real(f, "snapshot_at[%d]" % k, v) for k, v in enumerate(snapshot_at)]
    traj = np.ascontiguousarray(trajectory, dtype=np.float64)
    w = None if weights is None else np.ascontiguousarray(weights, dtype=np.float64)
    out = core.trace(preset, ov, traj, w, seed, sample_dt, snaps, resample)
    attrs = _provenance("trace", preset, ov, seed, out.pop("config"))
    attrs["snapshot_at"] = snaps
    attrs["run"] = out.pop("run")
    out["attrs"] = attrs
    return out


def _progress(progress, total, total_trials):
    """run()'s progress: None, or (tick(done, trials_done, elapsed), finish(done, elapsed))."""
    if progress is None or progress is False:
        return None
    if progress is True:
        try:
            from tqdm.auto import tqdm
        except ImportError:
            tqdm = None
        if tqdm is not None:
            bar = tqdm(total=total, unit="experiment", desc="revreplay.run")

            def show(done, total_, eta):
                bar.update(done - bar.n)
        else:
            def show(done, total_, eta):
                end = "\n" if done == total_ else ""
                sys.stderr.write("\rrevreplay.run: %d/%d experiments%s%s" % (
                    done, total_, "" if eta is None else ", ETA %.0f s" % eta, end))
                sys.stderr.flush()
            bar = None
    elif callable(progress):
        show, bar = progress, None
    else:
        raise TypeError("run(): progress must be True, False, None or a callable f(done, total, eta_s), not %s"
                        % A.what(progress))
    reported = [None]

    def tick(done, trials_done, elapsed):
        if done == reported[0]:
            return
        reported[0] = done
        eta = None if trials_done == 0 else elapsed * (total_trials - trials_done) / trials_done
        show(done, total, 0.0 if done == total else eta)

    def finish(done, trials_done, elapsed):
        try:
            tick(done, trials_done, elapsed)
        finally:
            if bar is not None:
                bar.close()

    return tick, finish


def run(preset: str = "reference", replay: bool | None = None, tau_e: float | None = None,
        eta: float | None = None, trials: int = 20, experiments: int = 40, seed: int | None = 1,
        body: str | None = None, integrator: str | None = None, threads: int | None = None,
        overrides: dict | None = None, record_activity: bool = False, activity_dt: float = 0.01,
        record_weights: bool = False, progress=None, **shortcuts):
    """Independent experiments of the water-maze task (``revreplay run`` without files).

    preset         "reference", "paper" or an .ini path; overrides: {"key": value} as in params().
    replay         replay on (True) or off (False); default: the preset's. Which replay:
                   overrides={"replay.mechanism": "reverse" | "forward" | "shuffled" | "none"}.
    tau_e, eta     eligibility-trace time constant (s) and learning rate; default: the preset's.
    trials         trials per experiment; experiments: independent experiments (new random weights).
    seed           seed of every random stream (experiment k's streams depend on (seed, k) only);
                   None: fresh entropy (the seed drawn is df.attrs["seed"]). trials, experiments,
                   seed and threads are integers (not floats, not bools) in the command line's
                   ranges: [1, 100000], [1, 10000000], [0, 2**63 - 1], [1, 1024].
    body           "ode" (the rigid-body MiRo, default) or "kinematic".
    integrator     "cvode" (default) or "euler" (reference preset: the published 10 ms loop).
    threads        worker threads (default: the CPUs this process may use, capped by
                   SLURM_CPUS_PER_TASK); results do not depend on it.
    record_activity  also record pose, place-cell rates and the action population vector every
                   activity_dt seconds of the experiment clock, in every phase, with the events:
                   df.attrs["activity"][k] is a dict of numpy arrays for experiment k (trial, t,
                   pose (T, 3), reward, action (T, 2): angle and magnitude, rates (T, 100),
                   event_trial, event_t, event_name, cells (100, 2), goals (trials, 2), config)
                   that revreplay.animate draws. With CVODE, recording moves event times within the
                   solver tolerance (see docs/cli.md); the published loop and Euler are unchanged.
    record_weights also record the weights: df.attrs["weights"][k] is an array (trials + 1, 72, 100),
                   the initial weights and those after each trial (--record-weights' files).
    progress       True: a progress bar (tqdm if installed, else a line on stderr); a callable:
                   called as progress(done, total, eta_s) with the experiments finished (done or
                   failed), their number and the estimated seconds left (None until a trial is
                   done): once as the run starts, whenever done changes (looked at every 50 ms),
                   and last with done == total; None or False: nothing.
    Returns a pandas.DataFrame with the columns of trials.csv (experiment, trial, time_to_goal_s,
    timed_out, wall_hits, random_walk_fraction, mean_action_magnitude, replays, robot_time_s,
    pinned_s, goal_x, goal_y, replays_disrupted), equal bit for bit to ``revreplay run``'s
    trials.csv for the same arguments; revreplay.results reads and summarises it (last-10 mean, stuck, comparisons).
    time_to_goal_s and robot_time_s count exploration only; the time simulated in every phase
    (reward periods, wall manoeuvres) is df.attrs["run"]["simulated_seconds"].
    df.attrs holds what `revreplay run`'s manifest.json records: build (version, git_revision),
    preset, overrides, seed, config_sha256 (the digest of the resolved configuration, as the
    manifest's and provenance.json's), config (every resolved parameter) and run (experiments,
    trials, threads, completed, failed, interrupted, the recordings, simulated_seconds,
    wall_seconds, real_time_factor and real_time_factor_per_thread); and failures
    [(experiment, message)] (experiments stopped by a numerical failure, absent from the rows).
    Raises TypeError for an unknown keyword or an argument of the wrong type, ValueError for a
    bad or out-of-range value or a key given twice (see params()). The GIL is released while
    it runs; Ctrl-C raises revreplay.Interrupted (a KeyboardInterrupt) whose .result is the
    DataFrame of the experiments that finished.
    """
    import pandas as pd

    f, core = "run", A.need_core()
    A.unknown_keywords(f, shortcuts, run)
    preset = A.text_arg(f, "preset", preset)
    ov = A.overrides(f, overrides, dict(shortcuts, replay=replay, tau_e=tau_e, eta=eta, body=body,
                                        integrator=integrator))
    trials, experiments = (A.integer(f, n, v) for n, v in (("trials", trials), ("experiments", experiments)))
    seed = A.seed_or_entropy(f, seed)
    threads = core.default_threads() if threads is None else A.integer(f, "threads", threads)
    record_activity = A.boolean(f, "record_activity", record_activity)
    record_weights = A.boolean(f, "record_weights", record_weights)
    activity_dt = A.real(f, "activity_dt", activity_dt)
    total_trials = trials * experiments if isinstance(trials, int) and isinstance(experiments, int) else 0
    reporter = _progress(progress, experiments, total_trials)
    started = time.monotonic()
    if reporter is not None:
        reporter[0](0, 0, 0.0)
    out = core.run(preset, ov, trials, experiments, seed, threads, record_activity, activity_dt, record_weights,
                   None if reporter is None else reporter[0])
    df = pd.DataFrame(out["columns"])
    attrs = _provenance("run", preset, ov, seed, out["config"])
    attrs["config_sha256"] = out["config_sha256"]
    wall, simulated = out["wall_seconds"], out["simulated_seconds"]
    attrs["run"] = {
        "experiments": experiments, "trials": trials, "threads": threads, "completed": out["completed"],
        "failed": len(out["failures"]), "interrupted": bool(out["interrupted"]), "record_trajectory": False,
        "record_weights": record_weights, "record_activity": record_activity, "wall_seconds": wall,
        "simulated_seconds": simulated, "real_time_factor": simulated / wall if wall > 0 else 0.0,
        "real_time_factor_per_thread": simulated / wall / min(threads, max(1, experiments)) if wall > 0 else 0.0}
    attrs["failures"] = list(out["failures"])
    attrs["finished"] = list(out["done"])
    if record_activity:
        goals = df.groupby(["experiment", "trial"])[["goal_x", "goal_y"]].first() if len(df) else None
        for k, a in enumerate(out["activity"]):
            if a:
                a["config"] = attrs["config"]
                a["goals"] = goals.loc[k].to_numpy()
        attrs["activity"] = list(out["activity"])
    if record_weights:
        attrs["weights"] = list(out["weights"])
    df.attrs.update(attrs)
    if reporter is not None:
        done = out["completed"] + len(out["failures"])
        reporter[1](experiments if not out["interrupted"] else done, 0, time.monotonic() - started)
    err = out["error"]
    if err is not None:
        if isinstance(err, KeyboardInterrupt):
            raise Interrupted(df) from err
        try:
            err.result = df
        except AttributeError:
            pass
        raise err
    return df


def animate(activity, trial: int = 1, out: str | None = None, at: float | None = None, raster: str | None = None,
            fps: float = 20.0, speed: float = 1.0, t_from: float | None = None, t_to: float | None = None,
            dpi: int = 100):
    """Draw one trial of a recorded experiment, as `revreplay animate` does (experiments/animate.py).

    activity  df.attrs["activity"][k] of revreplay.run(..., record_activity=True) (it carries its
              cells, goals and config), or a run directory of `revreplay run --record-activity`
              (then: experiment 0; give activity=(directory, k) for experiment k).
    trial     the trial (1 = the first).
    out       FILE.mp4 or FILE.gif: the animation (fps frames per video second, speed simulated
              seconds per video second, from t_from to t_to seconds of trial time); FILE.png with
              at=T: the frame at trial time T.
    raster    FILE.png: the replay raster of the trial's first goal visit.
    Returns the path written. Bad input (no such trial, a suffix, a span) raises ValueError.
    """
    import types

    from . import animation

    f = "animate"
    trial = A.integer(f, "trial", trial)
    dpi = A.integer(f, "dpi", dpi)
    fps, speed = A.real(f, "fps", fps), A.real(f, "speed", speed)
    t_from, t_to, at = (None if v is None else A.real(f, n, v) for n, v in (("t_from", t_from), ("t_to", t_to), ("at", at)))
    if (out is None) == (raster is None):
        raise TypeError("animate(): give exactly one of out= and raster=")
    if isinstance(activity, (str, tuple)) or hasattr(activity, "__fspath__"):
        run_dir, k = activity if isinstance(activity, tuple) else (activity, 0)
        d = animation.load_experiment(str(run_dir), int(k))
        try:  # the trial's goal: trials.csv, the task's own record
            goal = results.trial_goal(str(run_dir), int(k), trial)
        except (OSError, LookupError, ValueError) as e:  # no trials.csv, no such trial, no goal columns
            raise ValueError("animate(): %s" % (e.args[0] if isinstance(e, KeyError) and e.args else e)) from None
        cfg = dict(animation.read_config(str(run_dir)), goal_x=goal[0], goal_y=goal[1])
    else:
        if not isinstance(activity, dict) or "rates" not in activity:
            raise TypeError("animate(): activity must be a run's activity dict (df.attrs['activity'][k]) or a run "
                            "directory, not %s" % A.what(activity))
        if not activity:
            raise ValueError("animate(): this experiment has no activity (it failed or did not finish)")
        d = animation.activity_rows(activity)
        goals = np.asarray(activity["goals"])
        if not 1 <= trial <= len(goals):
            raise ValueError("animate(): trial %d is not in this experiment (trials 1 to %d)" % (trial, len(goals)))
        cfg = animation.activity_config(activity["config"], goals[trial - 1])
    k = int(d.get("experiment", 0))
    tr = animation.Trial(d, k, trial)
    args = types.SimpleNamespace(out=out, raster=raster, frame_png=None, at=at, fps=fps, speed=speed, t_from=t_from,
                                 t_to=t_to, dpi=dpi, quiet=True)
    import matplotlib

    matplotlib.use("Agg")
    if raster is not None:
        animation.raster(tr, cfg, args)
        return raster
    if str(out).lower().endswith(".png"):
        if at is None:
            raise TypeError("animate(): a .png frame needs at= (trial seconds)")
        args.frame_png, args.out = out, None
        animation.frame_png(tr, cfg, args)
    else:
        animation.animate(tr, cfg, args)
    return out


from . import plot, results, spaces  # noqa: E402  (pure Python: plots, reading and summarising outputs)
from .env import MazeEnv  # noqa: E402
