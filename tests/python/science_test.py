#!/usr/bin/python3
"""experiments/science.py: the multiple-comparison corrections, the effect size, the bootstrap
interval, and the reading of a sweep directory, on data whose answers are known.

usage: science_test.py REVREPLAY_BINARY SOURCE_DIR
Runs a tiny real sweep (2 conditions x 6 experiments x 3 trials) so the reader is tested on the
files revreplay writes, not on a hand-made imitation."""
import os
import subprocess
import sys
import tempfile

import numpy as np

binary, src = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.join(src, "experiments"))
import science as s  # noqa: E402

from checklist import check, finish  # noqa: E402  (tests/python: the script's own folder)


# Holm and BH against values worked by hand.
p = np.array([0.01, 0.04, 0.03, 0.005, 0.5])
check(np.allclose(s.holm(p), [0.04, 0.09, 0.09, 0.025, 0.5]), "holm %s" % s.holm(p))
check(np.allclose(s.bh(p), [0.025, 0.05, 0.05, 0.025, 0.5]), "bh %s" % s.bh(p))
check(np.all(s.holm(np.ones(4)) == 1) and np.all(s.bh(np.ones(4)) == 1), "all-ones p")
# Rank-biserial: every a < b is -1, every a > b is +1, symmetric data 0.
a = np.arange(1.0, 11.0)
check(s.rank_biserial(a, a + 1) == -1.0 and s.rank_biserial(a + 1, a) == 1.0, "rank-biserial extremes")
check(abs(s.rank_biserial(np.array([1.0, -1.0, 2.0, -2.0]), np.zeros(4))) < 1e-12, "rank-biserial symmetric")
# Bootstrap interval of a paired mean difference of exactly -1 with a little noise.
rng = np.random.default_rng(1)
x = rng.normal(5, 1, 400)
lo, hi = s.bootstrap_ci(x - 1 + rng.normal(0, 0.05, 400), x, lambda u, v: np.mean(u - v), n=999)
check(lo < -1 < hi and hi - lo < 0.05, "bootstrap CI [%g, %g]" % (lo, hi))
check(s.wilcoxon(a, a) == 1.0, "wilcoxon of equal samples")

# A real sweep, read back.
with tempfile.TemporaryDirectory() as d:
    s.FIGS = os.path.join(d, "figures")  # never into the source tree's docs/figures
    ini = os.path.join(d, "tiny.ini")
    open(ini, "w").write("[sweep]\npresets = reference\nexperiments = 6\ntrials = 3\nseed = 2\npaired = true\n"
                         "[set]\nbody.model = kinematic\nnumerics.integrator = euler\n"
                         "[condition.none__best__replay]\nreplay.enabled = true\nlearn.tau_e = 0.04\nlearn.eta = 1\n"
                         "[condition.none__best__no_replay]\nreplay.enabled = false\nlearn.tau_e = 0.04\nlearn.eta = 1\n")
    out = os.path.join(d, "ablation_from_reference")
    subprocess.run([binary, "sweep", "--config", ini, "--out", out, "--quiet"], check=True)
    sw = s.Sweep(out)
    check(sorted(sw.t) == ["reference__none__best__no_replay", "reference__none__best__replay"], "conditions %s" % sorted(sw.t))
    check(all(v.shape == (6, 3) for v in sw.t.values()), "shapes")
    check(sw.find(**{"replay.enabled": "true", "learn.tau_e": "0.04"}) == "reference__none__best__replay", "find")
    check(sw.find(**{"learn.tau_e": "5"}) is None, "find nothing")
    rows = s.ablation_rows(sw)
    check(list(rows) == ["none"] and list(rows["none"]) == ["best"], "ablation rows %s" % rows)
    r = rows["none"]["best"]
    la = sw.t["reference__none__best__replay"].mean(1)
    check(abs(r["ratio"] - la.mean() / sw.t["reference__none__best__no_replay"].mean(1).mean()) < 1e-12, "ratio")
    check(not s.published_like(rows["none"]), "published_like needs both cases")
    lines = s.ablation_section(d)
    check(any("none (the preset)" in ln for ln in lines), "ablation table")
    check(os.path.exists(os.path.join(s.FIGS, "ablation_switches.png")), "ablation figure")

finish("science")
