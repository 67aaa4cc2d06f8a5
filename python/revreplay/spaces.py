"""Minimal spaces and Env base for MazeEnv when the `gymnasium` package is not installed.

They follow Gymnasium's documented API (v1.x) for what MazeEnv uses, so that code written against
Gymnasium runs on them: Box (low, high, shape, dtype; sample, contains / `in`, seed, is_bounded),
Dict (a mapping of named spaces; sample, contains, seed) and Env (np_random seeded by
reset(seed=...), np_random_seed, unwrapped, spec, render_mode, metadata, the with-statement).
np_random(seed) is Gymnasium's seeding: numpy's PCG64 on SeedSequence(seed), so a seed gives the
same generator with or without Gymnasium. When `gymnasium` is importable, revreplay uses its
spaces and Env instead (revreplay/env.py).
"""
from __future__ import annotations

import numbers

import numpy as np


def np_random(seed: int | None = None) -> tuple[np.random.Generator, int]:
    """A generator and its seed: numpy's PCG64 on SeedSequence(seed); None draws fresh entropy."""
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0):
        raise ValueError("a seed must be a non-negative integer or None, not %r" % (seed,))
    seq = np.random.SeedSequence(None if seed is None else int(seed))
    return np.random.Generator(np.random.PCG64(seq)), int(seq.entropy)


class Space:
    """A set of values with a shape and a dtype, and its own generator for sample()."""

    def __init__(self, shape=None, dtype=None, seed=None):
        self._shape = None if shape is None else tuple(int(n) for n in shape)
        self.dtype = None if dtype is None else np.dtype(dtype)
        self._np_random = None
        if seed is not None:
            self.seed(seed)

    @property
    def shape(self):
        return self._shape

    @property
    def np_random(self) -> np.random.Generator:
        if self._np_random is None:
            self.seed()
        return self._np_random

    def seed(self, seed: int | None = None):
        self._np_random, used = np_random(seed)
        return used

    def contains(self, x) -> bool:
        raise NotImplementedError

    def __contains__(self, x) -> bool:
        return self.contains(x)

    def sample(self):
        raise NotImplementedError


class Box(Space):
    """The box [low, high] of R^shape (bounds broadcast to the shape), as gymnasium.spaces.Box."""

    def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
        dtype = np.dtype(dtype)
        if shape is None:
            shape = np.broadcast_shapes(np.shape(low), np.shape(high))
        shape = tuple(int(n) for n in shape)
        self.low = np.broadcast_to(np.asarray(low, dtype=dtype), shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=dtype), shape).copy()
        if np.any(self.low > self.high):
            raise ValueError("Box: low must not exceed high")
        super().__init__(shape, dtype, seed)

    def is_bounded(self, manner: str = "both") -> bool:
        below, above = bool(np.all(np.isfinite(self.low))), bool(np.all(np.isfinite(self.high)))
        return {"both": below and above, "below": below, "above": above}[manner]

    def sample(self):
        if not self.is_bounded():
            raise ValueError("Box.sample: this minimal Box samples bounded boxes only")
        u = self.np_random.uniform(self.low.astype(np.float64), self.high.astype(np.float64), self.shape)
        return np.clip(u.astype(self.dtype), self.low, self.high)

    def contains(self, x) -> bool:
        if not isinstance(x, np.ndarray):
            try:
                x = np.asarray(x, dtype=self.dtype)
            except (ValueError, TypeError):
                return False
        return bool(np.can_cast(x.dtype, self.dtype) and x.shape == self.shape
                    and np.all(x >= self.low) and np.all(x <= self.high))

    def __eq__(self, other):
        return (isinstance(other, Box) and self.shape == other.shape and self.dtype == other.dtype
                and np.array_equal(self.low, other.low) and np.array_equal(self.high, other.high))

    def __repr__(self):
        return "Box(%s, %s, %s, %s)" % (self.low.min(), self.high.max(), self.shape, self.dtype)


class Dict(Space):
    """Named spaces; an element is a dict with the same keys, each in its space."""

    def __init__(self, spaces=None, seed=None, **named):
        spaces = dict(spaces or {}, **named)
        self.spaces = dict(sorted(spaces.items()))
        super().__init__(None, None, None)
        if seed is not None:
            self.seed(seed)

    def seed(self, seed: int | None = None):
        """Seeds every subspace from one generator; returns {key: subseed}."""
        rng, _ = np_random(seed)
        subseeds = {k: int(s) for k, s in zip(self.spaces, rng.integers(np.iinfo(np.int32).max, size=len(self.spaces)))}
        for k, s in subseeds.items():
            self.spaces[k].seed(s)
        return subseeds

    def sample(self):
        return {k: s.sample() for k, s in self.spaces.items()}

    def contains(self, x) -> bool:
        return isinstance(x, dict) and x.keys() == self.spaces.keys() and all(x[k] in s for k, s in self.spaces.items())

    def __getitem__(self, key):
        return self.spaces[key]

    def keys(self):
        return self.spaces.keys()

    def values(self):
        return self.spaces.values()

    def items(self):
        return self.spaces.items()

    def __iter__(self):
        return iter(self.spaces)

    def __len__(self):
        return len(self.spaces)

    def __eq__(self, other):
        return isinstance(other, Dict) and self.spaces == other.spaces

    def __repr__(self):
        return "Dict(%s)" % ", ".join("%r: %r" % kv for kv in self.spaces.items())


class Env:
    """What MazeEnv takes from gymnasium.Env when Gymnasium is not installed."""

    metadata: dict = {"render_modes": []}
    render_mode = None
    spec = None
    _np_random = None
    _np_random_seed = None

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._np_random, self._np_random_seed = np_random(seed)

    @property
    def np_random(self) -> np.random.Generator:
        if self._np_random is None:
            self._np_random, self._np_random_seed = np_random()
        return self._np_random

    @np_random.setter
    def np_random(self, value: np.random.Generator):
        self._np_random, self._np_random_seed = value, -1

    @property
    def np_random_seed(self) -> int:
        if self._np_random_seed is None:
            self._np_random, self._np_random_seed = np_random()
        return self._np_random_seed

    @property
    def unwrapped(self):
        return self

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __str__(self):
        return "<%s instance>" % type(self).__name__ if self.spec is None else "<%s<%s>>" % (type(self).__name__, self.spec.id)
