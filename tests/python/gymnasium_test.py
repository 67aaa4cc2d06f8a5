"""MazeEnv conforms to the Gymnasium API (v1.x), checked by the rules Gymnasium documents and its
env checker (gymnasium.utils.env_checker.check_env and the passive checker) applies - Gymnasium
itself is not in Debian's archive, so the rules are written out here - on both variants:

  none  `gymnasium` is not importable: MazeEnv stands on revreplay.spaces (Box, Dict, Env);
  fake  a stand-in `gymnasium` package (tests/python/fake_gymnasium, written from the documented
        API) is importable: MazeEnv must then be a gymnasium.Env with gymnasium.spaces, registered
        as revreplay/MazeEnv-v0 and made by gymnasium.make.

    PYTHONPATH=build/python /usr/bin/python3 tests/python/gymnasium_test.py   # runs both variants
"""
import copy
import inspect
import math
import os
import pickle
import subprocess
import sys
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
VARIANT = os.environ.get("REVREPLAY_GYM_VARIANT")
if VARIANT == "none":
    sys.modules["gymnasium"] = None  # import gymnasium -> ImportError, whatever is installed
elif VARIANT == "fake":
    sys.path.insert(0, os.path.join(HERE, "fake_gymnasium"))

if VARIANT is not None:
    import revreplay
    from revreplay import env as env_module

FAST = dict(body="kinematic", integrator="euler")


