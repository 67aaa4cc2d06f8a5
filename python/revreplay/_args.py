"""Arguments: Python's types, the command line's meaning (revreplay's functions and MazeEnv).

Every argument is checked before anything runs: a misspelt keyword, a float or a bool for an
integer, a non-bool for a bool is a TypeError naming the argument; a value out of its range a
ValueError naming it and the range (from the core's tables); a key given twice, under any
spelling, a ValueError.
"""
from __future__ import annotations

import difflib
import inspect
import numbers
import operator
import os
import secrets

import numpy as np

try:
    from . import _core
except ImportError as _missing:  # the compiled core is not built here; revreplay.results needs none
    _core, CORE_MISSING = None, _missing
else:
    CORE_MISSING = None

# The command line's tables (src/experiment/arguments.hpp, the parameter table): keyword
# shortcut -> parameter key (--tau-e is tau_e=), and each parameter's kind.
SHORTCUTS = dict(_core.shortcuts()) if _core is not None else {}
KINDS = dict(_core.param_kinds()) if _core is not None else {}


def need_core():
    if _core is None:
        raise ImportError("revreplay's compiled core (_core) is not in %s: build it (cmake --build build) and use "
                          "PYTHONPATH=build/python, or install it (pip install .); revreplay.results works without it"
                          % os.path.dirname(os.path.abspath(__file__))) from CORE_MISSING
    return _core


def what(value):
    return "%s %r" % (type(value).__name__, value)


def integer(func, name, value):
    """An integer argument as a Python int (int or numpy integer; a bool is not one)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError("%s(): %s must be an integer, not %s" % (func, name, what(value)))
    return operator.index(value)


def real(func, name, value):
    """A real argument as a float (int, float or numpy number; a bool is not one)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError("%s(): %s must be a number, not %s" % (func, name, what(value)))
    return float(value)


def boolean(func, name, value):
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError("%s(): %s must be True or False, not %s" % (func, name, what(value)))
    return bool(value)


def text_arg(func, name, value):
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if not isinstance(value, str):
        raise TypeError("%s(): %s must be a str, not %s" % (func, name, what(value)))
    return value


def unknown_keywords(func, given, signature_of):
    """TypeError for the first extra keyword (one that **shortcuts caught) that is no shortcut."""
    for name in given:
        if name not in SHORTCUTS:
            named = [n for n, p in inspect.signature(signature_of).parameters.items()
                     if n != "self" and p.kind not in (p.VAR_KEYWORD, p.VAR_POSITIONAL)]
            every = sorted(set(named) | set(SHORTCUTS))
            near = difflib.get_close_matches(name, every, n=1, cutoff=0.6)
            raise TypeError("%s() got an unexpected keyword argument %r (%s)" % (
                func, name, "did you mean %r?" % near[0] if near else "its keywords: " + ", ".join(every)))


def value_text(func, where, key, value):
    """A parameter value as the command line's text, after checking its Python type against the
    parameter's kind (a str is passed on as the command line's own text)."""
    if isinstance(value, str):
        return value
    kind = KINDS.get(key)
    if kind == "boolean" or (kind is None and isinstance(value, (bool, np.bool_))):
        if not isinstance(value, (bool, np.bool_)):
            raise TypeError("%s(): %s (%s, a bool) must be True or False, not %s" % (func, where, key, what(value)))
        return "true" if value else "false"
    if kind == "trials" and not (isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))):
        raise TypeError("%s(): %s (%s, a range of trials) must be a str ('all', '5-10', '5-', '-10') or an int, not %s" % (
            func, where, key, what(value)))
    if kind == "choice":
        raise TypeError("%s(): %s (%s, a choice) must be a str, not %s" % (func, where, key, what(value)))
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError("%s(): %s (%s) must be a number, not %s" % (func, where, key, what(value)))
    if isinstance(value, numbers.Integral):
        return str(operator.index(value))
    if kind == "integer":
        raise TypeError("%s(): %s (%s, an integer) must be an int, not %s" % (func, where, key, what(value)))
    return repr(float(value))  # round-trips exactly


def overrides(func, overrides, shortcuts) -> list[str]:
    """'key=value' strings from an overrides dict and shortcut keywords (None: not given). A key
    given twice, however spelt (" learn.eta" and "learn.eta", eta= and "learn.eta"), is refused."""
    out, where = [], {}

    def add(spelling, value, label, shown):
        key = _core.param_key(spelling)  # what the core reads the spelling as (None: no such key)
        meaning = key if key is not None else spelling.strip()
        if meaning in where:
            raise ValueError("%s and %s both set '%s'; give it once" % (where[meaning], shown, meaning))
        where[meaning] = shown
        out.append("%s=%s" % (spelling, value_text(func, label, meaning, value)))

    if overrides is not None:
        if not hasattr(overrides, "items"):
            raise TypeError("%s(): overrides must be a dict {'section.key': value}, not %s" % (func, what(overrides)))
        for k, value in overrides.items():
            if not isinstance(k, str):
                raise TypeError("%s(): overrides keys must be str ('section.key'), not %s" % (func, what(k)))
            add(k, value, "overrides[%r]" % k, "overrides[%r]" % k)
    for name, value in shortcuts.items():
        if value is not None:
            add(SHORTCUTS[name], value, "%s=" % name, "%s=%r" % (name, value))
    return out




def seed_or_entropy(func, value):
    """A seed argument: an integer (checked like the others; its range by the core), or None for
    fresh entropy (as numpy and Gymnasium read it): a seed drawn from the OS, returned so that it
    can be recorded and the call repeated."""
    if value is None:
        return secrets.randbelow(2**63)
    return integer(func, "seed", value)


def flag(func, name, value):
    """True, False or None."""
    return None if value is None else boolean(func, name, value)
