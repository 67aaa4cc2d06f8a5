#!/usr/bin/python3
"""experiments/disruption.py: its statistics on data whose answers are known, and its section on a
tiny real sweep (the six conditions of experiments/disruption_best.ini x 6 experiments x 4
trials), so the reader is tested on the files revreplay writes.

usage: disruption_test.py REVREPLAY_BINARY SOURCE_DIR"""
import os
import re
import subprocess
import sys
import tempfile

import numpy as np

binary, src = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.join(src, "experiments"))
import disruption as d  # noqa: E402
import science  # noqa: E402  (its save() writes the figures: redirected below)

from checklist import check, finish  # noqa: E402  (tests/python: the script's own folder)


# The benefit fraction: p = 0's mean is 1, the non-replay mean 0, halfway 0.5.
x0, xn = np.full(10, 10.0), np.full(10, 20.0)
check(d.benefit_fraction(x0, x0, xn) == 1.0 and d.benefit_fraction(xn, x0, xn) == 0.0, "fraction ends")
check(abs(d.benefit_fraction(np.full(10, 15.0), x0, xn) - 0.5) < 1e-12, "fraction halfway")
rng = np.random.default_rng(3)
base = rng.normal(10, 1, 60)
xs = [base + 2 * k + rng.normal(0, 0.3, 60) for k in range(5)]
lo, hi = d.benefit_ci(xs[2], xs[0], xs[4], n=999)
check(lo < 0.5 < hi and hi - lo < 0.2, "fraction CI [%g, %g]" % (lo, hi))
# Page's test: a clear increasing trend is significant, the reversed one is not.
L, p = d.page_trend(np.column_stack(xs))
check(p < 1e-6, "page trend p %g" % p)
check(d.page_trend(np.column_stack(xs[::-1]))[1] > 0.5, "page on a decreasing trend")
tau, pt = d.kendall([0, 0.25, 0.5, 0.75, 1], np.column_stack(xs))
check(tau > 0.3 and pt < 1e-6, "kendall %g %g" % (tau, pt))

with tempfile.TemporaryDirectory() as tmp:
    science.FIGS = os.path.join(tmp, "figures")  # never into the source tree's docs/figures
    ini = open(os.path.join(src, "experiments", "disruption_best.ini")).read()
    ini = re.sub(r"(?m)^experiments = .*$", "experiments = 6", ini)
    ini = re.sub(r"(?m)^trials = .*$", "trials = 4", ini)
    path = os.path.join(tmp, "tiny.ini")
    open(path, "w").write(ini)
    subprocess.run([binary, "sweep", "--config", path, "--out", os.path.join(tmp, "disruption_best"), "--quiet"], check=True)
    sw = d.open_sweep(tmp, "disruption_best")
    rep, none = d.conditions(sw)
    check([p for p, _ in rep] == [0, 0.25, 0.5, 0.75, 1] and none == "reference__no_replay", "conditions %s %s" % (rep, none))
    check(d.disrupted_fraction(sw, rep[0][1]) == 0 and d.disrupted_fraction(sw, rep[-1][1]) == 1, "disrupted fractions")
    a = d.analyse(sw, n_boot=199)
    check(a["n"] == 6 and a["trials"] == 4, "shape")
    m = a["measures"]["last-10 mean"]
    check(abs(m["rows"][0]["mean"] - sw.t[rep[0][1]].mean()) < 1e-9, "last-10 of 4 trials is their mean")
    text = d.section(tmp, n_boot=199)
    check(text.startswith("<!-- disruption:begin -->") and text.rstrip().endswith("<!-- disruption:end -->"), "markers")
    check("## Replay disruption (new; beyond the paper)" in text, "heading")
    check("`disruption_tau02` was not run" in text, "missing sweeps named")
    check(os.path.exists(os.path.join(science.FIGS, "disruption_best.png")), "figure")

finish("disruption")
