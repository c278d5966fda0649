"""The static worst case: one jammer position for the whole flight minimising (1/N) sum_n r_n(x),
certified: the branch and bound with a single key, scoring each box by its lower bound on the
average rate (:mod:`irs_lib.evaluation.certify.static_bound`)."""

from __future__ import annotations

import numpy as np

from irs_lib.core.errors import ConfigError
from irs_lib.evaluation.certify.certificates import StaticCertificate
from irs_lib.evaluation.certify.driver import PRUNE_SAFETY, branch_and_bound
from irs_lib.evaluation.certify.gain_bound import gains_at
from irs_lib.evaluation.certify.problem import Problem, prepare, static_seeds
from irs_lib.evaluation.certify.settings import SHARED_CHUNK_PAIRS, CertifySettings
from irs_lib.evaluation.certify.static_bound import static_box_bounds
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

    def bound(self, key, lo_m, hi_m):
        lb, _, _, value, pt = static_box_bounds(self.problem.model, self.problem.rates, lo_m, hi_m, self.gain_cap)
        self.incumbent.offer(value, pt)
        return lb

    def is_open(self, key, score):
        return score < self.incumbent.rate - self._tol

    def settle(self, settled, key, score):
        np.minimum.at(settled, key, score)

    def priority(self, key, score):
        """The lowest bound on the average rate is split first."""
        return -score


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
