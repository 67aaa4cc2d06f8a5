"""Python is as strict as the command line (issue 21, item 5): every argument of run, trace, params
and MazeEnv is checked before anything runs. One class per kind of bad input, each with the
reported reproducers and a property-style test that tries the variations (every function, every
argument of the kind, other spellings and values):

- an unknown keyword is a TypeError naming it (never a bare KeyError);
- a non-integer for an integer (a float, even 2.0; a bool; a str) is a TypeError naming the
  argument (run(trials=2.7) must not run 2 trials);
- a non-bool for a bool is a TypeError naming the argument, and so is a non-number for a real;
- a value of the wrong Python type for a parameter (overrides or a shortcut) is a TypeError
  naming the key;
- an out-of-range integer is a ValueError naming the argument and its range (never pybind11's
  signature dump, never a wrap-around), at any size;
- a key given twice, under any spelling, is a ValueError.

    PYTHONPATH=build/python /usr/bin/python3 tests/python/arguments_test.py
"""
import inspect
import itertools
import unittest

import numpy as np

import revreplay
from revreplay import _core

FAST = dict(body="kinematic", integrator="euler")
TRAJ = np.column_stack([np.linspace(0, 1, 101), np.linspace(-0.5, 0.5, 101), np.zeros(101), np.zeros(101), np.zeros(101)])
SIGNATURE_DUMP = "incompatible function arguments"


def call(name, **kw):
    """One cheap call of a front-end function with keyword arguments `kw`."""
    if name == "run":
        return revreplay.run(**dict(dict(FAST, experiments=1, trials=1), **kw))
    if name == "trace":
        return revreplay.trace(TRAJ, **dict(dict(integrator="euler"), **kw))
    if name == "params":
        return revreplay.params(**kw)
    if name == "MazeEnv":
        env = revreplay.MazeEnv(**dict(FAST, **kw))
        env.close()
        return env
    if name == "MazeEnv.reset":
        with revreplay.MazeEnv(**FAST) as env:
            return env.reset(**kw)
    if name == "MazeEnv.step":
        with revreplay.MazeEnv(**FAST) as env:
            env.reset()
            return env.step(**kw)
    raise AssertionError(name)


FUNCTIONS = ("run", "trace", "params", "MazeEnv")


def refused(test, table, values, error=TypeError):
    """Every function x argument of `table` x value raises `error` naming the argument (never
    pybind11's signature dump)."""
    for name, args in table.items():
        for arg, bad in itertools.product(args, values):
            with test.subTest(function=name, argument=arg, value=bad):
                with test.assertRaises(error) as e:
                    call(name, **{arg: bad})
                test.assertIn(arg, str(e.exception))
                test.assertNotIn(SIGNATURE_DUMP, str(e.exception))


def keywords(name):
    f = {"run": revreplay.run, "trace": revreplay.trace, "params": revreplay.params,
         "MazeEnv": revreplay.MazeEnv.__init__}[name]
    return [n for n, p in inspect.signature(f).parameters.items() if n != "self" and p.kind == p.POSITIONAL_OR_KEYWORD]


class UnknownKeywordIsTypeError(unittest.TestCase):
    def test_reported(self):
        for name, kw, word in (("run", {"tau": 0.1}, "tau"), ("params", {"tauE": 1}, "tauE"),
                               ("run", {"record_trajectory": True}, "record_trajectory"),
                               ("trace", {"experiments": 2}, "experiments")):
            with self.assertRaisesRegex(TypeError, "unexpected keyword argument '%s'" % word):
                call(name, **kw)
        with self.assertRaisesRegex(TypeError, "did you mean 'tau_e'"):
            revreplay.run(tau=0.1)

    def test_every_misspelling_of_every_keyword_in_every_function(self):
        shortcuts = dict(_core.shortcuts())
        for name in FUNCTIONS:
            valid = set(keywords(name)) | set(shortcuts)
            for word in sorted(set(keywords(name)) | set(shortcuts)):
                spellings = {word.upper(), word.title(), word.replace("_", "-"), word.replace("_", ""), word + "s",
                             word[:-1], "_" + word, word.replace("_", "").capitalize()}
                for bad in sorted(spellings - valid - {""}):
                    with self.subTest(function=name, keyword=bad):
                        with self.assertRaises(TypeError) as e:
                            call(name, **{bad: 1})
                        self.assertIn(repr(bad), str(e.exception))

    def test_every_command_line_shortcut_is_a_keyword(self):
        # The shortcuts come from the command line's table: precond (--precond) is one too.
        shortcuts = dict(_core.shortcuts())
        self.assertEqual(shortcuts["tau_e"], "learn.tau_e")
        self.assertEqual(shortcuts["precond"], "numerics.precond")
        self.assertEqual(revreplay.params(precond="jacobi")["numerics.precond"], "jacobi")
        for kw, key in shortcuts.items():
            value = FAST.get(kw, revreplay.params()[key])  # (the fast engine keeps run cheap)
            for name in FUNCTIONS:
                with self.subTest(function=name, keyword=kw):
                    call(name, **{kw: value})  # accepted everywhere


