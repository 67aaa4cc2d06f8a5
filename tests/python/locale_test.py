"""A Python process's locale changes no number (issue 21): after locale.setlocale(LC_ALL,
"de_DE.UTF-8") (a decimal comma) every call gives what it gives in the "C" locale, bit for bit.
The reported case - every call failing, blaming the built-in preset - and a property-style test
over the variations: every function (params, run on both engines, trace, MazeEnv), both presets,
an .ini preset file and overrides with fractional numbers (as floats and as text), and the locale
set as LC_ALL or as LC_NUMERIC only, in every installed locale with a decimal comma.

Each case runs in a child process (a locale is process-wide), which prints its results as JSON
with every float written by repr (exact); the outputs must be identical text.

    PYTHONPATH=build/python /usr/bin/python3 tests/python/locale_test.py
"""
import json
import locale
import os
import subprocess
import sys
import tempfile
import textwrap
import unittest

CHILD = textwrap.dedent(r"""
    import json, locale, sys
    import numpy as np
    category, name, case, ini = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4]
    if name != "C":
        locale.setlocale(getattr(locale, category), name)
        assert locale.localeconv()["decimal_point"] != ".", locale.localeconv()
    import revreplay

    def exact(x):  # JSON-able, every float as its repr (no locale, no rounding)
        if isinstance(x, dict):
            return {str(k): exact(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [exact(v) for v in x]
        if isinstance(x, np.ndarray):
            return [repr(float(v)) for v in x.ravel()] + [list(x.shape)]
        if isinstance(x, (float, np.floating)):
            return repr(float(x))
        if isinstance(x, (np.integer, np.bool_)):
            return x.item()
        return x

    fast = dict(body="kinematic", integrator="euler")
    traj = np.column_stack([np.linspace(0, 2, 201), np.linspace(-0.5, 0.4, 201), np.linspace(0, 0.3, 201),
                            np.zeros(201), np.zeros(201)])
    out = {}
    if case == "reported":
        out["params"] = revreplay.params()
    elif case == "params":
        out["reference"] = revreplay.params("reference", {"learn.tau_e": 0.04, "learn.eta": "2.5e-1"}, dt=0.005)
        out["paper"] = revreplay.params("paper", {"goal.x": "-0.25"})
        out["ini"] = revreplay.params(ini)
    elif case == "run":
        df = revreplay.run(experiments=2, trials=3, tau_e=0.04, eta=1.5, seed=3, **fast)
        out["trials"] = {c: exact(df[c].to_numpy()) for c in df.columns}
        out["config"] = df.attrs["config"]
    elif case == "run_default_engine":
        df = revreplay.run(experiments=1, trials=1, overrides={"trial.timeout": "20.5"}, record_activity=True,
                           activity_dt=0.05)
        out["trials"] = {c: exact(df[c].to_numpy()) for c in df.columns}
        out["activity"] = exact(df.attrs["activity"][0]["pose"])
    elif case == "trace":
        tr = revreplay.trace(traj, integrator="euler", sample_dt=0.02, snapshot_at=[0.5])
        out = {k: exact(tr[k]) for k in ("t", "rates", "weights_final", "event_t", "event_name")}
        tr = revreplay.trace(traj[:101], rtol=1e-5)
        out["cvode"] = exact(tr["rates"][-1])
    elif case == "maze_env":
        with revreplay.MazeEnv(seed=2, overrides={"trial.timeout": 15.5}, **fast) as env:
            obs, info = env.reset()
            steps = []
            for _ in range(20):
                obs, reward, term, trunc, info = env.step(0.5 * info.get("network_heading", 0.0) + 0.25)
                steps.append(exact([obs["pose"], reward, term, trunc]))
                if term or trunc:
                    break
        out["steps"] = steps
    print(json.dumps(exact(out), sort_keys=True))
""")

INI = "[learn]\ntau_e = 0.04\neta = 0.5\n[goal]\nx = 0.25\ny = 0.55\n"


def comma_locales():
    """Installed locales whose decimal point is not '.' (de_DE.UTF-8 first)."""
    found = []
    names = ["de_DE.UTF-8", "fr_FR.UTF-8", "nl_NL.UTF-8", "es_ES.UTF-8", "it_IT.UTF-8", "ru_RU.UTF-8", "pt_BR.UTF-8"]
    for name in names:
        try:
            locale.setlocale(locale.LC_ALL, name)
        except locale.Error:
            continue
        try:
            if locale.localeconv()["decimal_point"] != ".":
                found.append(name)
        finally:
            locale.setlocale(locale.LC_ALL, "C")
    return found


class LocaleIndependence(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.locales = comma_locales()
        if "de_DE.UTF-8" not in cls.locales:
            raise AssertionError("the de_DE.UTF-8 locale is not installed: on Debian, uncomment it in "
                                 "/etc/locale.gen and run locale-gen (scripts/setup.sh does)")
        cls.tmp = tempfile.TemporaryDirectory()
        cls.ini = os.path.join(cls.tmp.name, "decimals.ini")
        with open(cls.ini, "w") as f:
            f.write(INI)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def child(self, case, name, category="LC_ALL"):
        r = subprocess.run([sys.executable, "-c", CHILD, category, name, case, self.ini], capture_output=True, text=True,
                           env=dict(os.environ, LC_ALL="C", LANG="C"))
        self.assertEqual(r.returncode, 0, "%s under %s (%s): %s" % (case, name, category, r.stderr[-3000:]))
        return r.stdout

    def same_under(self, case, name, category="LC_ALL"):
        c = self.child(case, "C")
        got = self.child(case, name, category)
        self.assertEqual(got, c, "%s under %s (%s) differs from the C locale" % (case, name, category))
        return json.loads(c)

    def test_reported(self):
        # Every call failed, blaming the built-in preset ("models/reference.ini:12: key
        # 'place.tau_I' value '0.05' is not a finite number").
        p = self.same_under("reported", "de_DE.UTF-8")["params"]
        self.assertEqual(p["place.tau_I"], "0.05")

    def test_every_function_every_locale_both_categories(self):
        for case in ("params", "run", "trace", "maze_env", "run_default_engine"):
            for name in self.locales:
                for category in ("LC_ALL", "LC_NUMERIC"):
                    if case == "run_default_engine" and (name != "de_DE.UTF-8" or category != "LC_ALL"):
                        continue  # (the slow engine once)
                    with self.subTest(case=case, locale=name, category=category):
                        out = self.same_under(case, name, category)
                        if case == "params":
                            self.assertEqual(out["ini"]["goal.y"], "0.55")
                            self.assertEqual(out["reference"]["learn.eta"], "0.25")


if __name__ == "__main__":
    unittest.main(argv=["locale_test", "-v"])
