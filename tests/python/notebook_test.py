"""What a notebook user reads from the module (issue 26): progress (callback calls counted, the
bar and the plain line), provenance in df.attrs and trace()["attrs"] equal to the command line's
manifest.json, Ctrl-C returning the finished experiments, weights from run and MazeEnv, cell
centres and grid order, param_table, HDF5 attributes read back with h5py (integers as integers),
an Euler trace off the 10 ms grid refused or resampled, sample_dt honoured or refused, pictures
(revreplay.animate, revreplay.plot.learning_curves).

    PYTHONPATH=build/python /usr/bin/python3 tests/python/notebook_test.py <revreplay binary> <source dir>
"""
import io
import json
import os
import signal
import subprocess
import sys
import tempfile
import textwrap
import unittest
from contextlib import redirect_stderr

import numpy as np
import pandas as pd

import revreplay

BIN = SRC = None
FAST = dict(body="kinematic", integrator="euler")
FAST_CLI = ["--body", "kinematic", "--integrator", "euler"]


def cli(*args):
    r = subprocess.run([BIN, *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError(f"revreplay {' '.join(args)} -> {r.returncode}: {r.stderr}")
    return r


def manifest(path):
    with open(path) as f:
        return json.load(f)


class Progress(unittest.TestCase):
    def test_callback_calls_counted(self):
        calls = []
        df = revreplay.run(experiments=5, trials=6, threads=1, progress=lambda *a: calls.append(a), **FAST)
        done = [c[0] for c in calls]
        self.assertEqual(done[0], 0)                      # once as the run starts
        self.assertEqual(done[-1], 5)                     # last with done == total
        self.assertTrue(all(b > a for a, b in zip(done, done[1:])), done)  # then whenever done changes
        self.assertLessEqual(len(calls), 6)
        self.assertGreaterEqual(len(calls), 2)
        self.assertTrue(all(c[1] == 5 for c in calls))
        self.assertIsNone(calls[0][2])                    # no ETA before a trial is done
        self.assertEqual(calls[-1][2], 0.0)
        for _, _, eta in calls[1:-1]:
            self.assertTrue(eta is None or eta >= 0)
        self.assertEqual(df.experiment.nunique(), 5)

    def test_bar_and_plain_line(self):
        err = io.StringIO()
        with redirect_stderr(err):
            revreplay.run(experiments=2, trials=2, progress=True, **FAST)  # tqdm (python3-tqdm) or the line
        self.assertIn("2/2", err.getvalue())
        code = ("import sys; sys.modules['tqdm'] = None; import revreplay; "
                "revreplay.run(experiments=2, trials=2, progress=True, body='kinematic', integrator='euler')")
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=os.environ)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("revreplay.run: 2/2 experiments", r.stderr)

    def test_bad_progress_and_callback_errors(self):
        for bad in (1, "yes", 0.5):
            with self.assertRaisesRegex(TypeError, "progress"):
                revreplay.run(experiments=1, trials=1, progress=bad, **FAST)

        def boom(done, total, eta):
            if done:
                raise RuntimeError("stop here")
        with self.assertRaisesRegex(RuntimeError, "stop here") as e:
            revreplay.run(experiments=30, trials=5, threads=1, progress=boom, **FAST)
        self.assertGreater(len(e.exception.result), 0)   # the finished experiments come with it


class Provenance(unittest.TestCase):
    def test_run_attrs_equal_the_manifest(self):
        with tempfile.TemporaryDirectory() as d:
            cli("run", "--out", d + "/r", "--quiet", "--experiments", "3", "--trials", "3", "--seed", "4", "--tau-e",
                "0.04", "--eta", "1", "--threads", "1", *FAST_CLI)
            m = manifest(d + "/r/manifest.json")
        df = revreplay.run(experiments=3, trials=3, seed=4, tau_e=0.04, eta=1, threads=1, **FAST)
        a = df.attrs
        for key in ("tool", "preset", "overrides", "seed", "config_sha256", "config", "build"):
            self.assertEqual(a[key], m[key], key)
        self.assertEqual((a["version"], a["git_revision"]), (m["build"]["version"], m["build"]["git_revision"]))
        for key in ("experiments", "trials", "threads", "completed", "failed", "interrupted", "record_trajectory",
                    "record_weights", "record_activity", "simulated_seconds"):
            self.assertEqual(a["run"][key], m["run"][key], key)
        r = a["run"]
        self.assertGreater(r["wall_seconds"], 0)
        self.assertAlmostEqual(r["real_time_factor"], r["simulated_seconds"] / r["wall_seconds"])
        # simulated time counts every phase; robot_time_s only exploration
        self.assertGreater(r["simulated_seconds"], df.robot_time_s.sum())

    def test_trace_attrs_equal_the_manifest(self):
        traj = os.path.join(SRC, "validation/trajectories/winding_two_goals.csv")
        with tempfile.TemporaryDirectory() as d:
            cli("trace", "--trajectory", traj, "--out", d + "/t", "--seed", "2", "--tau-e", "0.2")
            m = manifest(d + "/t/manifest.json")
        tr = revreplay.trace(np.loadtxt(traj, delimiter=",", skiprows=1), seed=2, tau_e=0.2)
        a = tr["attrs"]
        for key in ("tool", "command", "preset", "overrides", "seed", "config", "build"):
            self.assertEqual(a[key], m[key], key)
        for key in ("integrator", "samples", "pose_jumps", "sample_dt", "simulated_seconds", "exploration_seconds",
                    "reward_seconds"):
            self.assertEqual(a["run"][key], m["run"][key], key)
        self.assertGreater(a["run"]["real_time_factor"], 0)

    def test_seed_none_is_fresh_entropy_and_recorded(self):
        a = revreplay.run(experiments=1, trials=2, seed=None, **FAST)
        b = revreplay.run(experiments=1, trials=2, seed=a.attrs["seed"], **FAST)
        pd.testing.assert_frame_equal(a, b)
        self.assertNotEqual(revreplay.run(experiments=1, trials=1, seed=None, **FAST).attrs["seed"], a.attrs["seed"])

    def test_ctrl_c_raises_with_the_finished_experiments(self):
        code = textwrap.dedent("""
            import sys, pandas, revreplay
            def said(done, total, eta):  # the parent interrupts once two experiments are done
                if done == 2:
                    print("two done", flush=True)
            try:
                revreplay.run(experiments=400, trials=20, threads=1, body="kinematic", integrator="euler",
                              progress=said)
            except revreplay.Interrupted as e:
                df = e.result
                assert isinstance(e, KeyboardInterrupt)
                assert df.attrs["run"]["interrupted"], df.attrs["run"]
                done = df.attrs["run"]["completed"]
                assert done == df.experiment.nunique() and 0 < done < 400, done
                assert sorted(set(df.experiment)) == df.attrs["finished"]
                assert (df.groupby("experiment").size() == 20).all()
                print("finished", done); sys.exit(0)
            sys.exit(1)
        """)
        p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env=os.environ)
        first = p.stdout.readline()  # (after the imports and two experiments, however slow the machine)
        self.assertEqual(first.strip(), "two done")
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=60)
        self.assertEqual(p.returncode, 0, out + err)
        self.assertIn("finished", out)


