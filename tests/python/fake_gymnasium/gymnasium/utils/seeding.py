"""np_random(seed) -> (Generator, seed used): PCG64 on SeedSequence(seed), as documented."""
import numpy as np

from gymnasium import error


def np_random(seed=None):
    if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool) or seed < 0):
        raise error.Error("seed must be a non-negative int or None, got %r" % (seed,))
    seq = np.random.SeedSequence(seed)
    return np.random.Generator(np.random.PCG64(seq)), seq.entropy
