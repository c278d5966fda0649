import numpy as np
import pytest

from irs_lib.design.baseline import baseline_solution
from irs_lib.evaluation.check import constraint_violations
from irs_lib.model.solution import Solution
from tests.conftest import system_for


@pytest.fixture
def base():
    _, s = system_for("smoke.yaml")
    return s, baseline_solution(s)


def test_baseline_is_feasible(base):
    s, sol = base
    assert constraint_violations(sol, s) == []


def _broken(sol, **kw):
    q, p, th = sol.q_m.copy(), sol.p_w.copy(), sol.theta.copy()
    return Solution(kw.get("q", q), kw.get("p", p), kw.get("theta", th)), (q, p, th)


@pytest.mark.parametrize(
    "mutate, word",
    [
        (lambda q, p, th: q.__setitem__((0, 0), 5.0), "endpoint"),
        (lambda q, p, th: q.__setitem__((-1, 1), 150.0), "endpoint"),
        (lambda q, p, th: q.__setitem__((5, 0), q[5, 0] + 40.0), "speed"),
        (lambda q, p, th: q.__setitem__((3, 2), 90.0), "height"),
        (lambda q, p, th: p.__setitem__(2, -0.1), "p[n] < 0"),
        (lambda q, p, th: p.__setitem__(2, 1.6), "p_max"),
        (lambda q, p, th: p.__setitem__(slice(None), 1.2), "mean p"),
        (lambda q, p, th: th.__setitem__((1, 0), np.nan), "phases"),
    ],
)
def test_each_violation_is_caught_and_named(base, mutate, word):
    s, sol = base
    q, p, th = sol.q_m.copy(), sol.p_w.copy(), sol.theta.copy()
    mutate(q, p, th)
    v = constraint_violations(Solution(q, p, th), s)
    assert any(word in line for line in v), v
