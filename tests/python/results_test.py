"""revreplay.results: one definition of each reported number, read from what revreplay writes.

- SummaryEqualsSummaryCsv: on real sweeps of several shapes (fewer and more than 10 trials, one
  and several experiments, timeouts forced), results.summary gives summary.csv's numbers to the
  bit, and figures.py's stats.json gives the same;
- StuckIsTheTimedOutFlag: stuck counts experiments timed out in >= 80 % of the last min(10, n)
  trials, from the flag, never from the time (hand-made cases whose answers are known);
- ConditionsMatchByMeaning: find() compares values as numbers, booleans or text (0.1 is "0.10",
  true is "on"), per preset;
- ReadRunAndGoals: a run directory reads back exactly as revreplay.run returns it, and each
  trial's goal is where the task put it (the reversal rule written here, as the oracle);
- Comparisons: compare, the Wilcoxon tables, Holm and BH on data with known answers;
- ScriptsUseTheModule: no report script defines its own last-10 mean, stuck or sweep reader.

usage: PYTHONPATH=build/python results_test.py REVREPLAY_BINARY SOURCE_DIR
(the build's copy of the package, checked to be the source tree's python/revreplay/results.py)
"""
import ast
import json
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

BIN = SRC = None
results = None


def sweep(d, name, ini):
    path = os.path.join(d, name + ".ini")
    with open(path, "w") as f:
        f.write(ini)
    out = os.path.join(d, name)
    subprocess.run([BIN, "sweep", "--config", path, "--out", out, "--quiet"], check=True, capture_output=True)
    return out


def text(path):
    with open(path) as f:
        return f.read()


def summary_csv(d):
    import pandas as pd

    return pd.read_csv(os.path.join(d, "summary.csv"), dtype={"condition": str}, float_precision="round_trip")


SHAPES = [  # (experiments, trials, timeout): the last-n window, the stuck threshold, forced timeouts
    (1, 1, 120), (2, 3, 120), (3, 5, 6), (7, 10, 120), (6, 12, 5), (4, 14, 9),
]


class SummaryEqualsSummaryCsv(unittest.TestCase):
    def test_every_shape(self):
        with tempfile.TemporaryDirectory() as d:
            for k, (ne, nt, timeout) in enumerate(SHAPES):
                ini = ("[sweep]\nexperiments = %d\ntrials = %d\nseed = %d\npaired = true\n[set]\nbody.model = kinematic\n"
                       "numerics.integrator = euler\ntrial.timeout = %g\n[grid]\nreplay.enabled = true, false\n"
                       "learn.eta = 0.1, 1\n" % (ne, nt, 3 + k, timeout))
                out = sweep(d, "shape%d" % k, ini)
                sw = results.read_sweep(out)
                ref = summary_csv(out)
                self.assertEqual(list(ref["condition"]), sw.conditions)
                stuck_total = 0
                for _, row in ref.iterrows():
                    c = row["condition"]
                    with self.subTest(shape=(ne, nt, timeout), condition=c):
                        got = results.summary(sw.t[c], sw.out[c])
                        for col in ("experiments", "last10_mean_s", "last10_median_s", "last10_sd_mean_s", "stuck",
                                    "first_trial_mean_s"):
                            self.assertEqual(got[col], row[col], col)  # to the bit
                        stuck_total += got["stuck"]
                if timeout < 10 and nt >= 5:
                    self.assertGreater(stuck_total, 0, "the short time-out makes some experiments stuck")
                # figures.py's stats.json states the same numbers (it calls results.summary).
                subprocess.run([sys.executable, os.path.join(SRC, "experiments", "figures.py"), out], check=True,
                               capture_output=True)
                stats = json.loads(text(os.path.join(out, "stats.json")))
                for _, row in ref.iterrows():
                    s = stats["conditions"][row["condition"]]
                    self.assertEqual((s["last10_mean"], s["last10_median"], s["last10_sd"], s["stuck"], s["trial1_mean"]),
                                     (row["last10_mean_s"], row["last10_median_s"], row["last10_sd_mean_s"], row["stuck"],
                                      row["first_trial_mean_s"]))