class Recordings(unittest.TestCase):
    def test_weights_equal_the_cli_files(self):
        with tempfile.TemporaryDirectory() as d:
            cli("run", "--out", d + "/r", "--quiet", "--experiments", "2", "--trials", "2", "--record-weights", *FAST_CLI)
            df = revreplay.run(experiments=2, trials=2, record_weights=True, **FAST)
            self.assertEqual(df.attrs["config_sha256"], manifest(d + "/r/manifest.json")["config_sha256"])
            for k in range(2):
                w = df.attrs["weights"][k]
                self.assertEqual(w.shape, (3, 72, 100))
                for n in range(3):
                    f = np.loadtxt(f"{d}/r/weights/exp_{k:05d}_trial_{n:02d}.csv", delimiter=",")
                    np.testing.assert_array_equal(w[n], f)
        plain = revreplay.run(experiments=2, trials=2, **FAST)
        pd.testing.assert_frame_equal(plain, df)  # recording changes nothing
        # MazeEnv's experiment with seed s is run's experiment 0 of seed s: the same initial weights
        with revreplay.MazeEnv(seed=1, **FAST) as env:
            env.reset()
            np.testing.assert_array_equal(env.weights, df.attrs["weights"][0][0])

    def test_cells_and_grid_order(self):
        tr = revreplay.trace(np.column_stack([np.arange(101) * 0.01, np.linspace(-0.5, 0.5, 101), np.zeros((101, 3))]),
                             integrator="euler")
        c = tr["cells"]
        self.assertEqual(c.shape, (100, 2))
        # cell = row * 10 + col, row 0 north, col 0 west (docs/cli.md, CELL_GRID)
        g = revreplay.CELL_GRID
        self.assertTrue(np.all(np.diff(c[g[0], 0]) > 0))   # along a row: west to east
        self.assertTrue(np.all(np.diff(c[g[:, 0], 1]) < 0))  # down a column: north to south
        with tempfile.TemporaryDirectory() as d:
            cli("run", "--out", d + "/r", "--quiet", "--experiments", "1", "--trials", "1", "--record-activity", *FAST_CLI)
            cells = pd.read_csv(d + "/r/activity/cells.csv", float_precision="round_trip")
        np.testing.assert_array_equal(c, cells[["x", "y"]].to_numpy())
        a = revreplay.run(experiments=1, trials=2, record_activity=True, **FAST).attrs["activity"][0]
        np.testing.assert_array_equal(a["cells"], c)
        self.assertEqual(a["goals"].shape, (2, 2))

    def test_param_table(self):
        t = revreplay.param_table(tau_e=0.2)
        self.assertEqual(list(t.columns), ["key", "value", "unit", "range", "default", "kind", "doc"])
        row = t.set_index("key").loc["learn.tau_e"]
        self.assertEqual((row.value, row.unit, row.range), (0.2, "s", "(0, 10000]"))
        self.assertIn("eligibility", row.doc)
        self.assertEqual(len(t), len(revreplay.params()))
        self.assertEqual(t.set_index("key").loc["place.rate_max"].unit, "Hz")


