"""The static worst case: one jammer position for the whole flight minimising (1/N) sum_n r_n(x),
certified: the branch and bound with a single key, scoring each box by its lower bound on the
average rate (:mod:`irs_lib.evaluation.certify.static_bound`)."""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from irs_lib.core.errors import ConfigError
from irs_lib.evaluation.certify.certificates import StaticCertificate
from irs_lib.evaluation.certify.driver import PRUNE_SAFETY, branch_and_bound
from irs_lib.evaluation.certify.gain_bound import BoxBounds, gains_at
from irs_lib.evaluation.certify.problem import Problem, prepare, static_seeds
from irs_lib.evaluation.certify.rates import SlotRates
from irs_lib.evaluation.certify.settings import SHARED_CHUNK_PAIRS, CertifySettings
from irs_lib.evaluation.certify.static_bound import bounds_of_pairs, merge_slots, static_box_bounds
from irs_lib.model.system import System


class StaticIncumbent:
    """The lowest average rate found at an admissible position: rate (bit/s/Hz, inf before any) and point_m (3,)."""

    def __init__(self):
        self.rate = np.inf
        self.point_m = np.full(3, np.nan)

    def offer(self, values: np.ndarray, points_m: np.ndarray):
        """Candidates: average rates (B,) at points_m (B, 3); the first smallest wins if it improves."""
        i = int(np.argmin(values)) if len(values) else -1
        if i >= 0 and values[i] < self.rate:
            self.rate, self.point_m = float(values[i]), points_m[i].copy()


class StaticSearch:
    """The static search for the driver: one key (0), score = lower bound on the average rate over the
    box; a box is open while its bound is below the incumbent's rate minus the tolerance; the settled
    value is the smallest settled bound."""

    settled_start = np.inf
    n_keys = 1

    def __init__(self, problem: Problem, incumbent: StaticIncumbent, gain_cap: np.ndarray | None = None):
        self.problem = problem
        self.incumbent = incumbent
        self.gain_cap = gain_cap
        self.region = problem.region
        self.chunk_boxes = boxes_per_chunk(problem)
        self.budget = problem.settings.max_boxes_static
        self._tol = problem.settings.tolerance_bps_hz * (1.0 - PRUNE_SAFETY)
        self.stages = None if gain_cap is None or problem.n_slots < 2 else SlotStages(problem, incumbent, gain_cap)

    def bound(self, key, lo_m, hi_m):
        if self.stages is None:
            lb, _, _, value, pt = static_box_bounds(self.problem.model, self.problem.rates, lo_m, hi_m, self.gain_cap)
            self.incumbent.offer(value, pt)
            return lb
        return self.stages.bound(lo_m, hi_m, self.incumbent.rate - self._tol)

    def is_open(self, key, score):
        return score < self.incumbent.rate - self._tol

    def settle(self, settled, key, score):
        np.minimum.at(settled, key, score)

    def priority(self, key, score):
        """The lowest bound on the average rate is split first."""
        return -score


class SlotStages:
    """The static bound in two stages (docs/certified_worst_case.md, section 6): first the bounds of the slots
    that can lower the average most (``first``), with every other slot at its certified worst rate
    r_n(G_n) (G_n its certified supremum of the gain, gain_cap): a valid lower bound on the average, which
    settles most boxes; only the boxes it does not settle get the other slots' bounds and the full bound.
    The slots are ranked once, by r_n(x*) - r_n(G_n) at the best seed x* (largest first)."""

    def __init__(self, problem: Problem, incumbent: StaticIncumbent, gain_cap: np.ndarray):
        self.problem, self.incumbent, self.cap = problem, incumbent, np.asarray(gain_cap, dtype=float)
        rates, slots = problem.rates, problem.slots
        floor = rates.rate(slots, self.cap)                                           # r_n(G_n), (N,)
        if np.all(np.isfinite(incumbent.point_m)):
            g = gains_at(problem.model, slots, np.repeat(incumbent.point_m[None], len(slots), axis=0), problem.chunk)
            spread = rates.rate(slots, np.where(np.isfinite(g), g, 0.0)) - floor
        else:
            spread = -floor
        order = np.argsort(-spread, kind="stable")
        half = (len(slots) + 1) // 2
        self.first, self.rest = np.sort(order[:half]), np.sort(order[half:])
        self.floor_rest = float(np.sum(floor[self.rest]))
        self.models = [problem.model.for_slots(i) for i in (self.first, self.rest)]
        self.rates = [SlotRates(rates.signal_w[i], rates.jammer_power_w, rates.noise_w)
                      for i in (self.first, self.rest)]

    def _pairs(self, stage: int, lo_m, hi_m, rows=None):
        """The bounds of every (box, slot) pair of the stage's slots, box-major, and what the model formed of the
        boxes alone (a model that ``shares_boxes``: its ``tiled_bounds`` rows, passed back for a later stage on
        some of the same boxes; None for the others)."""
        model = self.models[stage]
        if getattr(model, "shares_boxes", False):
            return model.tiled_bounds(lo_m, hi_m, rows)
        m = len(self.rates[stage].signal_w)
        slot = np.tile(np.arange(m), len(lo_m))
        return model.box_bounds(slot, np.repeat(lo_m, m, axis=0), np.repeat(hi_m, m, axis=0), slots_tiled=True), None

    def bound(self, lo_m, hi_m, settle_at: float) -> np.ndarray:
        """Lower bounds on the average rate over the boxes (B,); a box whose first-stage bound reaches settle_at
        keeps it (it is settled), the others get the full bound (and offer their admissible points)."""
        n, b = self.problem.n_slots, len(lo_m)
        first, shared = self._pairs(0, lo_m, hi_m)
        m = len(self.first)
        ub = np.minimum(first.ub, np.tile(self.cap[self.first], b))
        part = (self.rates[0].rate(np.tile(np.arange(m), b), ub).reshape(b, m).sum(axis=1) + self.floor_rest) / n
        todo = np.flatnonzero(part < settle_at)
        if len(todo) == 0:
            return part
        rest, _ = self._pairs(1, lo_m[todo], hi_m[todo], None if shared is None else shared.take(todo))
        rows = (todo[:, None] * m + np.arange(m)[None]).ravel()
        picked = BoxBounds(*(getattr(first, f.name)[rows] for f in fields(BoxBounds)))
        full = merge_slots(picked, rest, self.first, self.rest)
        lb, _, _, value, pt = bounds_of_pairs(full, self.problem.rates, lo_m[todo], hi_m[todo], self.cap)
        self.incumbent.offer(value, pt)
        out = part.copy()
        out[todo] = np.maximum(lb, part[todo])
        return out


