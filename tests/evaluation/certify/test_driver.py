"""The branch-and-bound driver (irs_lib.evaluation.certify.driver): the box stack, the budget rule, and a
search on a known function."""

from __future__ import annotations

import numpy as np

from irs_lib.evaluation.certify.driver import BoxStack, branch_and_bound, branch_and_bound_shared, within_budget
from irs_lib.model.jammer import JammerRegion


def test_stack_pops_the_last_pushed_first_and_grows():
    stack = BoxStack()
    for i in range(3):
        n = 700
        stack.push(np.full((n, 3), i), np.full((n, 3), i + 1.0), np.full(n, i), np.arange(n, dtype=float),
                   np.full(n, i, dtype=np.int32))
    assert stack.size == 2100
    lo, hi, key, score, depth = stack.pop(800)
    assert stack.size == 1300 and len(key) == 800
    assert np.all(key[100:] == 2) and np.all(key[:100] == 1) and score[-1] == 699.0
    assert len(stack.pop(5000)[0]) == 1300 and stack.size == 0


def test_weighted_pop_takes_the_last_boxes_up_to_the_cap():
    stack = BoxStack()
    stack.push(np.zeros((5, 3)), np.ones((5, 3)), np.array([3, 1, 4, 1, 5]), np.zeros(5), np.zeros(5, dtype=np.int32))
    assert stack.pop_weighted(2, 6)[2].tolist() == [1, 5]            # 5 + 1 <= 6 < 5 + 1 + 4
    assert stack.pop_weighted(2, 1)[2].tolist() == [4]               # at least one box
    assert stack.size == 2


def test_budget_counts_eight_children_per_split_per_key():
    used = np.array([0, 80, 95])
    key = np.array([0, 0, 1, 1, 2, 0])
    live = np.array([True, True, True, True, True, False])
    ok = within_budget(used, key, live, budget=96)
    # key 0: 8, 16 <= 96; key 1: 88 <= 96, 96 <= 96; key 2: 103 > 96; the dead box is never split
    assert ok.tolist() == [True, True, True, True, False, False]


class _Distance:
    """Maximise -|x - target| over the region: score = an upper bound (-dist(target, box))."""

    settled_start = -np.inf
    n_keys = 1
    chunk_boxes = 64
    budget = 10**6

    def __init__(self, region, target, tol):
        self.region, self.target, self.tol = region, target, tol
        self.best = -np.inf

    def bound(self, key, lo, hi):
        x0 = 0.5 * (lo + hi)
        self.best = max(self.best, float(np.max(-np.linalg.norm(x0 - self.target, axis=1))))
        gap = np.maximum(np.maximum(lo - self.target, self.target - hi), 0.0)
        return -np.linalg.norm(gap, axis=1)

    def is_open(self, key, score):
        return score > self.best + self.tol

    def settle(self, settled, key, score):
        np.maximum.at(settled, key, score)

    def priority(self, key, score):
        return score


def test_driver_closes_the_bracket_on_a_known_function():
    region = JammerRegion(np.array([0.0, 0.0, 0.0]), 4.0, None, 0.0)
    search = _Distance(region, np.array([1.0, -0.5, 2.0]), 1e-3)
    state = branch_and_bound(search, max_depth=30)
    upper = max(float(state.settled[0]), search.best)
    assert search.best <= 0.0 <= upper and upper - search.best <= 1e-3
    assert state.stack.size == 0 and state.boxes[0] > 128 and state.iterations[0] > 0


class _SharedDistances:
    """K keys sharing their boxes: key k maximises -|x - target_k| (scores NaN where a box is not active)."""

    settled_start = -np.inf
    chunk_boxes = 64
    pair_cap = 200
    budget = 10**6

    def __init__(self, region, targets, tol):
        self.region, self.targets, self.tol = region, targets, tol
        self.n_keys = len(targets)
        self.best = np.full(len(targets), -np.inf)
        self.calls = []

    def bound_shared(self, lo, hi, active):
        self.calls.append(int(active.sum()))
        x0 = 0.5 * (lo + hi)
        value = -np.linalg.norm(x0[:, None, :] - self.targets[None], axis=2)
        self.best = np.maximum(self.best, np.where(active, value, -np.inf).max(axis=0))
        gap = np.maximum(np.maximum(lo[:, None, :] - self.targets[None], self.targets[None] - hi[:, None, :]), 0.0)
        return np.where(active, -np.linalg.norm(gap, axis=2), np.nan)

    def is_open(self, key, score):
        return score > self.best[key] + self.tol

    def settle(self, settled, key, score):
        np.maximum.at(settled, key, score)

    def priority(self, key, score):
        return score


def test_shared_driver_closes_every_keys_bracket():
    """Three keys on one octree: each key's bracket closes, every call holds at most pair_cap (box, key) pairs
    (a single box may exceed it), and each key's boxes are counted."""
    region = JammerRegion(np.array([0.0, 0.0, 0.0]), 4.0, None, 0.0)
    targets = np.array([[1.0, -0.5, 2.0], [1.1, -0.5, 2.0], [-3.0, 1.0, 0.5]])
    search = _SharedDistances(region, targets, 1e-3)
    state = branch_and_bound_shared(search, max_depth=30)
    upper = np.maximum(state.settled, search.best)
    assert np.all(search.best <= 0.0) and np.all(upper >= 0.0) and np.all(upper - search.best <= 1e-3)
    assert state.stack.size == 0 and np.all(state.boxes > 128) and np.all(state.iterations > 0)
    assert max(search.calls) <= search.pair_cap + search.n_keys
    assert sum(search.calls) == int(state.boxes.sum())