def equivalent(a, b):
    """The env checker's data equivalence, exact: same types, dict keys, shapes, dtypes, values."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(equivalent(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(equivalent(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return a.shape == b.shape and a.dtype == b.dtype and bool(np.all(a == b))
    return a == b


def make(**kw):
    return revreplay.MazeEnv(**dict(FAST, **kw))


class Conformance(unittest.TestCase):
    """Each test names the rule of the Gymnasium API (or of its env checker) it checks."""

    def setUp(self):
        self.env = make()

    def tearDown(self):
        self.env.close()

    def test_variant(self):
        # fake: a gymnasium.Env with gymnasium.spaces; none: revreplay.spaces.
        if VARIANT == "fake":
            import gymnasium
            self.assertIsInstance(self.env, gymnasium.Env)
            self.assertIsInstance(self.env.observation_space, gymnasium.spaces.Dict)
            self.assertIsInstance(self.env.action_space, gymnasium.spaces.Box)
            self.assertIsInstance(self.env.observation_space["pose"], gymnasium.spaces.Space)
        else:
            self.assertIsNone(env_module.gymnasium)
            self.assertIsInstance(self.env.action_space, revreplay.spaces.Box)
            self.assertIsInstance(self.env.observation_space, revreplay.spaces.Dict)

    def test_spaces_are_spaces(self):
        # check_action_space / check_observation_space: Box low/high shapes equal the shape, low < high;
        # a Dict space is not empty; the API of a space: shape, dtype, seed, sample, contains.
        a, o = self.env.action_space, self.env.observation_space
        self.assertEqual((a.shape, a.dtype), ((1,), np.float32))
        self.assertEqual(a.low.shape, a.shape)
        self.assertEqual(a.high.shape, a.shape)
        self.assertTrue(np.all(a.low < a.high))
        self.assertEqual(set(o.keys()), {"pose", "rates"})
        for key, shape in (("pose", (3,)), ("rates", (100,))):
            box = o[key]
            self.assertEqual((box.shape, box.dtype, box.low.shape, box.high.shape), (shape, np.float32, shape, shape))
            self.assertTrue(np.all(box.low < box.high))
            self.assertTrue(np.all(np.isfinite(box.low)) and np.all(np.isfinite(box.high)))  # check_space_limit
        a.seed(7)
        x = a.sample()
        a.seed(7)
        self.assertTrue(equivalent(x, a.sample()))  # seed makes sample() repeat
        self.assertIn(x, a)
        self.assertTrue(a.contains(x))
        self.assertNotIn(np.array([7.0], dtype=np.float32), a)
        self.assertIn(o.sample(), o)

    def test_metadata_and_render_mode(self):
        # env_render_passive_checker: render_modes a list of str, render_fps a positive number,
        # render_mode None or one of render_modes.
        md = self.env.metadata
        self.assertIsInstance(md["render_modes"], (list, tuple))
        self.assertTrue(all(isinstance(m, str) for m in md["render_modes"]))
        self.assertGreater(md["render_fps"], 0)
        self.assertIsNone(self.env.render_mode)
        with self.assertRaises(ValueError):
            make(render_mode="human")

    def test_signatures(self):
        # check_reset_seed_determinism / check_reset_options / env_reset_passive_checker: reset has
        # keyword `seed` and `options`, both defaulting to None, and no `return_info`; step takes
        # the action as its one argument; render and close take none.
        sig = inspect.signature(self.env.reset)
        self.assertEqual(sig.parameters["seed"].default, None)
        self.assertEqual(sig.parameters["options"].default, None)
        self.assertNotIn("return_info", sig.parameters)
        self.assertEqual(len(inspect.signature(self.env.step).parameters), 1)
        self.assertEqual(len(inspect.signature(self.env.render).parameters), 0)
        self.assertEqual(len(inspect.signature(self.env.close).parameters), 0)
        self.assertFalse(callable(getattr(self.env, "seed", None)))  # check_seed_deprecation
        self.assertIs(self.env.unwrapped, self.env)

    def test_reset_returns_obs_in_space_and_info(self):
        # check_reset_return_type, check_obs: (obs, info), obs in the observation space with the
        # space's dtypes, info a dict.
        result = self.env.reset()
        self.assertIsInstance(result, tuple)
        self.assertEqual(len(result), 2)
        obs, info = result
        self.assertIn(obs, self.env.observation_space)
        self.assertEqual(obs.keys(), self.env.observation_space.keys())
        for k in obs:
            self.assertIsInstance(obs[k], np.ndarray)
            self.assertEqual(obs[k].dtype, self.env.observation_space[k].dtype)
        self.assertIsInstance(info, dict)

    def test_reset_seed_determinism(self):
        # check_reset_seed_determinism: reset(seed=123) twice gives the same observation, and so
        # does the reset() after each; np_random has the same state after each reset(seed=123)
        # and another after reset(seed=456).
        env = self.env
        o1, _ = env.reset(seed=123)
        self.assertIsNotNone(env.unwrapped._np_random)
        rng1 = copy.deepcopy(env.unwrapped._np_random)
        o2, _ = env.reset()
        o3, _ = env.reset(seed=123)
        rng3 = copy.deepcopy(env.unwrapped._np_random)
        o4, _ = env.reset()
        for o in (o1, o2, o3, o4):
            self.assertIn(o, env.observation_space)
        self.assertTrue(equivalent(o1, o3))
        self.assertTrue(equivalent(o2, o4))
        self.assertEqual(rng1.bit_generator.state, rng3.bit_generator.state)
        env.reset(seed=456)
        self.assertNotEqual(env.unwrapped._np_random.bit_generator.state, rng1.bit_generator.state)
        self.assertEqual(env.np_random_seed, 456)

    def test_np_random_is_seeded_as_gymnasium_seeds(self):
        # Env.reset(seed=s) seeds np_random with s (seeding.np_random: PCG64 on SeedSequence(s)).
        self.env.reset(seed=5)
        ref = np.random.Generator(np.random.PCG64(np.random.SeedSequence(5)))
        self.assertEqual(self.env.np_random.bit_generator.state, ref.bit_generator.state)

    def test_seed_none_is_fresh_entropy(self):
        # reset(seed=None) on an env without a seed: np_random from entropy, which picks the experiment.
        seeds = set()
        for _ in range(2):
            with make(seed=None) as env:
                obs, info = env.reset()
                self.assertIn(obs, env.observation_space)
                seeds.add(info["experiment_seed"])
        self.assertEqual(len(seeds), 2)

    def test_reset_options(self):
        # check_reset_options: reset(options={}) works; MazeEnv's options are honoured.
        self.env.reset(options={})
        obs, info = self.env.reset(seed=3, options={"start": (0.1, -0.2, 1.0), "goal": (-0.3, 0.3)})
        self.assertEqual(info["goal"][:2], (-0.3, 0.3))
        self.assertIn(obs, self.env.observation_space)
        # the first decision comes 0.5 s after the start: the robot is near it
        self.assertLess(math.hypot(obs["pose"][0] - 0.1, obs["pose"][1] + 0.2), 0.2)
        obs, info = self.env.reset(options={"start": (0.0, 0.0, 0.0)})  # the next trial: same goal
        self.assertEqual(info["goal"][:2], (-0.3, 0.3))
        self.assertLess(math.hypot(*obs["pose"][:2]), 0.2)
        with self.assertRaises(TypeError):
            self.env.reset(options={"start_pose": (0, 0, 0)})
        with self.assertRaises(ValueError):
            self.env.reset(options={"start": (5.0, 0.0, 0.0)})  # outside the arena
        with self.assertRaises(ValueError):
            self.env.reset(options={"goal": (1.5, 0.0)})

    def test_step_returns_five_values(self):
        # env_step_passive_checker: a 5-tuple; obs in the space; reward a number, not NaN or inf;
        # terminated and truncated booleans; info a dict.
        self.env.reset(seed=1)
        result = self.env.step(self.env.action_space.sample())
        self.assertIsInstance(result, tuple)
        self.assertEqual(len(result), 5)
        obs, reward, terminated, truncated, info = result
        self.assertIn(obs, self.env.observation_space)
        self.assertTrue(np.issubdtype(type(reward), np.floating) or np.issubdtype(type(reward), np.integer))
        self.assertTrue(np.isfinite(reward))
        self.assertIsInstance(terminated, bool)
        self.assertIsInstance(truncated, bool)
        self.assertIsInstance(info, dict)
        for k in ("step_duration", "wall_contact", "events", "reward_period", "trial", "t"):
            self.assertIn(k, info)
        self.assertAlmostEqual(info["step_duration"], self.env.config["decision.interval"], places=9)
        self.env.step(1.0)              # a number is an action too
        self.env.step(np.float64(1.0))
        with self.assertRaises(TypeError):
            self.env.step([0.1])

    def test_step_determinism(self):
        # check_step_determinism: after reset(seed), the same action gives the same obs, reward,
        # terminated, info, np_random state, and no truncation after one step.
        env = self.env
        env.action_space.seed(123)
        action = env.action_space.sample()
        env.reset(seed=123)
        r0 = env.step(action)
        rng = copy.deepcopy(env.unwrapped._np_random)
        env.reset(seed=123)
        r1 = env.step(action)
        self.assertEqual(env.unwrapped._np_random.bit_generator.state, rng.bit_generator.state)
        for a, b in zip(r0, r1):
            self.assertTrue(equivalent(a, b), (a, b))
        self.assertIs(r0[3], False)
        self.assertIs(r1[3], False)

    def test_episode_ends_terminated_or_truncated_and_reset_any_time(self):
        # terminated: the goal (a terminal state of the task); truncated: the time-out; after
        # either, reset() starts the next episode; reset() in the middle of one works too.
        env = make(overrides={"trial.timeout": 20})
        try:
            obs, info = env.reset(seed=2)
            goal = np.array(info["goal"][:2])
            ends = []
            for _ in range(2):
                while True:
                    dx, dy = goal - obs["pose"][:2]
                    obs, reward, terminated, truncated, info = env.step(math.atan2(dy, dx) % (2 * math.pi))
                    if terminated or truncated:
                        break
                self.assertNotEqual(terminated, truncated)
                self.assertEqual(reward, 1.0 if terminated else 0.0)
                self.assertEqual(terminated, not info["trial_record"]["timed_out"])
                if terminated:
                    self.assertTrue(info["reward_period"])
                ends.append(terminated)
                with self.assertRaises(ValueError):
                    env.step(0.0)
                obs, info = env.reset()
            self.assertIn(True, ends)
            trial = info["trial"]
            obs, _, _, _, _ = env.step(0.0)
            obs, info = env.reset()  # mid-episode: the trial is abandoned
            self.assertEqual(info["trial"], trial + 1)
            self.assertIsNotNone(info["abandoned_record"])
            self.assertEqual(info["abandoned_record"]["timed_out"], 1)
            self.assertIn("abandoned", [n for _, n in info["events"]])
            self.assertIn(obs, env.observation_space)
            # a time limit as gymnasium.wrappers.TimeLimit applies it: truncate after N steps, reset
            for _ in range(3):
                env.step(env.action_space.sample())
            obs, info = env.reset()
            self.assertIn(obs, env.observation_space)
        finally:
            env.close()

    def test_render_rgb_array(self):
        # _check_render_return("rgb_array"): a uint8 array (height, width, 3); render_mode None: None.
        self.assertIsNone(self.env.render())
        with make(render_mode="rgb_array") as env:
            env.reset(seed=1)
            env.step(0.5)
            frame = env.render()
            self.assertIsInstance(frame, np.ndarray)
            self.assertEqual(frame.dtype, np.uint8)
            self.assertEqual(frame.ndim, 3)
            self.assertEqual(frame.shape, (600, 800, 3))
            self.assertGreater(len(np.unique(frame.reshape(-1, 3), axis=0)), 10)  # a picture, not a blank

    def test_float64_on_request(self):
        with make(dtype=np.float64) as env:
            obs, _ = env.reset()
            self.assertEqual(env.action_space.dtype, np.float64)
            self.assertEqual(obs["rates"].dtype, np.float64)
            self.assertIn(obs, env.observation_space)
            self.assertIn(env.step(env.action_space.sample())[0], env.observation_space)
        with self.assertRaises(ValueError):
            make(dtype=np.int32)

    def test_close_is_final_and_idempotent(self):
        # check_env's close check: close() on a closed env is allowed; MazeEnv: nothing after it.
        env = make()
        env.reset()
        env.close()
        env.close()
        with self.assertRaises(RuntimeError):
            env.reset()
        with self.assertRaises(RuntimeError):
            env.step(0.0)

    def test_copies_are_in_the_same_state(self):
        env = self.env
        env.reset(seed=4)
        for h in (0.5, 1.0, 2.0):
            env.step(h)
        twins = (copy.deepcopy(env), pickle.loads(pickle.dumps(env)))
        try:
            a = env.step(1.5)
            for twin in twins:
                b = twin.step(1.5)
                for x, y in zip(a, b):
                    self.assertTrue(equivalent(x, y))
                self.assertEqual(env.np_random.bit_generator.state, twin.np_random.bit_generator.state)
        finally:
            for twin in twins:
                twin.close()

    def test_weights(self):
        self.assertIsNone(self.env.weights)
        self.env.reset(seed=1)
        w = self.env.weights
        self.assertEqual(w.shape, (72, 100))
        np.testing.assert_allclose(np.linalg.norm(w, axis=0), 1.0, rtol=1e-12)  # the reference preset: unit columns

    @unittest.skipUnless(VARIANT == "fake", "needs the gymnasium package")
    def test_registered_and_made_by_gymnasium(self):
        # The registration: gymnasium.make(id) builds the env, with its spec; render_mode passes.
        import gymnasium
        self.assertIn("revreplay/MazeEnv-v0", gymnasium.registry)
        env = gymnasium.make("revreplay/MazeEnv-v0", render_mode="rgb_array", **FAST)
        try:
            self.assertIsInstance(env.unwrapped, revreplay.MazeEnv)
            self.assertEqual(env.spec.id, "revreplay/MazeEnv-v0")
            self.assertFalse(env.spec.nondeterministic)
            env.reset(seed=1)
            self.assertEqual(env.render().shape[2], 3)
        finally:
            env.close()


if __name__ == "__main__":
    if VARIANT is None:  # both variants, each in its own interpreter
        failed = 0
        for variant in ("none", "fake"):
            print("== MazeEnv conformance, gymnasium: %s" % variant, flush=True)
            r = subprocess.run([sys.executable, os.path.abspath(__file__)],
                               env=dict(os.environ, REVREPLAY_GYM_VARIANT=variant, MPLBACKEND="Agg"))
            failed += r.returncode != 0
        sys.exit(1 if failed else 0)
    unittest.main(argv=[sys.argv[0], "-v"])