def boxes_per_chunk(problem: Problem) -> int:
    """Boxes bounded at once by the static search: each box is N (slot, box) pairs; a model that computes each
    box's element rows once (``shares_boxes``) holds SHARED_CHUNK_PAIRS pairs and at most ``chunk`` boxes."""
    if getattr(problem.model, "shares_boxes", False):
        return max(1, min(problem.chunk, SHARED_CHUNK_PAIRS // problem.n_slots))
    return max(1, problem.chunk // problem.n_slots)


def average_rates(problem: Problem, g_pairs: np.ndarray) -> np.ndarray:
    """(1/N) sum_n r_n for box-major pairs of gains (B * N,) -> (B,)."""
    n = problem.n_slots
    return np.mean(problem.rates.rate(np.tile(problem.slots, len(g_pairs) // n), g_pairs).reshape(-1, n), axis=1)


def certify_static(system: System, uav_m, theta, p_w, g0, settings: CertifySettings | None = None, *,
                   seed_points_m=None) -> StaticCertificate:
    """One jammer position for the whole flight minimising (1/N) sum_n r_n(x), certified.

    Arguments as :func:`irs_lib.evaluation.certify.per_slot.certify_per_slot` (seed_points_m: (K, 3)
    positions); a box's lower bound on the average rate is the larger of (1/N) sum_n r_n(UB_n(box))
    and the Taylor bound; the search stops when the found average rate minus the lower bound is
    <= settings.tolerance_bps_hz, or reports converged False when settings.max_boxes_static or
    settings.max_depth runs out first.
    """
    return static_certificate(prepare(system, uav_m, theta, p_w, g0, settings), seed_points_m)


def static_certificate(problem: Problem, seed_points_m=None, gain_cap: np.ndarray | None = None) -> StaticCertificate:
    """:func:`certify_static` on a prepared problem. gain_cap (N,): certified upper bounds on each slot's jamming
    gain over the whole region (a per-slot certificate's ``gain_upper_bound``), which cap every box's UB_n in
    the envelope bound on the average rate (docs/certified_worst_case.md, section 6)."""
    model, slots, n, chunk = problem.model, problem.slots, problem.n_slots, problem.chunk
    region, tol = problem.region, float(problem.settings.tolerance_bps_hz)

    if region.radius_m == 0.0:
        centre = region.center_m[None, :]
        if not region.admissible(centre)[0]:
            raise ConfigError("jammer_irs_min_distance_m: the admissible region is empty "
                              "(D_m = 0 and the centre is excluded)")
        value = average_rates(problem, gains_at(model, slots, np.repeat(centre, n, axis=0), chunk))
        return StaticCertificate(centre[0].copy(), float(value[0]), float(value[0]), 1, 0, True, tol)

    best = StaticIncumbent()
    seeds = static_seeds(problem, seed_points_m)
    step = boxes_per_chunk(problem)
    for s in range(0, len(seeds), step):
        pts = seeds[s: s + step]
        g = gains_at(model, np.tile(slots, len(pts)), np.repeat(pts, n, axis=0), chunk)
        best.offer(average_rates(problem, g), pts)

    state = branch_and_bound(StaticSearch(problem, best, gain_cap), problem.settings.max_depth)
    if not np.isfinite(best.rate):
        raise ConfigError("jammer_irs_min_distance_m: no admissible jammer position found "
                          "(the region is empty or too thin)")
    lower = min(float(state.settled[0]), best.rate)
    return StaticCertificate(best.point_m, best.rate, lower, int(state.boxes[0]), int(state.iterations[0]),
                             best.rate - lower <= problem.settings.tolerance_bps_hz, tol)
