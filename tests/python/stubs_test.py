"""The type stubs match the module (Python.StubsMatchTheModule): revreplay/_core.pyi declares every
function, class and method of the compiled revreplay._core with the parameters, in the order and
with the defaults, that the module itself reports (pybind11's signature line of each docstring);
the package is marked typed (py.typed) and its public functions are annotated.

    PYTHONPATH=build/python /usr/bin/python3 tests/python/stubs_test.py
"""
import ast
import inspect
import os
import re
import unittest

import revreplay
from revreplay import _core

PKG = os.path.dirname(revreplay.__file__)


def split_top(text):
    """Split on the commas that are not inside brackets."""
    out, depth, cur = [], 0, ""
    for ch in text:
        if ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    if cur.strip():
        out.append(cur)
    return [p.strip() for p in out]


def real_params(obj, name):
    """[(parameter, has_default)] from pybind11's first docstring line 'name(a: T, b: T = d) -> R'."""
    line = obj.__doc__.strip().splitlines()[0]
    m = re.match(r"%s\((.*)\)\s*->" % re.escape(name), line)
    assert m, "no signature line in %s's docstring: %r" % (name, line)
    params = []
    for p in split_top(m.group(1)):
        pname = p.split(":")[0].split("=")[0].strip()
        if pname != "self":
            params.append((pname, "=" in p))
    return params


def stub_params(fn):
    args = fn.args
    names = [a.arg for a in args.args if a.arg != "self"]
    n_def = len(args.defaults)
    return [(n, i >= len(names) - n_def) for i, n in enumerate(names)]


class Stubs(unittest.TestCase):
    def setUp(self):
        with open(os.path.join(PKG, "_core.pyi")) as f:
            self.tree = ast.parse(f.read())

    def test_every_function_and_method_matches(self):
        funcs = {n.name: n for n in self.tree.body if isinstance(n, ast.FunctionDef)}
        classes = {n.name: n for n in self.tree.body if isinstance(n, ast.ClassDef)}
        real_funcs = {n for n, v in vars(_core).items() if callable(v) and not isinstance(v, type) and not n.startswith("_")}
        self.assertEqual(set(funcs), real_funcs)
        for name, fn in funcs.items():
            with self.subTest(function=name):
                self.assertEqual(stub_params(fn), real_params(getattr(_core, name), name))
        real_classes = {n for n, v in vars(_core).items() if isinstance(v, type)}
        self.assertEqual(set(classes), real_classes)
        env = classes["Env"]
        methods = {n.name: n for n in env.body if isinstance(n, ast.FunctionDef)}
        real_methods = {n for n in dir(_core.Env) if not n.startswith("_") and callable(getattr(_core.Env, n))}
        self.assertEqual(set(methods) - {"__init__"}, real_methods)
        for name, fn in methods.items():
            with self.subTest(method=name):
                self.assertEqual(stub_params(fn), real_params(getattr(_core.Env, name), name))

    def test_attributes(self):
        names = {t.target.id for t in self.tree.body if isinstance(t, ast.AnnAssign)}
        self.assertEqual(names, {"__version__", "git_revision", "n_place", "n_action"})
        for n in names:
            self.assertTrue(hasattr(_core, n), n)

    def test_typed_package_with_annotated_api(self):
        self.assertTrue(os.path.isfile(os.path.join(PKG, "py.typed")))
        for f in (revreplay.params, revreplay.param_table, revreplay.trace, revreplay.run, revreplay.animate,
                  revreplay.MazeEnv.__init__, revreplay.MazeEnv.reset):
            for name, p in inspect.signature(f).parameters.items():
                if name in ("self", "shortcuts", "trajectory", "weights", "snapshot_at", "progress", "activity",
                            "dtype", "heading"):
                    continue
                with self.subTest(function=f.__qualname__, parameter=name):
                    self.assertIsNot(p.annotation, inspect.Parameter.empty)
        self.assertEqual(revreplay.__version__, _core.__version__)


if __name__ == "__main__":
    unittest.main(argv=["stubs_test", "-v"])