class StuckIsTheTimedOutFlag(unittest.TestCase):
    def test_known_cases(self):
        def flags(*rows):
            return np.array(rows, dtype=bool)

        eight = [0, 0] + [1] * 8
        seven = [0, 0, 0] + [1] * 7
        self.assertEqual(results.stuck(flags(eight, seven)), 1)
        self.assertEqual(results.stuck(flags([1] * 10 + seven)), 0, "only the last 10 trials count")
        self.assertEqual(results.stuck(flags([0] * 10 + eight)), 1)
        self.assertEqual(results.stuck(flags([0, 1, 1, 1, 1], [1, 1, 1, 0, 0])), 1, "5 trials: 4 of 5 (80 %)")
        self.assertEqual(results.stuck(flags([1], [0])), 1, "1 trial: that one")
        self.assertEqual(results.stuck(flags([0, 1, 1], [1, 1, 0])), 0, "3 trials: 3 of 3 needed (2.4)")

    def test_the_time_does_not_decide(self):
        # A trial that reached the goal at the time-out's value is not a time-out; a stuck-at-wall
        # trial is (both have time = timeout in trials.csv only if they timed out).
        t = np.full((1, 10), 120.0)
        self.assertEqual(results.summary(t, np.zeros((1, 10), bool))["stuck"], 0)
        self.assertEqual(results.summary(np.zeros((1, 10)), np.ones((1, 10), bool))["stuck"], 1)

    def test_last_n(self):
        self.assertEqual([results.last_n(n) for n in (1, 5, 10, 30)], [1, 5, 10, 10])
        t = np.arange(30.0).reshape(1, 30)
        self.assertEqual(results.last10(t)[0], sum(v / 10 for v in range(20, 30)))


class ConditionsMatchByMeaning(unittest.TestCase):
    def test_same(self):
        for a, b in ((0.1, "0.10"), (1.0, "1"), (10, "1e1"), (True, "true"), (True, "on"), (False, "off"), (True, "1"),
                     (False, 0), ("reverse", " reverse"), (0.04, "0.04")):
            self.assertTrue(results.same(a, b), (a, b))
            self.assertTrue(results.same(b, a), (b, a))
        for a, b in ((0.1, "0.11"), (True, "false"), (1.0, "true"), ("reverse", "forward"), (None, "x"), ("x", None)):
            self.assertFalse(results.same(a, b), (a, b))

    def test_find_on_a_real_sweep(self):
        with tempfile.TemporaryDirectory() as d:
            out = sweep(d, "grid", "[sweep]\npresets = reference, paper\nexperiments = 1\ntrials = 1\nseed = 1\n[set]\n"
                                   "body.model = kinematic\nnumerics.integrator = euler\n[grid]\nlearn.eta = 0.10, 1\n"
                                   "replay.enabled = on, off\n")
            sw = results.read_sweep(out)
            self.assertEqual(len(sw.conditions), 8)
            for preset in ("reference", "paper"):
                for eta in ("0.1", "0.10", 0.1, "1", 1, 1.0, "1e0"):
                    for rep, words in ((True, ("true", "on", True, "1")), (False, ("false", "off", False, "0"))):
                        for word in words:
                            c = sw.find(preset, **{"learn.eta": eta, "replay.enabled": word})
                            self.assertIsNotNone(c, (preset, eta, word))
                            self.assertEqual(sw.preset[c], preset)
                            self.assertTrue(results.same(sw.config(c)["learn.eta"], eta))
                            self.assertIs(sw.config(c)["replay.enabled"], rep)
            self.assertEqual(sw.settings[sw.find("paper", **{"learn.eta": 0.1})]["learn.eta"], "0.10")  # as written
            self.assertIsNone(sw.find("reference", **{"learn.eta": 0.5}))
            self.assertIsNone(sw.find("reference", **{"no.such_key": 1}))


class ReadRunAndGoals(unittest.TestCase):
    def test_a_run_reads_back_as_the_module_returns_it(self):
        import pandas as pd
        import revreplay

        with tempfile.TemporaryDirectory() as d:
            subprocess.run([BIN, "run", "--out", d + "/r", "--experiments", "3", "--trials", "4", "--seed", "5", "--body",
                            "kinematic", "--integrator", "euler", "--quiet"], check=True)
            r = results.read_run(d + "/r")
            df = revreplay.run(experiments=3, trials=4, seed=5, body="kinematic", integrator="euler")
            pd.testing.assert_frame_equal(r.trials.astype(df.dtypes.to_dict()), df, check_exact=True)
            t, out = results.times(df)
            np.testing.assert_array_equal(r.t, t)
            np.testing.assert_array_equal(r.out, out)
            self.assertEqual(r.t.shape, (3, 4))

    def test_each_trials_goal_is_the_tasks(self):
        with tempfile.TemporaryDirectory() as d:
            move, moved, goal = 2, (-0.6, 0.3), (0.1, 0.7)
            subprocess.run([BIN, "run", "--out", d + "/r", "--experiments", "2", "--trials", "5", "--body", "kinematic",
                            "--integrator", "euler", "--quiet", "--set", "task.kind=reversal", "--set",
                            "goal.move_after_trial=%d" % move, "--set", "goal.moved_x=%g" % moved[0], "--set",
                            "goal.moved_y=%g" % moved[1], "--set", "goal.x=%g" % goal[0]], check=True)
            subprocess.run([BIN, "run", "--out", d + "/w", "--experiments", "1", "--trials", "3", "--body", "kinematic",
                            "--integrator", "euler", "--quiet"], check=True)
            r = results.read_run(d + "/r")
            for k in range(2):
                for n in range(1, 6):
                    self.assertEqual(r.goal(k, n), moved if n > move else goal, (k, n))  # the reversal rule, here
            self.assertEqual(results.trial_goal(d + "/w", 0, 3), (0.0, 0.7))  # the water maze: goal.x, goal.y
            with self.assertRaises(KeyError):
                r.goal(0, 6)
            # A sweep's goal columns: the trial at which the goal moves.
            out = sweep(d, "rev", "[sweep]\nexperiments = 1\ntrials = 4\n[set]\nbody.model = kinematic\n"
                                  "numerics.integrator = euler\ntask.kind = reversal\ngoal.move_after_trial = 3\n"
                                  "[condition.a]\nreplay.enabled = true\n")
            sw = results.read_sweep(out)
            self.assertEqual(results.goal_changes(sw, sw.conditions[0]), [(4, -0.6, 0.3)])
            old = os.path.join(d, "old.csv")  # a trials.csv of 0.4.0: no goal columns
            with open(old, "w") as f:
                f.write("experiment,trial,time_to_goal_s,timed_out\n0,1,5,0\n")
            with self.assertRaisesRegex(LookupError, "no goal_x"):
                results.goal_of(results.read_trials(old), 0, 1)


