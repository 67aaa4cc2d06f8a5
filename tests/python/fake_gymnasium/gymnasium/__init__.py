"""A stand-in for the `gymnasium` package (not in Debian's archive), for the conformance test of
revreplay.MazeEnv (tests/python/gymnasium_test.py). It has only what the test and MazeEnv touch,
written from Gymnasium's documented API (v1.x): Env, spaces.Space/Box/Dict, utils.seeding.np_random,
register/make/registry/spec with EnvSpec, error.Error. It is not Gymnasium: it applies no wrappers.
"""
from gymnasium import error, spaces  # noqa: F401
from gymnasium.core import Env  # noqa: F401
from gymnasium.envs.registration import EnvSpec, make, register, registry, spec  # noqa: F401

__version__ = "1.0.0+revreplay-test-stand-in"
