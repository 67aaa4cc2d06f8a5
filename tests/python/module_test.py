"""The Python module against the command line: the same arguments give the same numbers, bit for
bit; bad input raises ValueError with the command line's message; MazeEnv driven by the
network's own decisions reproduces `run`; Ctrl-C interrupts a long call.

    PYTHONPATH=build/python /usr/bin/python3 tests/python/module_test.py <revreplay binary> <source dir>
"""
import os
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
import unittest

import numpy as np
import pandas as pd

import revreplay

BIN = SRC = None
TRAJ = None


def cli(*args):
    r = subprocess.run([BIN, *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError(f"revreplay {' '.join(args)} -> {r.returncode}: {r.stderr}")
    return r


def cli_error(*args):
    r = subprocess.run([BIN, *args], capture_output=True, text=True)
    return r.returncode, r.stderr


def load(path):
    return np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


class Params(unittest.TestCase):
    def test_round_trip_and_manifest(self):
        for preset in ("reference", "paper"):
            p = revreplay.params(preset)
            self.assertGreater(len(p), 50)
            self.assertEqual(revreplay.params(preset, p), p)  # every value fed back: unchanged
        p = revreplay.params("reference", {"learn.tau_e": 0.2, "replay.enabled": False}, eta=0.5)
        self.assertEqual((p["learn.tau_e"], p["replay.enabled"], p["learn.eta"]), (0.2, False, 0.5))
        with tempfile.TemporaryDirectory() as d:
            cli("run", "--out", d + "/r", "--experiments", "1", "--trials", "1", "--body", "kinematic",
                "--integrator", "euler", "--tau-e", "0.2", "--quiet")
            import json
            with open(d + "/r/manifest.json") as f:
                m = json.load(f)
        self.assertEqual(m["config"], revreplay.params(tau_e=0.2, body="kinematic", integrator="euler"))

    def test_bad_input_raises_the_cli_message(self):
        for key, value, flag in (("learn.tau_x", 1, "--set"), ("learn.tau_e", -1, "--set"),
                                 ("replay.enabled", "maybe", "--set")):
            with self.assertRaises(ValueError) as e:
                revreplay.params("reference", {key: value})
            code, err = cli_error("params", "--ini", "--set", f"{key}={value}")
            self.assertEqual(code, 2)
            self.assertIn(str(e.exception), err)
        with self.assertRaisesRegex(ValueError, "both set 'learn.tau_e'"):
            revreplay.run(tau_e=0.1, overrides={"learn.tau_e": 0.2}, trials=1, experiments=1)
        with self.assertRaisesRegex(ValueError, "preset"):
            revreplay.params("no_such_preset")
        for kw in ({"trials": 0}, {"experiments": 0}, {"threads": 0}, {"record_activity": True, "activity_dt": 0}):
            with self.assertRaises(ValueError):
                revreplay.run(body="kinematic", integrator="euler", **dict({"trials": 1, "experiments": 1}, **kw))


class Trace(unittest.TestCase):
    def check(self, extra, kw):
        with tempfile.TemporaryDirectory() as d:
            cli("trace", "--trajectory", TRAJ, "--out", d + "/t", "--snapshot-at", "5,20", *extra)
            py = revreplay.trace(np.loadtxt(TRAJ, delimiter=",", skiprows=1), snapshot_at=[5, 20], **kw)
            for name, key in (("rates", "rates"), ("currents", "currents"), ("psi", "psi"), ("stp_d", "stp_d"),
                              ("stp_f", "stp_f"), ("place_input", "place_input"), ("action_mean", "action_mean"),
                              ("action", "action")):
                c = load(f"{d}/t/{name}.csv")
                np.testing.assert_array_equal(py["t"], c[:, 0], err_msg=name)
                np.testing.assert_array_equal(py[key], c[:, 1:], err_msg=name)
            for name in ("weights_final", "elig_final"):
                np.testing.assert_array_equal(py[name], np.loadtxt(f"{d}/t/{name}.csv", delimiter=","), err_msg=name)
            ev = pd.read_csv(f"{d}/t/events.csv", float_precision="round_trip")
            np.testing.assert_array_equal(py["event_t"], ev["t"].to_numpy())
            self.assertEqual(py["event_name"], list(ev["event"]))
            self.assertEqual(len(py["snapshots"]), 2)
            t5, W5, e5 = py["snapshots"][0]
            np.testing.assert_array_equal(W5, np.loadtxt(f"{d}/t/weights_t5.csv", delimiter=","))

    def test_cvode_equals_cli(self):
        self.check([], {})

    def test_published_stepper_equals_cli(self):
        self.check(["--integrator", "euler", "--seed", "3"], {"integrator": "euler", "seed": 3})

    def test_given_weights(self):
        W = np.random.default_rng(1).uniform(0, 1, (72, 100))
        W /= np.linalg.norm(W, axis=0)
        traj = np.loadtxt(TRAJ, delimiter=",", skiprows=1)[:300]
        a = revreplay.trace(traj, weights=W, integrator="euler")
        with tempfile.TemporaryDirectory() as d:
            np.savetxt(d + "/w.csv", W, delimiter=",", fmt="%.17g")
            np.savetxt(d + "/traj.csv", traj, delimiter=",", fmt="%.17g", header="t,x,y,theta,reward", comments="")
            cli("trace", "--trajectory", d + "/traj.csv", "--weights", d + "/w.csv", "--integrator", "euler",
                "--out", d + "/t")
            np.testing.assert_array_equal(a["weights_final"], np.loadtxt(d + "/t/weights_final.csv", delimiter=","))

    def test_bad_trajectories(self):
        traj = np.loadtxt(TRAJ, delimiter=",", skiprows=1)[:50]
        for bad, msg in ((traj[:, :4], "shape"), (np.zeros((0, 5)), ""), ):
            with self.assertRaises(ValueError):
                revreplay.trace(bad)
        t2 = traj.copy()
        t2[10, 4] = 2
        with self.assertRaisesRegex(ValueError, r"trajectory row 10 \(CSV line 12\).*reward"):
            revreplay.trace(t2)
        t3 = traj.copy()
        t3[20, 1] = np.nan
        with self.assertRaises(ValueError):
            revreplay.trace(t3)
        t4 = traj.copy()
        t4[30, 0] = t4[29, 0]
        with self.assertRaises(ValueError):
            revreplay.trace(t4)
        with self.assertRaisesRegex(ValueError, "72, 100"):
            revreplay.trace(traj, weights=np.ones((100, 72)))
        with self.assertRaises(ValueError):
            revreplay.trace(traj, sample_dt=0)


class Run(unittest.TestCase):
    def compare(self, cli_args, **kw):
        with tempfile.TemporaryDirectory() as d:
            cli("run", "--out", d + "/r", "--quiet", *cli_args)
            ref = pd.read_csv(d + "/r/trials.csv", float_precision="round_trip")
        for threads in (1, 2):
            df = revreplay.run(threads=threads, **kw)
            pd.testing.assert_frame_equal(df, ref.astype(df.dtypes.to_dict()), check_exact=True)
        return df

    def test_published_loop_equals_cli(self):
        self.compare(["--experiments", "3", "--trials", "4", "--seed", "7", "--body", "kinematic", "--integrator",
                      "euler", "--replay", "off"],
                     experiments=3, trials=4, seed=7, body="kinematic", integrator="euler", replay=False)

    def test_default_engine_equals_cli(self):
        df = self.compare(["--experiments", "2", "--trials", "2", "--seed", "2", "--tau-e", "0.2", "--set",
                           "trial.timeout=40"],
                          experiments=2, trials=2, seed=2, tau_e=0.2, overrides={"trial.timeout": 40})
        self.assertEqual(df.attrs["config"]["body.model"], "ode")

    def test_activity_equals_cli(self):
        with tempfile.TemporaryDirectory() as d:
            cli("run", "--out", d + "/r", "--quiet", "--experiments", "2", "--trials", "2", "--body", "kinematic",
                "--integrator", "euler", "--record-activity", "--activity-dt", "0.02")
            df = revreplay.run(experiments=2, trials=2, body="kinematic", integrator="euler", record_activity=True,
                               activity_dt=0.02)
            for k in range(2):
                c = pd.read_csv(f"{d}/r/activity/exp_{k:05d}.csv", float_precision="round_trip")
                a = df.attrs["activity"][k]
                np.testing.assert_array_equal(a["t"], c["t"].to_numpy())
                np.testing.assert_array_equal(a["trial"], c["trial"].to_numpy())
                np.testing.assert_array_equal(a["pose"], c[["x", "y", "theta"]].to_numpy())
                np.testing.assert_array_equal(a["reward"], c["reward"].to_numpy())
                np.testing.assert_array_equal(a["action"], c[["action_angle", "action_magnitude"]].to_numpy())
                np.testing.assert_array_equal(a["rates"], c[[f"r{j}" for j in range(100)]].to_numpy())
                e = pd.read_csv(f"{d}/r/activity/exp_{k:05d}_events.csv", float_precision="round_trip")
                self.assertEqual(a["event_name"], list(e["event"]))
                self.assertIn("replay_injection_start", a["event_name"])

    def test_activity_hdf5_equals_csv(self):
        import h5py
        import json
        with tempfile.TemporaryDirectory() as d:
            common = ["--quiet", "--experiments", "2", "--trials", "2", "--seed", "3", "--record-activity"]
            cli("run", "--out", d + "/c", *common)  # the default engine (ODE body, CVODE)
            cli("run", "--out", d + "/h", *common, "--format", "hdf5")
            with open(d + "/c/trials.csv") as a, open(d + "/h/trials.csv") as b:
                self.assertEqual(a.read(), b.read())
            cells = pd.read_csv(d + "/c/activity/cells.csv", float_precision="round_trip")
            for k in range(2):
                c = pd.read_csv(f"{d}/c/activity/exp_{k:05d}.csv", float_precision="round_trip")
                e = pd.read_csv(f"{d}/c/activity/exp_{k:05d}_events.csv", float_precision="round_trip")
                with h5py.File(f"{d}/h/activity/exp_{k:05d}.h5", "r") as f:
                    for name, cols in (("t", "t"), ("trial", "trial"), ("reward", "reward"),
                                       ("pose", ["x", "y", "theta"]),
                                       ("action", ["action_angle", "action_magnitude"]),
                                       ("rates", [f"r{j}" for j in range(100)])):
                        np.testing.assert_array_equal(f[name][:], c[cols].to_numpy(), err_msg=name)
                    self.assertEqual(f["rates"].compression, "gzip")
                    np.testing.assert_array_equal(f["cells"][:], cells[["x", "y"]].to_numpy())
                    np.testing.assert_array_equal(f["events/t"][:], e["t"].to_numpy())
                    np.testing.assert_array_equal(f["events/trial"][:], e["trial"].to_numpy())
                    names = [x.decode() if isinstance(x, bytes) else x for x in f["events/name"][:]]
                    self.assertEqual(names, list(e["event"]))
                    run = json.loads(f.attrs["run"])
                    self.assertEqual((run["seed"], run["config"]["body.model"]), (3, "ode"))
                    self.assertEqual(f.attrs["experiment"], k)
                    self.assertEqual(f.attrs["version"], revreplay.__version__)
            self.assertEqual(sorted(os.listdir(d + "/h/activity")),
                             ["cells.csv", "exp_00000.h5", "exp_00001.h5"])

    def test_ctrl_c_interrupts(self):
        code = textwrap.dedent("""
            import sys, time, revreplay
            t0 = time.time()
            try:
                revreplay.run(experiments=400, trials=20, threads=2)
            except KeyboardInterrupt:
                print("interrupted after %.1f s" % (time.time() - t0)); sys.exit(0)
            print("finished"); sys.exit(1)
        """)
        p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, env=os.environ)
        time.sleep(2.0)
        t0 = time.time()
        p.send_signal(signal.SIGINT)
        out, _ = p.communicate(timeout=60)
        self.assertEqual(p.returncode, 0, out)
        self.assertIn("interrupted", out)
        self.assertLess(time.time() - t0, 10, "Ctrl-C took too long to stop the run")

    def test_help_documents_every_argument(self):
        import inspect
        for f in (revreplay.run, revreplay.trace, revreplay.params):
            for name in inspect.signature(f).parameters:
                if name != "shortcuts":
                    self.assertIn(name, f.__doc__, f"{f.__name__}: {name} undocumented")


class Env(unittest.TestCase):
    def replay_run(self, n_trials, **kw):
        ref = revreplay.run(experiments=1, trials=n_trials, seed=5, **kw)
        env = revreplay.MazeEnv(seed=5, **kw)
        got = []
        obs, info = env.reset()
        for _ in range(n_trials):
            steps = 0
            while True:
                self.assertEqual(obs["rates"].shape, (100,))
                obs, reward, terminated, truncated, info = env.step(info["network_heading"])
                steps += 1
                if terminated or truncated:
                    break
            rec = info["trial_record"]
            self.assertEqual(terminated, not rec["timed_out"])
            self.assertEqual(reward, 1.0 if terminated else 0.0)
            got.append(rec)
            obs, info = env.reset()
        env.close()
        for k, rec in enumerate(got):
            for col in ref.columns:
                self.assertEqual(rec[col], ref[col][k], f"trial {k + 1} {col}")

    def test_network_decisions_reproduce_run_published(self):
        self.replay_run(3, body="kinematic", integrator="euler")

    def test_network_decisions_reproduce_run_default_engine(self):
        self.replay_run(2, overrides={"trial.timeout": 40})

    def test_outside_agent_and_errors(self):
        env = revreplay.MazeEnv(seed=1, body="kinematic", integrator="euler", overrides={"trial.timeout": 20})
        with self.assertRaises(ValueError):
            env.step(0.0)  # before reset
        obs, info = env.reset()
        # Issue 26 changed this contract: reset() in the middle of a trial was refused ("not
        # over"); Gymnasium's reset may come at any time (TimeLimit, evaluation), so it now
        # abandons the trial at its decision point, recorded as timed out (tests/python/
        # gymnasium_test.py checks the rest). Checked on a second env, so this one goes on as before.
        with revreplay.MazeEnv(seed=1, body="kinematic", integrator="euler", overrides={"trial.timeout": 20}) as other:
            other.reset()
            _, again = other.reset()
            self.assertEqual((again["trial"], again["abandoned_record"]["trial"]), (2, 1))
            self.assertEqual(again["abandoned_record"]["timed_out"], 1)
        with self.assertRaises(ValueError):
            env.step(float("nan"))
        # A constant heading north (pi/2) from the first start (-0.7, 0): the robot goes up and
        # follows the wall; the trial ends (goal or timeout) and the pose moved.
        x0 = obs["pose"].copy()
        while True:
            obs, reward, terminated, truncated, info = env.step(np.pi / 2)
            if terminated or truncated:
                break
        self.assertTrue(terminated or truncated)
        self.assertGreater(np.hypot(*(obs["pose"][:2] - x0[:2])), 0.1)
        with self.assertRaisesRegex(ValueError, "over"):
            env.step(0.0)
        obs, info = env.reset(seed=2)  # a new experiment
        self.assertEqual(info["trial"], 1)
        env.close()
        env.close()


if __name__ == "__main__":
    BIN, SRC = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    TRAJ = os.path.join(SRC, "validation/trajectories/winding_two_goals.csv")
    unittest.main(argv=[sys.argv[0], "-v"])