INTEGERS = {"run": ("trials", "experiments", "seed", "threads"), "trace": ("seed",), "MazeEnv": ("seed",),
            "MazeEnv.reset": ("seed",)}
NOT_INTEGERS = (2.7, 2.0, np.float64(3.0), True, False, np.bool_(True), "3", 3 + 0j, [3], b"3")


class NonIntegerIsTypeError(unittest.TestCase):
    def test_reported(self):
        for kw in ({"trials": 2.7}, {"seed": 1.5}, {"threads": 1.5}, {"trials": True}):
            with self.assertRaisesRegex(TypeError, "%s must be an integer" % next(iter(kw))):
                call("run", **kw)

    def test_every_integer_argument_refuses_every_non_integer(self):
        refused(self, INTEGERS, NOT_INTEGERS)

    def test_numpy_integers_are_integers(self):
        a = call("run", trials=np.int64(2), seed=np.uint8(3), threads=np.int32(1))
        b = call("run", trials=2, seed=3, threads=1)
        self.assertTrue(a.equals(b))
        call("trace", seed=np.int16(2))
        call("MazeEnv.reset", seed=np.int64(4))


BOOLEANS = {"run": ("record_activity", "replay"), "trace": ("replay",), "params": ("replay",), "MazeEnv": ("replay",)}
NOT_BOOLEANS = (1, 0, 1.0, np.int64(1), 2, [True])


class NonBooleanIsTypeError(unittest.TestCase):
    def test_reported(self):
        with self.assertRaisesRegex(TypeError, "record_activity must be True or False"):
            call("run", record_activity=1)

    def test_every_boolean_argument_refuses_every_non_boolean(self):
        refused(self, BOOLEANS, NOT_BOOLEANS)
        for ok in (True, False, np.bool_(True), "on", "false"):  # a str is the command line's own text
            call("params", replay=ok)


REALS = {"run": ("activity_dt",), "trace": ("sample_dt",), "MazeEnv.step": ("heading",)}
NOT_REALS = (True, np.bool_(False), "0.1", [0.1], 1j)


class NonNumberIsTypeError(unittest.TestCase):
    """The real arguments (and snapshot_at's times) take numbers, not bools or str."""

    def test_every_real_argument_refuses_every_non_number(self):
        refused(self, REALS, NOT_REALS)
        for bad in (0.5, "1", [1, "x"], [True]):
            with self.subTest(snapshot_at=bad):
                with self.assertRaisesRegex(TypeError, "snapshot_at"):
                    call("trace", snapshot_at=bad)
        call("MazeEnv.step", heading=np.float32(1))
        call("trace", sample_dt=np.float64(0.02), snapshot_at=(np.float64(0.5), 1))