class Hdf5Attributes(unittest.TestCase):
    def test_every_dataset_describes_itself(self):
        import h5py
        traj = os.path.join(SRC, "validation/trajectories/winding_two_goals.csv")
        with tempfile.TemporaryDirectory() as d:
            cli("run", "--out", d + "/r", "--quiet", "--experiments", "1", "--trials", "2", "--record-activity", "--format",
                "hdf5", *FAST_CLI)
            cli("trace", "--trajectory", traj, "--out", d + "/t", "--format", "hdf5", "--snapshot-at", "5")
            for path in (d + "/r/activity/exp_00000.h5", d + "/t/trace.h5"):
                with h5py.File(path, "r") as f:
                    def visit(name, obj):
                        if isinstance(obj, h5py.Dataset):
                            self.assertIn("description", obj.attrs, name)
                            units = obj.attrs["units"]
                            self.assertEqual(len(units), obj.shape[1] if obj.ndim == 2 else 1, name)
                            if "columns" in obj.attrs:
                                self.assertEqual(len(obj.attrs["columns"]), obj.shape[1], name)
                    f.visititems(visit)
                    self.assertIsInstance(f.attrs["n_place"], np.integer)
                    cells = revreplay.trace(np.column_stack([np.arange(3) * 0.01, np.zeros((3, 4))]),
                                            integrator="euler")["cells"]
                    if "cells" in f:  # activity: a dataset; trace.h5: root attributes (its datasets are the CSVs')
                        np.testing.assert_array_equal(f["cells"][()], cells)
                        self.assertIn("row 0 is the north", f["cells"].attrs["cell_order"])
                    else:
                        np.testing.assert_array_equal(np.column_stack([f.attrs["cell_x"], f.attrs["cell_y"]]), cells)
                        self.assertIn("row 0 is the north", f.attrs["cell_order"])
                    self.assertIn("reward_on: a reward period begins (the first row of a run of +1 rows)",
                                  list(f["events/name"].attrs["codes"]))
            with h5py.File(d + "/r/activity/exp_00000.h5", "r") as f:
                self.assertIsInstance(f.attrs["experiment"], np.integer)  # an integer, not a float
                self.assertEqual(f.attrs["experiment"], 0)
                self.assertEqual(list(f["pose"].attrs["columns"]), ["x", "y", "theta"])
                self.assertEqual(list(f["pose"].attrs["units"]), ["m", "m", "rad"])
                self.assertEqual(list(f["reward"].attrs["codes"]),
                                 ["-1: wall manoeuvre", "0: exploring", "1: reward period at the goal"])
                self.assertEqual(list(f["rates"].attrs["columns"])[:2], ["r0", "r1"])
            with h5py.File(d + "/t/trace.h5", "r") as f:
                self.assertEqual(list(f["rates"].attrs["units"])[0], "Hz")
                self.assertEqual(list(f["rates"].attrs["columns"])[99], "rate_99")
                self.assertEqual(list(f["weights_t5"].attrs["rows"])[71], "action_71")