class Comparisons(unittest.TestCase):
    def test_known_answers(self):
        a = np.arange(1.0, 13.0).reshape(12, 1) * np.ones((1, 12))
        b = a + 1
        r = results.compare(a, b)
        self.assertEqual(r["ratio"], results.mean(results.last10(a)) / results.mean(results.last10(b)))
        self.assertLess(r["p"], 0.01)  # every pair differs the same way
        self.assertEqual(results.compare(a, a)["p"], 1.0)
        self.assertEqual(results.wilcoxon(a[:, 0], a[:, 0]), 1.0)
        r = results.compare(a, b[:7])  # unequal sizes: Mann-Whitney U
        self.assertEqual(r["p"], results.mann_whitney(results.last10(a), results.last10(b[:7])))
        tab = results.wilcoxon_table(a, b)
        self.assertEqual(list(tab.columns), ["trial", "a_mean_s", "b_mean_s", "p", "p_holm", "p_bh"])
        self.assertEqual(list(tab["trial"]), list(range(1, 13)))
        np.testing.assert_array_equal(tab["a_mean_s"], results.trial_means(a))
        self.assertTrue(np.all(tab["p_holm"] >= tab["p"]) and np.all(tab["p_bh"] >= tab["p"]))
        p = np.array([0.01, 0.04, 0.03, 0.005, 0.5])
        np.testing.assert_allclose(results.holm(p), [0.04, 0.09, 0.09, 0.025, 0.5])
        np.testing.assert_allclose(results.bh(p), [0.025, 0.05, 0.05, 0.025, 0.5])
        self.assertEqual(results.median([3.0, 1.0, 2.0, 10.0]), 2.5)
        self.assertEqual(results.mean_sd(np.array([[1.0, 2.0], [3.0, 6.0]])), (np.sqrt(2) + np.sqrt(8)) / 2)


class ScriptsUseTheModule(unittest.TestCase):
    """No script in experiments/ or examples/ defines a headline number or reads trials itself."""

    OWN = {"last10", "stuck", "read_trials", "wilcoxon", "wilcoxon_per_trial", "same", "holm", "bh", "last10_test",
           "per_trial_p", "goal_of", "mean_sd"}

    def test_no_own_definitions(self):
        for folder in ("experiments", "examples"):
            for name in sorted(os.listdir(os.path.join(SRC, folder))):
                if not name.endswith(".py"):
                    continue
                path = os.path.join(SRC, folder, name)
                tree = ast.parse(text(path), path)
                defs = {n.name for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
                with self.subTest(script=name):
                    self.assertEqual(defs & self.OWN, set(), "%s defines its own" % name)
                    source = text(path)
                    for pattern in ("csv.DictReader", "TIMEOUTS", "timeout - 1e-9", '"task.kind") == "reversal"',
                                    'cfg["reversal"]', "read_csv(os.path.join(d, \"trials"):
                        self.assertNotIn(pattern, source, "%s: %s" % (name, pattern))
        for name in ("figures.py", "report.py", "science.py", "animate.py"):
            self.assertIn("from revreplay import results", text(os.path.join(SRC, "experiments", name)), name)
        self.assertIn("from revreplay import results", text(os.path.join(SRC, "examples", "replay_vs_no_replay.py")))


if __name__ == "__main__":
    BIN, SRC = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    from revreplay import results  # noqa: E402
    with open(results.__file__) as a, open(os.path.join(SRC, "python", "revreplay", "results.py")) as b:
        assert a.read() == b.read(), "%s is not the source tree's results.py (rebuild)" % results.__file__
    unittest.main(argv=[sys.argv[0], "-v"])
