"""The one branch and bound that the per-slot and the static search share
(docs/certified_worst_case.md, section 7).

Every key (a slot of the per-slot search, the single key 0 of the static one) starts from the initial
partition of the region. Each box is bounded once: its *score* (a gain upper bound per slot, a lower
bound on the average rate for the static search) decides whether it is still *open* (may hold a point
better than the incumbent by more than the tolerance) or *settled*. Open boxes wait on a stack (depth
first, which keeps it small); each round pops chunk/8 of them, settles those that the incumbent has
caught up with or that the budget or the depth stops, splits the rest into octants and bounds the
children in chunks. The searches differ only in what they bound and how they prune
(:class:`Search`); the state of a run is a :class:`SearchState`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from irs_lib.evaluation.certify.boxes import initial_boxes, meets_region, split_octants
from irs_lib.model.jammer import JammerRegion

PRUNE_SAFETY = 1e-9              # prune at (1 - PRUNE_SAFETY) * tolerance so rounding never breaks the bracket


class BoxStack:
    """Boxes waiting to be split: columns lo (3), hi (3), key, score, depth."""

    def __init__(self):
        self._cols = None
        self.size = 0

    def push(self, lo, hi, key, score, depth):
        new = [lo, hi, key, score, depth]
        n = len(key)
        if n == 0:
            return
        if self._cols is None:
            self._cols = [np.empty((max(4 * n, 1024),) + c.shape[1:], dtype=c.dtype) for c in new]
        if self.size + n > len(self._cols[0]):
            cap = max(2 * len(self._cols[0]), self.size + n)
            grown = [np.empty((cap,) + c.shape[1:], dtype=c.dtype) for c in self._cols]
            for g, c in zip(grown, self._cols):
                g[: self.size] = c[: self.size]
            self._cols = grown
        for c, v in zip(self._cols, new):
            c[self.size: self.size + n] = v
        self.size += n

    def pop(self, n):
        """The last n boxes pushed (fewer if the stack holds fewer), as [lo, hi, key, score, depth]."""
        n = min(n, self.size)
        out = [c[self.size - n: self.size].copy() for c in self._cols]
        self.size -= n
        return out

    def pop_weighted(self, column: int, cap: int):
        """The last boxes pushed whose values in ``column`` (non-negative integers) sum to at most cap, at
        least one box."""
        weights = self._cols[column][: self.size][::-1]
        n = int(np.searchsorted(np.cumsum(weights), cap, side="right"))
        return self.pop(max(1, n))


def within_budget(used: np.ndarray, key: np.ndarray, live: np.ndarray, budget: int) -> np.ndarray:
    """Mask of the live parents that may still be split: counting 8 children per split, in order,
    per key (slot), the key's boxes stay <= budget. used (K,) boxes so far; key, live (P,)."""
    idx = np.nonzero(live)[0]
    order = np.argsort(key[idx], kind="stable")
    sorted_key = key[idx][order]
    rank = np.empty(len(idx), dtype=np.int64)
    rank[order] = np.arange(len(idx)) - np.searchsorted(sorted_key, sorted_key, side="left")
    ok = np.zeros(len(key), dtype=bool)
    ok[idx] = used[key[idx]] + 8 * (rank + 1) <= budget
    return ok


class Search(Protocol):
    """What one search bounds and how it prunes.

    region: the admissible region; n_keys: independent searches run together (K); chunk_boxes: boxes
    bounded at once; budget: boxes per key; settled_start: the settled value of a key before any box
    is settled (the identity of :meth:`settle`).
    bound(key (B,), lo_m, hi_m (B, 3)) -> scores (B,): bounds each box for its key and offers the
    box's admissible point to the incumbent. is_open(key, score) -> (B,) bool: the box may still
    improve on its key's incumbent by more than the tolerance. settle(settled (K,), key, score): folds
    the scores of settled (or unresolved) boxes into their keys' settled value, in place.
    priority(key, score) -> (B,): how promising an open box is (larger: split sooner); the boxes bounded
    together are pushed in that order, so that within the depth-first order the most promising is split
    first and the incumbents improve early.
    """

    region: JammerRegion
    n_keys: int
    chunk_boxes: int
    budget: int
    settled_start: float

    def bound(self, key: np.ndarray, lo_m: np.ndarray, hi_m: np.ndarray) -> np.ndarray: ...

    def is_open(self, key: np.ndarray, score: np.ndarray) -> np.ndarray: ...

    def settle(self, settled: np.ndarray, key: np.ndarray, score: np.ndarray) -> None: ...

    def priority(self, key: np.ndarray, score: np.ndarray) -> np.ndarray: ...


@dataclass
class SearchState:
    """The state of one run, per key (K,): boxes bounded, rounds in which the key had boxes split, the
    settled value (the worst score over settled or unresolved boxes), and the stack of open boxes."""

    boxes: np.ndarray
    iterations: np.ndarray
    settled: np.ndarray
    stack: BoxStack = field(default_factory=BoxStack)

    @classmethod
    def start(cls, n_keys: int, settled_start: float) -> "SearchState":
        return cls(np.zeros(n_keys, dtype=np.int64), np.zeros(n_keys, dtype=np.int64),
                   np.full(n_keys, settled_start))


