"""The per-slot worst case min_x r_n(x) over the admissible region, for every slot, certified: the
branch and bound with one key per slot, scoring each box by its gain upper bound UB_n(box)."""

from __future__ import annotations

import numpy as np

from irs_lib.core.errors import ConfigError
from irs_lib.evaluation.certify.certificates import PerSlotCertificate
from irs_lib.evaluation.certify.driver import PRUNE_SAFETY, branch_and_bound, branch_and_bound_shared
from irs_lib.evaluation.certify.gain_bound import gains_at
from irs_lib.evaluation.certify.problem import Problem, prepare, slot_seeds
from irs_lib.evaluation.certify.rates import SlotRates
from irs_lib.evaluation.certify.settings import SHARED_CHUNK_PAIRS, CertifySettings
from irs_lib.model.jammer import JammerRegion
from irs_lib.model.system import System


class SlotIncumbents:
    """Best admissible (gain, position) per slot and the pruning threshold derived from it:
    gain (N,), point_m (N, 3) metres, threshold (N,) the gain above which a box may still lower the
    slot's rate by more than the tolerance (-inf before the slot has an incumbent)."""

    def __init__(self, n: int, rates: SlotRates, tolerance_bps_hz: float):
        self.gain = np.full(n, -np.inf)
        self.point_m = np.full((n, 3), np.nan)
        self._rates = rates
        self._tol = tolerance_bps_hz * (1.0 - PRUNE_SAFETY)
        self._all = np.arange(n)
        self.threshold = np.full(n, -np.inf)

    def offer(self, slot: np.ndarray, gain: np.ndarray, point_m: np.ndarray):
        """Candidates (slot (P,), gain (P,), point_m (P, 3)); non-finite gains are ignored."""
        valid = np.isfinite(gain)
        slot, gain, point_m = slot[valid], gain[valid], point_m[valid]
        if len(slot) == 0:
            return
        before = self.gain.copy()
        np.maximum.at(self.gain, slot, gain)
        hits = np.nonzero((gain >= self.gain[slot]) & (gain > before[slot]))[0]
        if len(hits):
            _, first = np.unique(slot[hits], return_index=True)
            self.point_m[slot[hits[first]]] = point_m[hits[first]]
        have = np.isfinite(self.gain)
        rate = self._rates.rate(self._all, np.where(have, self.gain, 0.0))
        thr = self._rates.gain_at_rate(self._all, rate - self._tol)
        self.threshold = np.where(have, thr, -np.inf)


class PerSlotSearch:
    """The per-slot search for the driver: key = slot, score = UB_slot(box) (linear gain); a box is
    open while its bound exceeds the slot's threshold; the settled value is the largest settled bound."""

    settled_start = -np.inf

    def __init__(self, problem: Problem, incumbents: SlotIncumbents):
        self.problem = problem
        self.incumbents = incumbents
        self.region = problem.region
        self.n_keys = problem.n_slots
        self.chunk_boxes = problem.chunk
        self.budget = problem.settings.max_boxes_per_slot

    def bound(self, key, lo_m, hi_m):
        bb = self.problem.model.box_bounds(key, lo_m, hi_m)
        self.incumbents.offer(key, bb.g_point, bb.point_m)
        return bb.ub

    @property
    def pair_cap(self) -> int:
        """(box, slot) pairs bounded at once by the shared search: the pairs' own arrays are a few hundred
        bytes each, the boxes' element rows are bounded by the model's chunk."""
        return SHARED_CHUNK_PAIRS

    def bound_shared(self, lo_m, hi_m, active):
        """Scores (B, N) of the boxes for their active slots (NaN elsewhere), each box's geometry once."""
        bb, box, slot = self.problem.model.box_bounds_shared(lo_m, hi_m, active)
        self.incumbents.offer(slot, bb.g_point, bb.point_m)
        score = np.full(active.shape, np.nan)
        score[box, slot] = bb.ub
        return score

    def is_open(self, key, score):
        return score > self.incumbents.threshold[key]

    def settle(self, settled, key, score):
        np.maximum.at(settled, key, score)

    def priority(self, key, score):
        """The bound relative to the slot's threshold: the box that may exceed it most is split first."""
        thr = self.incumbents.threshold[key]
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(thr > 0.0, score / thr, score)


