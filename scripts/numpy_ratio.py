#!/usr/bin/python3
"""How many times faster than the numpy port of the fixed-step model is the CVODE trace?

The numpy port is tests/golden/published_oracle.py (the published 10 ms stepper written densely
with numpy: the golden trace's oracle). Both run on the same trajectory, interleaved, in this one
process's session; the figure is CPU time (user + sys), so a busy machine changes both alike.

usage: scripts/numpy_ratio.py REVREPLAY TRAJECTORY.csv [--runs N]

REVREPLAY is the binary; TRAJECTORY a recorded trajectory (columns trial,t,x,y,theta,reward),
e.g. the 60-trial one of README's speed section:
    revreplay run --out R --trials 60 --experiments 1 --seed 3 --integrator euler \\
        --body kinematic --record-trajectory
    scripts/numpy_ratio.py build/revreplay R/trajectories/exp_00000.csv
Prints one line per run and the medians.
"""
import argparse
import csv
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "golden"))
import published_oracle  # noqa: E402


def read_rows(path):
    rows = []
    with open(path, newline="") as f:
        r = csv.DictReader(f)
        need = {"t", "x", "y", "theta", "reward"}
        if not r.fieldnames or not need <= set(r.fieldnames):
            sys.exit(f"{path}: needs the columns {sorted(need)}; has {r.fieldnames}")
        for line, row in enumerate(r, start=2):
            try:
                rows.append((float(row["t"]), float(row["x"]), float(row["y"]), float(row["theta"]), int(row["reward"])))
            except (TypeError, ValueError):
                sys.exit(f"{path}:{line}: not a number in {row}")
    if len(rows) < 2:
        sys.exit(f"{path}: fewer than two rows")
    return rows


def numpy_cpu(rows, w0):
    t0 = time.process_time()
    published_oracle.run(rows, w0)
    return time.process_time() - t0


def trace_cpu(binary, trajectory):
    with tempfile.TemporaryDirectory() as tmp:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run([binary, "trace", "--trajectory", trajectory, "--out", os.path.join(tmp, "T"),
                        "--sample-dt", "1"], check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("revreplay")
    ap.add_argument("trajectory")
    ap.add_argument("--runs", type=int, default=3)
    a = ap.parse_args()
    if a.runs < 1:
        sys.exit("--runs must be at least 1")
    rows = read_rows(a.trajectory)
    sim = rows[-1][0] - rows[0][0] + 0.01
    w0 = published_oracle.normalise(np.random.default_rng(1).random((72, 100)))
    ratios, cv, npy = [], [], []
    for k in range(a.runs):
        c = trace_cpu(a.revreplay, a.trajectory)
        n = numpy_cpu(rows, w0)
        cv.append(c)
        npy.append(n)
        ratios.append(n / c)
        print(f"run {k + 1}: revreplay trace (CVODE) {c:.2f} s CPU ({sim / c:.0f}x real time), "
              f"numpy port {n:.2f} s ({sim / n:.0f}x): {n / c:.1f}x", flush=True)
    print(f"median over {a.runs} runs, {sim:.0f} simulated s: CVODE trace {sim / statistics.median(cv):.0f}x, "
          f"numpy port {sim / statistics.median(npy):.0f}x, ratio {statistics.median(ratios):.1f}x")


if __name__ == "__main__":
    main()