class WrongTypeForAParameterIsTypeError(unittest.TestCase):
    """A value of overrides (or a shortcut) whose Python type cannot be its parameter's kind."""

    def test_reported(self):
        for key, bad in (("replay.cells", 2.7), ("replay.cells", 2.0), ("replay.enabled", 1), ("learn.eta", True),
                         ("body.model", 1)):
            with self.assertRaises(TypeError) as e:
                revreplay.params(overrides={key: bad})
            self.assertIn(key, str(e.exception))

    def test_every_parameter_refuses_the_wrong_types_and_takes_its_own(self):
        kinds = dict(_core.param_kinds())
        resolved = revreplay.params()
        wrong = {"real": (True, [1.0], {}), "integer": (1.5, 2.0, True, [1]), "boolean": (1, 0, 1.0, [True]),
                 "choice": (1, 1.0, True), "trials": (1.5, 2.0, True, [1])}
        for key, kind in kinds.items():
            for bad in wrong[kind]:
                with self.subTest(key=key, value=bad):
                    with self.assertRaises(TypeError) as e:
                        revreplay.params(overrides={key: bad})
                    self.assertIn(key, str(e.exception))
            with self.subTest(key=key, value="its own"):
                self.assertEqual(revreplay.params(overrides={key: resolved[key]}), resolved)
        for bad in (1, "x", [("learn.eta", 1)]):
            with self.assertRaises(TypeError):
                revreplay.params(overrides=bad)
        with self.assertRaises(TypeError):
            revreplay.params(overrides={1: 2})


# (Seeds are at most 2**63 - 1, as on the command line: the manifest records them as JSON integers.)
RANGES = {"trials": (1, 100000), "experiments": (1, 10000000), "seed": (0, 2**63 - 1), "threads": (1, 1024)}


class OutOfRangeIsValueError(unittest.TestCase):
    def test_the_ranges_are_the_command_lines(self):
        limits = dict(_core.limits())
        for arg, (lo, hi) in RANGES.items():
            self.assertEqual(tuple(limits[arg]), (lo, hi), arg)
        self.assertEqual(tuple(limits["activity_dt"]), (1e-4, 60.0))

    def test_reported(self):
        for kw in ({"trials": 0}, {"experiments": 0}, {"threads": 0}, {"seed": -1}, {"trials": 10**30}):
            arg = next(iter(kw))
            with self.assertRaisesRegex(ValueError, r"%s .* must be in \[%d, %d\]" % (arg, *RANGES[arg])):
                call("run", **kw)

    def test_every_integer_argument_at_and_beyond_its_bounds(self):
        for name, args in INTEGERS.items():
            for arg in args:
                lo, hi = RANGES[arg]
                for bad in (lo - 1, hi + 1, lo - 2**70, hi + 2**70, -(2**63) - 1, 2**63, 2**64, -1):
                    if lo <= bad <= hi:
                        continue
                    with self.subTest(function=name, argument=arg, value=bad):
                        with self.assertRaises(ValueError) as e:
                            call(name, **{arg: bad})
                        m = str(e.exception)
                        self.assertIn("%s %d must be in [%d, %d]" % (arg, bad, lo, hi), m)
                        self.assertNotIn(SIGNATURE_DUMP, m)
                with self.subTest(function=name, argument=arg, value=lo):
                    call(name, **{arg: lo})
        call("run", seed=2**63 - 1)
        call("run", threads=1024)
        call("MazeEnv", seed=2**63 - 1)
        for bad in (0, 1e-5, 61, float("nan"), float("inf")):
            with self.assertRaisesRegex(ValueError, r"activity_dt .* must be in \[0.0001, 60\] s"):
                call("run", record_activity=True, activity_dt=bad)


class KeyGivenTwiceIsRefused(unittest.TestCase):
    def test_reported(self):
        with self.assertRaisesRegex(ValueError, r"overrides\['learn.eta'\] and eta=2 both set 'learn.eta'"):
            call("run", overrides={"learn.eta": 1}, eta=2)
        with self.assertRaisesRegex(ValueError, "both set 'learn.eta'"):
            call("run", overrides={"learn.eta": 1, " learn.eta\t": 2})

    def test_every_shortcut_against_its_key_in_every_function(self):
        resolved = revreplay.params()
        for kw, key in dict(_core.shortcuts()).items():
            for name, spelling in itertools.product(FUNCTIONS, (key, " " + key, key + " ", "\t" + key + "\r\n")):
                with self.subTest(function=name, keyword=kw, spelling=spelling):
                    with self.assertRaisesRegex(ValueError, "both set '%s'" % key):
                        call(name, overrides={spelling: resolved[key]}, **{kw: resolved[key]})
            with self.subTest(spellings="two of %s" % key):
                with self.assertRaisesRegex(ValueError, "both set '%s'" % key):
                    revreplay.params(overrides={key: resolved[key], " %s " % key: resolved[key]})


if __name__ == "__main__":
    unittest.main(argv=["arguments_test", "-v"])