def branch_and_bound(search: Search, max_depth: int) -> SearchState:
    """Run the search until no box is open; returns its final state. Every key's settled value then
    bounds its score over the whole region (docs/certified_worst_case.md, section 7)."""
    state = SearchState.start(search.n_keys, search.settled_start)
    chunk = search.chunk_boxes

    def bound_and_push(key, lo, hi, depth):
        for s in range(0, len(key), chunk):
            k, b_lo, b_hi, dp = key[s: s + chunk], lo[s: s + chunk], hi[s: s + chunk], depth[s: s + chunk]
            meet = meets_region(search.region, b_lo, b_hi)
            k, b_lo, b_hi, dp = k[meet], b_lo[meet], b_hi[meet], dp[meet]
            if len(k) == 0:
                continue
            score = search.bound(k, b_lo, b_hi)
            np.add.at(state.boxes, k, 1)
            live = search.is_open(k, score)
            search.settle(state.settled, k[~live], score[~live])
            order = np.argsort(search.priority(k[live], score[live]), kind="stable")   # the most promising on top
            state.stack.push(b_lo[live][order], b_hi[live][order], k[live][order], score[live][order],
                             dp[live][order])

    lo0, hi0 = initial_boxes(search.region)
    keys = np.arange(search.n_keys)
    b0 = len(lo0)
    bound_and_push(np.repeat(keys, b0), np.tile(lo0, (search.n_keys, 1)), np.tile(hi0, (search.n_keys, 1)),
                   np.zeros(search.n_keys * b0, dtype=np.int32))
    while state.stack.size:
        lo, hi, key, score, depth = state.stack.pop(max(1, chunk // 8))
        live = search.is_open(key, score)
        unresolved = live & ~within_budget(state.boxes, key, live & (depth < max_depth), search.budget)
        done = ~live | unresolved
        search.settle(state.settled, key[done], score[done])
        keep = ~done
        if not np.any(keep):
            continue
        state.iterations[np.unique(key[keep])] += 1
        lo_c, hi_c, parent = split_octants(lo[keep], hi[keep])
        bound_and_push(key[keep][parent], lo_c, hi_c, depth[keep][parent] + 1)
    return state


class SharedSearch(Search, Protocol):
    """A :class:`Search` whose keys share their boxes (the per-slot search of a channel model that bounds a box
    once for all its slots): bound_shared(lo_m, hi_m (B, 3), active (B, K) bool) -> scores (B, K), NaN where
    a box is not active for a key; pair_cap: (box, key) pairs bounded at once (and at most chunk_boxes boxes)."""

    pair_cap: int

    def bound_shared(self, lo_m: np.ndarray, hi_m: np.ndarray, active: np.ndarray) -> np.ndarray: ...


def branch_and_bound_shared(search: SharedSearch, max_depth: int) -> SearchState:
    """:func:`branch_and_bound` with the keys' boxes shared: every box of the octree carries the keys for which
    it is still open and is bounded once for all of them, so the box's own work (a channel model's element
    geometry) is done once; each (box, key) pair is pruned, settled, counted against its key's budget and split
    exactly as in :func:`branch_and_bound`. The stack holds a box's scores for every key (NaN: not active)."""
    n_keys = search.n_keys
    keys = np.arange(n_keys)
    state = SearchState.start(n_keys, search.settled_start)
    cap = max(1, int(search.pair_cap))

    def bound_and_push(lo, hi, active, depth):
        counts = np.cumsum(active.sum(axis=1))
        start = 0
        while start < len(lo):
            stop = int(np.searchsorted(counts, counts[start] - active[start].sum() + cap, side="right"))
            stop = min(max(start + 1, stop), start + search.chunk_boxes)
            b_lo, b_hi, act, dp = lo[start:stop], hi[start:stop], active[start:stop], depth[start:stop]
            start = stop
            meet = meets_region(search.region, b_lo, b_hi)
            b_lo, b_hi, act, dp = b_lo[meet], b_hi[meet], act[meet], dp[meet]
            if len(b_lo) == 0:
                continue
            score = search.bound_shared(b_lo, b_hi, act)
            state.boxes += act.sum(axis=0)
            live = act & search.is_open(keys[None, :], score)
            done = act & ~live
            box_i, key_i = np.nonzero(done)
            search.settle(state.settled, key_i, score[box_i, key_i])
            keep = np.flatnonzero(np.any(live, axis=1))
            prio = np.where(live[keep], search.priority(keys[None, :], score[keep]), -np.inf).max(axis=1)
            keep = keep[np.argsort(prio, kind="stable")]                                  # the most promising on top
            state.stack.push(b_lo[keep], b_hi[keep], live[keep].sum(axis=1), np.where(live, score, np.nan)[keep],
                             dp[keep])

    lo0, hi0 = initial_boxes(search.region)
    bound_and_push(lo0, hi0, np.ones((len(lo0), n_keys), dtype=bool), np.zeros(len(lo0), dtype=np.int32))
    while state.stack.size:
        lo, hi, _, score, depth = state.stack.pop_weighted(2, max(1, cap // 8))
        act = ~np.isnan(score)
        live = act & search.is_open(keys[None, :], score)
        box_i, key_i = np.nonzero(live)                                                    # box-major order
        ok = within_budget(state.boxes, key_i, (depth[box_i] < max_depth), search.budget)
        done = act & ~live
        done[box_i[~ok], key_i[~ok]] = True                                                # unresolved: settled as is
        d_box, d_key = np.nonzero(done)
        search.settle(state.settled, d_key, score[d_box, d_key])
        split = np.zeros_like(act)
        split[box_i[ok], key_i[ok]] = True
        parents = np.any(split, axis=1)
        if not np.any(parents):
            continue
        state.iterations[np.any(split, axis=0)] += 1
        lo_c, hi_c, parent = split_octants(lo[parents], hi[parents])
        bound_and_push(lo_c, hi_c, split[parents][parent], depth[parents][parent] + 1)
    return state
