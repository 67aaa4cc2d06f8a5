#!/usr/bin/python3
"""experiments/radius.py (docs/results.md, "Replay's advantage against path length"): the reading
of the radius sweeps, the table, the trend test and the verdict.

usage: radius_test.py REVREPLAY_BINARY SOURCE_DIR
Runs two tiny real sweeps (radius 1 and 1.5, 4 conditions x 5 experiments x 3 trials) so the
section is computed from the files revreplay writes; the trend test is checked on hand-made log
ratios whose answer is known."""
import os
import subprocess
import sys
import tempfile

import numpy as np

binary, src = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.join(src, "experiments"))
import radius as rd  # noqa: E402
import science  # noqa: E402  (its save() writes the figures: redirected below)

from checklist import check, finish  # noqa: E402  (tests/python: the script's own folder)


def cell(r, tau, logs):
    ratio = float(np.exp(np.mean(logs)))
    return dict(radius=r, tau=tau, r=dict(log=np.asarray(logs, float), ratio=ratio, ci=(0.95 * ratio, 1.05 * ratio)))


# The trend: log ratios falling with the radius at tau 0.04 (advantage grows), rising at 0.2, flat at 1.
rng = np.random.default_rng(3)
rows = []
for r in (1.0, 1.5, 2.0, 3.0):
    rows.append(cell(r, "0.04", -0.3 * r + rng.normal(0, 0.05, 40)))
    rows.append(cell(r, "0.2", 0.3 * r + rng.normal(0, 0.05, 40)))
    rows.append(cell(r, "1", rng.normal(0, 0.3, 40)))
tr = rd.trends(rows)
check(tr["0.04"]["tau_k"] < -0.5 and tr["0.04"]["p_holm"] < 1e-6, "falling trend %s" % tr["0.04"])
check(tr["0.2"]["tau_k"] > 0.5 and tr["0.2"]["p_holm"] < 1e-6, "rising trend %s" % tr["0.2"])
check(tr["1"]["p_holm"] > 0.01, "flat trend %s" % tr["1"])
v = rd.verdict(rows, tr)
check("τe = 0.04 s" in v and "**grows**" in v.split("τe = 0.2")[0], "verdict grows: %s" % v)
check("**shrinks**" in v.split("τe = 0.2")[1].split("τe = 1 s")[0], "verdict shrinks: %s" % v)
check("no significant trend" in v.split("τe = 1 s")[1], "verdict flat: %s" % v)
check("levelling off" not in v.split("τe = 1 s")[0] and "levelling off" in v.split("τe = 1 s")[1], "levelling off: %s" % v)

# Real sweeps, read back.
with tempfile.TemporaryDirectory() as d:
    science.FIGS = os.path.join(d, "figures")  # never into the source tree's docs/figures
    for name, r, n in (("radius_1", 1.0, 10), ("radius_1_5", 1.5, 15)):
        ini = os.path.join(d, name + ".ini")
        conds = "".join("[condition.%s_%s]\nreplay.enabled = %s\nlearn.tau_e = %s\nlearn.eta = %s\n"
                        % (m, t, "true" if m == "replay" else "false", tau, eta)
                        for t, tau, eta in (("t004", "0.04", "1"), ("t1", "1", "0.01")) for m in ("replay", "no_replay"))
        open(ini, "w").write("[sweep]\npresets = reference\nexperiments = 5\ntrials = 3\nseed = 2\npaired = true\n"
                             "[set]\nbody.model = kinematic\nnumerics.integrator = euler\narena.radius = %g\n"
                             "place.grid_n = %d\ngoal.y = %g\ntrial.timeout = %g\n%s" % (r, n, 0.7 * r, 30 * r, conds))
        subprocess.run([binary, "sweep", "--config", ini, "--out", os.path.join(d, "sweeps", name), "--quiet"], check=True)
    rows = rd.cells(os.path.join(d, "sweeps"))
    check(sorted((c["radius"], c["n"], c["tau"]) for c in rows)
          == [(1.0, 10, "0.04"), (1.0, 10, "1"), (1.5, 15, "0.04"), (1.5, 15, "1")], "cells %s"
          % [(c["radius"], c["n"], c["tau"]) for c in rows])
    for c in rows:
        r = c["r"]
        check(abs(r["ratio"] - r["la"].mean() / r["lb"].mean()) < 1e-12, "ratio")
        check(r["ci"][0] <= r["ratio"] <= r["ci"][1], "the ratio inside its interval")
        check(np.allclose(r["log"], np.log(r["la"] / r["lb"])), "log ratios")
        check(c["trials"] == 3 and r["n"] == 5 and c["timeout"] == 30 * c["radius"], "sizes")
    md = rd.section(os.path.join(d, "sweeps"))
    check("| 1.5 | 15 × 15 | 0.04 | 1 |" in md, "table row")
    check("Kendall" in md and "**Verdict.**" in md, "trend and verdict")
    check(os.path.exists(os.path.join(science.FIGS, "radius_ratio.png")), "figure")
    check(rd.section(os.path.join(d, "nothing")) == "", "no sweeps: no section")

finish("radius")
