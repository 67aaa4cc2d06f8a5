"""scripts/numpy_ratio.py (issue 25's "x the numpy port" figure): it runs both on a short recorded
trajectory and reports a ratio, and refuses a file without the trajectory columns, naming them.

    /usr/bin/python3 tests/python/numpy_ratio_test.py build/revreplay .
"""
import os
import re
import subprocess
import sys
import tempfile
import unittest

BIN, SRC = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
SCRIPT = os.path.join(SRC, "scripts", "numpy_ratio.py")


def ratio(*args):
    return subprocess.run(["/usr/bin/python3", SCRIPT, BIN, *args], capture_output=True, text=True)


class NumpyRatio(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        out = os.path.join(cls.tmp.name, "R")
        subprocess.run([BIN, "run", "--out", out, "--trials", "1", "--experiments", "1", "--seed", "3",
                        "--integrator", "euler", "--body", "kinematic", "--record-trajectory",
                        "--set", "trial.timeout=10"], check=True, capture_output=True)
        cls.traj = os.path.join(out, "trajectories", "exp_00000.csv")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_reports_both_and_their_ratio(self):
        r = ratio(self.traj, "--runs", "1")
        self.assertEqual(r.returncode, 0, r.stderr)
        m = re.search(r"CVODE trace (\d+)x, numpy port (\d+)x, ratio ([0-9.]+)x", r.stdout)
        self.assertIsNotNone(m, r.stdout)
        cv, npy, q = int(m.group(1)), int(m.group(2)), float(m.group(3))
        self.assertGreater(cv, 0)
        self.assertGreater(npy, 0)
        self.assertAlmostEqual(q, cv / npy, delta=0.1 * q + 0.1)

    def refused(self, name, text, *expected):
        """A trajectory file `name` holding `text` is refused with every string of `expected`."""
        bad = os.path.join(self.tmp.name, name)
        with open(bad, "w") as f:
            f.write(text)
        r = ratio(bad)
        self.assertNotEqual(r.returncode, 0)
        for e in expected:
            self.assertIn(e, r.stderr)

    def test_refuses_a_file_without_the_columns(self):
        self.refused("bad.csv", "t,x,y\n0,0,0\n0.01,0,0\n", "theta", "bad.csv")

    def test_refuses_a_non_number_naming_the_line(self):
        self.refused("nan.csv", "trial,t,x,y,theta,reward\n1,0.01,0,0,0,0\n1,0.02,abc,0,0,0\n", "nan.csv:3")

    def test_refuses_zero_runs(self):
        r = ratio(self.traj, "--runs", "0")
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("--runs", r.stderr)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1])
