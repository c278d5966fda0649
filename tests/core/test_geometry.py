import numpy as np

from irs_lib.core.geometry import (
    distance_m,
    hemisphere_closest_distance_m,
    hemisphere_farthest_distance_m,
    step_lengths_m,
)


def _hemisphere_points(rng, c, r, n):
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d[:, 2] = np.abs(d[:, 2])
    return c + r * rng.uniform(0, 1, n)[:, None] ** (1 / 3) * d


def test_distance_is_symmetric_and_broadcasts(rng):
    a, b = rng.normal(size=(5, 3)) * 50, rng.normal(size=(7, 1, 3)) * 50
    assert np.allclose(distance_m(a, b), distance_m(b, a))
    assert distance_m(a, b).shape == (7, 5)
    assert np.allclose(step_lengths_m(np.array([[0, 0, 0], [3, 4, 0], [3, 4, 12.0]])), [5, 12])


def test_closest_and_farthest_bracket_every_point_of_the_hemisphere(rng):
    c, r = np.array([250.0, 50.0, 0.0]), 20.0
    pts = _hemisphere_points(rng, c, r, 20000)
    # include the boundary: rim and cap
    queries = np.concatenate([rng.uniform([150, -50, -40], [350, 150, 120], size=(40, 3)),
                              [[250, 50, 100], [250, 50, -30]]])
    d = distance_m(pts[None, :, :], queries[:, None, :])
    lo = hemisphere_closest_distance_m(queries, c, r)
    hi = hemisphere_farthest_distance_m(queries, c, r)
    assert np.all(d.min(axis=1) >= lo - 1e-9)
    assert np.all(d.max(axis=1) <= hi + 1e-9)
    # tight: the sample extremes approach the analytic ones (20k points, radius 20 m)
    assert np.all(d.min(axis=1) - lo < 1.0)
    assert np.all(hi - d.max(axis=1) < 1.0)


def test_closest_distance_above_the_ball_is_distance_minus_radius():
    c = np.array([250.0, 50.0, 0.0])
    q = np.array([[200.0, 100.0, 100.0]])
    assert np.isclose(hemisphere_closest_distance_m(q, c, 20.0)[0], np.linalg.norm(q - c) - 20.0)
    assert hemisphere_closest_distance_m(c + [1.0, 0, 1.0], c, 20.0) == 0.0
