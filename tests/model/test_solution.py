"""Solution: exact comparison of two designs."""

import numpy as np

from irs_lib.model.solution import Solution


def test_same_as_compares_every_array_exactly():
    q, p, theta = np.zeros((3, 3)), np.ones(2), np.zeros((2, 4))
    sol = Solution(q, p, theta)
    assert sol.same_as(Solution(q.copy(), p.copy(), theta.copy()))
    nudged = theta.copy()
    nudged[1, 3] = np.nextafter(0.0, 1.0)
    assert not sol.same_as(Solution(q, p, nudged))
    assert not sol.same_as(Solution(q, p, np.zeros((2, 5))))