class EulerTraceGrid(unittest.TestCase):
    def traj(self, dt, n=60):
        t = np.arange(n) * dt
        return np.column_stack([t, np.linspace(-0.5, 0.3, n), np.zeros(n), np.zeros(n), np.zeros(n)])

    def test_rows_off_the_grid_are_refused_or_resampled(self):
        with self.assertRaisesRegex(ValueError, r"rows 0 and 1 are 0.05 s apart.*resample=True"):
            revreplay.trace(self.traj(0.05), integrator="euler")
        tr = revreplay.trace(self.traj(0.05), integrator="euler", resample=True)
        self.assertEqual(tr["attrs"]["run"]["resampled_from_rows"], 60)
        self.assertEqual(tr["attrs"]["run"]["rows"], 296)             # 2.95 s at 10 ms
        np.testing.assert_allclose(np.diff(tr["t"]), 0.01, rtol=1e-9)
        same = revreplay.trace(self.traj(0.01), integrator="euler", resample=True)  # on the grid: as given
        self.assertEqual(same["attrs"]["run"]["resampled_from_rows"], 0)
        revreplay.trace(self.traj(0.05))  # CVODE interpolates: any rows

    def test_sample_dt_honoured_or_refused(self):
        tr = revreplay.trace(self.traj(0.01), integrator="euler", sample_dt=0.05)
        np.testing.assert_allclose(np.diff(tr["t"]), 0.05, rtol=1e-9)
        for bad in (0.005, 0.015):
            with self.assertRaisesRegex(ValueError, "sample_dt .* whole number of numerics.dt"):
                revreplay.trace(self.traj(0.01), integrator="euler", sample_dt=bad)
        with self.assertRaises(TypeError):
            revreplay.trace(self.traj(0.01), integrator="euler", resample=1)


class Pictures(unittest.TestCase):
    def test_animate_and_learning_curves(self):
        import matplotlib
        matplotlib.use("Agg")
        df = revreplay.run(experiments=2, trials=2, record_activity=True, **FAST)
        with tempfile.TemporaryDirectory() as d:
            a = df.attrs["activity"][0]
            self.assertEqual(revreplay.animate(a, trial=2, out=d + "/f.png", at=1.0), d + "/f.png")
            revreplay.animate(a, trial=2, raster=d + "/r.png")
            revreplay.animate(a, trial=1, out=d + "/a.gif", t_from=0, t_to=1, fps=5)
            for name in ("f.png", "r.png", "a.gif"):
                self.assertGreater(os.path.getsize(os.path.join(d, name)), 1000)
            with self.assertRaisesRegex(ValueError, "trial 3"):
                revreplay.animate(a, trial=3, out=d + "/x.png", at=0)
            cli("run", "--out", d + "/r", "--quiet", "--experiments", "2", "--trials", "2", "--record-activity", *FAST_CLI)
            revreplay.animate((d + "/r", 1), trial=2, out=d + "/dir.png", at=1.0)  # a run directory, experiment 1
            self.assertGreater(os.path.getsize(d + "/dir.png"), 1000)
            with self.assertRaisesRegex(ValueError, "no trial 3 of experiment 1"):  # bad input: a ValueError here too
                revreplay.animate((d + "/r", 1), trial=3, out=d + "/x.png", at=0)
            ax = revreplay.plot.learning_curves({"one": df, "two": df})
            self.assertEqual(ax.get_ylim()[0], 0)
            self.assertLessEqual(ax.get_ylim()[1], 1.05 * df.attrs["config"]["trial.timeout"])
            self.assertGreaterEqual(ax.get_ylim()[1], df.time_to_goal_s.groupby(df.trial).quantile(0.75).max())
            self.assertEqual(ax.get_xlabel(), "trial")
            ax.figure.savefig(d + "/c.png")


if __name__ == "__main__":
    BIN, SRC = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    unittest.main(argv=[sys.argv[0], "-v"])
