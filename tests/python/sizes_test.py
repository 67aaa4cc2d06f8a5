"""The Python module at network sizes other than the published 10 x 10 grid and 72 action cells
(place.grid_n, action.count; docs/python.md): trace arrays, run outputs, MazeEnv's spaces and
observations, the weights argument's shape, and the frames render at any grid.

    PYTHONPATH=build/python MPLBACKEND=Agg /usr/bin/python3 tests/python/sizes_test.py
"""
import unittest

import numpy as np

import revreplay

FAST = dict(body="kinematic", integrator="euler")


def path():
    """3 s straight from (-0.5, -0.3) at 60 degrees, then 2 s at rest with reward +1."""
    t = np.round(np.arange(500) * 0.01, 2)
    th = np.full(500, np.pi / 3)
    s = np.minimum(t, 3.0) * 0.2
    x, y = -0.5 + s * np.cos(th), -0.3 + s * np.sin(th)
    r = (t >= 3.0).astype(float)
    return np.column_stack([t, x, y, th, r])


class Sizes(unittest.TestCase):
    def test_trace_arrays_follow_the_size(self):
        for n, a in ((5, 20), (20, 36), (10, 144)):
            for integrator in ("euler", "cvode"):
                with self.subTest(n=n, a=a, integrator=integrator):
                    tr = revreplay.trace(path(), integrator=integrator,
                                         overrides={"place.grid_n": n, "action.count": a}, snapshot_at=[1.0])
                    T = len(tr["t"])
                    for k in ("rates", "currents", "psi", "stp_d", "stp_f", "place_input"):
                        self.assertEqual(tr[k].shape, (T, n * n), k)
                    for k in ("action_mean", "action"):
                        self.assertEqual(tr[k].shape, (T, a), k)
                    for k in ("weights_final", "elig_final"):
                        self.assertEqual(tr[k].shape, (a, n * n), k)
                    self.assertEqual(tr["snapshots"][0][1].shape, (a, n * n))
                    self.assertEqual(tr["cells"].shape, (n * n, 2))
                    self.assertTrue(np.all(np.isfinite(tr["weights_final"])))
                    self.assertGreater(tr["rates"].max(), 10.0)
                    # The geometry rule at radius 1: spacing 0.2 * 10 / n.
                    xs = np.unique(np.round(tr["cells"][:, 0], 9))
                    self.assertAlmostEqual(float(np.diff(xs).min()), 2.0 / n, places=12)
                    self.assertTrue(np.array_equal(revreplay.cell_grid(n).ravel(), np.arange(n * n)))

    def test_weights_argument_must_have_the_networks_shape(self):
        ov = {"place.grid_n": 4, "action.count": 20}
        w = np.full((20, 16), 0.25)
        tr = revreplay.trace(path(), weights=w, integrator="euler", overrides=ov)
        self.assertEqual(tr["weights_final"].shape, (20, 16))
        with self.assertRaises(ValueError) as cm:
            revreplay.trace(path(), weights=np.full((72, 100), 0.1), integrator="euler", overrides=ov)
        self.assertIn("(20, 16)", str(cm.exception))
        self.assertIn("(72, 100)", str(cm.exception))
        for bad in ({"place.grid_n": 1}, {"place.grid_n": 0}, {"action.count": 0}, {"place.grid_n": 200}):
            with self.assertRaises(ValueError) as cm:
                revreplay.trace(path(), integrator="euler", overrides=bad)
            self.assertIn(next(iter(bad)), str(cm.exception))

    def test_run_outputs_follow_the_size(self):
        df = revreplay.run(trials=2, experiments=1, record_activity=True, record_weights=True,
                           overrides={"place.grid_n": 6, "action.count": 36, "arena.radius": 0.6,
                                      "start.x_half": 0.3, "start.y_min": -0.3, "start.first_x": -0.3,
                                      "goal.y": 0.3, "goal.half_width": 0.1}, **FAST)
        self.assertEqual(len(df), 2)
        act = df.attrs["activity"][0]
        self.assertEqual(act["rates"].shape[1], 36)
        self.assertEqual(act["cells"].shape, (36, 2))
        self.assertEqual(df.attrs["weights"][0].shape, (3, 36, 36))
        # radius 0.6 with 6 x 6: s = 0.6 * 10 / 6 = 1, the default spacing.
        xs = np.unique(np.round(act["cells"][:, 0], 9))
        self.assertAlmostEqual(float(np.diff(xs).min()), 0.2, places=12)

    def test_maze_env_spaces_follow_the_size(self):
        env = revreplay.MazeEnv(seed=3, overrides={"place.grid_n": 15, "arena.radius": 1.5, "action.count": 20},
                                render_mode="rgb_array", **FAST)
        self.assertEqual(env.observation_space["rates"].shape, (225,))
        self.assertEqual(env.cells.shape, (225, 2))
        obs, info = env.reset()
        self.assertEqual(obs["rates"].shape, (225,))
        self.assertTrue(env.observation_space.contains(obs))
        for _ in range(4):
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            self.assertEqual(obs["rates"].shape, (225,))
            if terminated or truncated:
                break
        self.assertEqual(env.weights.shape, (20, 225))
        frame = env.render()
        self.assertEqual(frame.shape, (600, 800, 3))
        env.close()


if __name__ == "__main__":
    unittest.main()