def certify_per_slot(system: System, uav_m, theta, p_w, g0, settings: CertifySettings | None = None, *,
                     seed_points_m=None, background_w=None) -> PerSlotCertificate:
    """Per-slot worst jammer position min_x r_n(x) over the admissible region, for every slot, certified.

    system: the resolved system (:class:`irs_lib.model.system.System`).
    uav_m (N, 3) metres: q[1..N]; theta (N, L) rad; p_w (N,) W; g0 (N,) linear signal gain.
    settings: tolerance (each slot stops when worst_rate - rate_lower_bound <= tolerance_bps_hz),
    max_boxes_per_slot and max_depth (a slot that exhausts them keeps its bracket and is reported with
    slot_converged False, never a silent claim), chunk size and default seeds (default CertifySettings()).
    seed_points_m: optional starting positions, (K, 3) for all slots or (N, K, 3) per slot (e.g. the
    evaluator's candidates); inadmissible ones are ignored. Defaults to deterministic samples of the
    volume and every boundary surface; each slot's closest admissible point to the UAV is always added.
    background_w: optional (N,) W of interference added to the noise in the rates the search stops on (the
    other jammers', when this is one jammer of several); the gains returned do not depend on it.
    """
    return per_slot_certificate(prepare(system, uav_m, theta, p_w, g0, settings, background_w), seed_points_m)


def per_slot_certificate(problem: Problem, seed_points_m=None) -> PerSlotCertificate:
    """:func:`certify_per_slot` on a prepared problem."""
    model, rates, chunk, slots, n = problem.model, problem.rates, problem.chunk, problem.slots, problem.n_slots
    settings = problem.settings
    region: JammerRegion = problem.region
    inc = SlotIncumbents(n, rates, settings.tolerance_bps_hz)

    if region.radius_m == 0.0:          # one admissible point: the exact gain there
        centre = np.broadcast_to(region.center_m, (n, 3))
        if not np.all(region.admissible(centre)):
            raise ConfigError("jammer_irs_min_distance_m: the admissible region is empty "
                              "(D_m = 0 and the centre is excluded)")
        g = gains_at(model, slots, centre.copy(), chunk)
        inc.offer(slots, g, centre.copy())
        boxes, iterations, settled_ub = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64), g.copy()
    else:
        seeds = slot_seeds(problem, seed_points_m)
        k = seeds.shape[1]
        seed_slot = np.repeat(slots, k)
        seed_pts = seeds.reshape(-1, 3)
        inc.offer(seed_slot, gains_at(model, seed_slot, seed_pts, chunk), seed_pts)
        search = PerSlotSearch(problem, inc)
        if callable(getattr(model, "box_bounds_shared", None)):     # each box bounded once for its open slots
            state = branch_and_bound_shared(search, settings.max_depth)
        else:
            state = branch_and_bound(search, settings.max_depth)
        boxes, iterations, settled_ub = state.boxes, state.iterations, state.settled

    if not np.all(np.isfinite(inc.gain)):
        raise ConfigError("jammer_irs_min_distance_m: no admissible jammer position found "
                          "(the region is empty or too thin)")
    gain_ub = np.maximum(settled_ub, inc.gain)
    worst_rate = rates.rate(slots, inc.gain)
    rate_lb = rates.rate(slots, gain_ub)
    return PerSlotCertificate(
        worst_gain=inc.gain, worst_jammer_m=inc.point_m, gain_upper_bound=gain_ub,
        worst_rate_bps_hz=worst_rate, rate_lower_bound_bps_hz=rate_lb,
        boxes_explored=boxes, iterations=iterations,
        slot_converged=worst_rate - rate_lb <= settings.tolerance_bps_hz,
        tolerance_bps_hz=float(settings.tolerance_bps_hz),
    )
