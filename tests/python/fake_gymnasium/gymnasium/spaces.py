"""gymnasium.spaces.Space, Box and Dict as documented (shape, dtype, seed, sample, contains)."""
import numpy as np

from gymnasium.utils import seeding


class Space:
    shape = property(lambda self: self._shape)

    def __init__(self, shape=None, dtype=None, seed=None):
        self._shape, self._np_random = (None if shape is None else tuple(shape)), None
        self.dtype = np.dtype(dtype) if dtype is not None else None
        if seed is not None:
            self.seed(seed)

    @property
    def np_random(self):
        return self._np_random if self._np_random is not None else self._seeded()

    def _seeded(self):
        self.seed()
        return self._np_random

    def seed(self, seed=None):
        self._np_random, used = seeding.np_random(seed)
        return used

    def __contains__(self, x):
        return self.contains(x)


class Box(Space):
    def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
        dtype = np.dtype(dtype)
        shape = tuple(shape) if shape is not None else np.broadcast(np.asarray(low), np.asarray(high)).shape
        self.low = np.full(shape, low, dtype=dtype) if np.isscalar(low) else np.asarray(low, dtype=dtype)
        self.high = np.full(shape, high, dtype=dtype) if np.isscalar(high) else np.asarray(high, dtype=dtype)
        assert self.low.shape == shape and self.high.shape == shape
        super().__init__(shape, dtype, seed)

    def sample(self):
        x = self.np_random.uniform(self.low, self.high, self.shape).astype(self.dtype)
        return np.minimum(np.maximum(x, self.low), self.high)

    def contains(self, x):
        if not isinstance(x, np.ndarray):
            x = np.asarray(x, dtype=self.dtype)
        return bool(np.can_cast(x.dtype, self.dtype) and x.shape == self.shape and np.all(x >= self.low)
                    and np.all(x <= self.high))


class Dict(Space):
    def __init__(self, spaces=None, seed=None, **kw):
        self.spaces = dict(sorted(dict(spaces or {}, **kw).items()))
        super().__init__(None, None, None)
        if seed is not None:
            self.seed(seed)

    def seed(self, seed=None):
        rng, _ = seeding.np_random(seed)
        return {k: s.seed(int(rng.integers(2**31 - 1))) for k, s in self.spaces.items()}

    def sample(self):
        return {k: s.sample() for k, s in self.spaces.items()}

    def contains(self, x):
        return isinstance(x, dict) and x.keys() == self.spaces.keys() and all(x[k] in s for k, s in self.spaces.items())

    def __getitem__(self, key):
        return self.spaces[key]

    def keys(self):
        return self.spaces.keys()
