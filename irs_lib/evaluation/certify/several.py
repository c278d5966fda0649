"""Certified worst cases with several jammers (docs/certified_worst_case.md, section 11).

The interference of slot n is I_n = sum_k p_k g_k,n(x_k), jammer k anywhere in its own admissible region R_k.

Per slot the worst case separates: max over the product of the regions of I_n is sum_k p_k max_{x_k in R_k} g_k,n,
so each jammer's per-slot branch and bound (:func:`~irs_lib.evaluation.certify.per_slot.certify_per_slot` on the
system's single-jammer view) brackets its own term, [G_k,n found, G_k,n upper bound], and the slot's rate
bracket is [r_n(sum_k p_k G_k,n upper), r_n(sum_k p_k G_k,n found)]. Each jammer's search runs to the
tolerance tol / K, its rates computed with the other jammers' gains at their centres added to the noise (a lower
bound on their found worst gains): the slot's bracket then stays within tol (the telescoping argument of the
docs). The reported convergence is the summed bracket's own, <= tol, computed at the end.

The static worst case (one position per jammer for the whole flight) does not separate. It is certified by a
best-first branch and bound over product boxes B_1 x ... x B_K: the lower bound of a product box is
(1/N) sum_n r_n(sum_k p_k min(UB_k,n(B_k), G_k,n upper)), each factor's bound computed once per factor box and
shared by every product box that holds it; a product box whose bound is within the tolerance of the incumbent
(the lowest average rate at a product of admissible points) is settled, the others split one factor (the one
with the widest gap between its bound and its point's gain) into octants. Where the box budget ends the valid
bracket [min of the open and settled bounds, incumbent] is returned with converged False.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, replace

import numpy as np

from irs_lib.evaluation.certify.boxes import meets_region, split_octants
from irs_lib.evaluation.certify.certificates import PerSlotCertificate, StaticCertificate
from irs_lib.evaluation.certify.driver import PRUNE_SAFETY
from irs_lib.evaluation.certify.gain_bound import gains_at
from irs_lib.evaluation.certify.per_slot import certify_per_slot
from irs_lib.evaluation.certify.problem import Problem, prepare
from irs_lib.evaluation.certify.rates import SlotRates
from irs_lib.evaluation.certify.settings import CertifySettings
from irs_lib.model.gains import channel_gain
from irs_lib.model.system import System

SPLIT_BATCH = 64                 # product boxes popped and split per round of the static search


@dataclass(frozen=True)
class SeveralCertificate:
    """Both certificates with K jammers. per_slot: gains are effective gains at jammer 0's power,
    sum_k (p_k / p_0) g_k (so its rates use p_0 like the one-jammer certificate), worst_jammer_m jammer 0's;
    per_jammer: each jammer's own per-slot certificate (its gains; rates at its search's tolerance tol / K);
    slot_worst_jammers_m (K, N, 3); static: jammer_m jammer 0's position; static_jammers_m (K, 3)."""

    per_slot: PerSlotCertificate
    per_jammer: list
    slot_worst_jammers_m: np.ndarray
    static: StaticCertificate
    static_jammers_m: np.ndarray


class _Factor:
    """The boxes of one jammer's region seen by the static search: bounds (N,) per box, computed once."""

    def __init__(self, problem: Problem, cap: np.ndarray, radius_m: float, max_depth: int):
        self.problem, self.cap, self.max_depth = problem, cap, max_depth
        self.splittable = radius_m > 0.0
        self.lo, self.hi, self.ub, self.g_point, self.point, self.depth = [], [], [], [], [], []
        self.children: dict[int, np.ndarray] = {}
        n = problem.n_slots
        self.slots = np.arange(n)
        region = problem.region
        if not self.splittable:                      # a known jammer: its one point, exactly
            c = region.center_m
            g = gains_at(problem.model, self.slots, np.repeat(c[None, :], n, axis=0), problem.chunk)
            self._append(c[None, :], c[None, :], g[None, :], g[None, :], c[None, :], np.zeros(1, dtype=int))
        else:
            lo = region.center_m - np.array([region.radius_m, region.radius_m, 0.0])
            self.add(lo[None, :], (region.center_m + region.radius_m)[None, :], np.zeros(1, dtype=int))

    def _append(self, lo, hi, ub, gp, pt, depth) -> np.ndarray:
        start = len(self.lo)
        for arr, new in ((self.lo, lo), (self.hi, hi), (self.ub, ub), (self.g_point, gp), (self.point, pt),
                         (self.depth, depth)):
            arr.extend(list(new))
        return np.arange(start, start + len(lo))

    def add(self, lo: np.ndarray, hi: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """Bound the boxes [lo, hi] (B, 3) for every slot; returns the ids of those that meet the region."""
        meet = meets_region(self.problem.region, lo, hi)
        lo, hi, depth = lo[meet], hi[meet], depth[meet]
        n = self.problem.n_slots
        per = max(1, self.problem.chunk // n)
        ubs, gps, pts = [], [], []
        for s in range(0, len(lo), per):
            b_lo, b_hi = lo[s:s + per], hi[s:s + per]
            b = len(b_lo)
            bb = self.problem.model.box_bounds(np.tile(self.slots, b), np.repeat(b_lo, n, axis=0),
                                               np.repeat(b_hi, n, axis=0), slots_tiled=True)
            ubs.append(np.minimum(bb.ub.reshape(b, n), self.cap[None, :]))
            gps.append(bb.g_point.reshape(b, n))
            pts.append(bb.point_m[::n])
        if not len(lo):
            return np.zeros(0, dtype=int)
        return self._append(lo, hi, np.concatenate(ubs), np.concatenate(gps), np.concatenate(pts), depth)

    def split(self, box: int) -> np.ndarray:
        """The children of a box (cached: many product boxes share it)."""
        if box not in self.children:
            lo_c, hi_c, _ = split_octants(np.asarray(self.lo[box])[None, :], np.asarray(self.hi[box])[None, :])
            self.children[box] = self.add(lo_c, hi_c, np.full(8, self.depth[box] + 1))
        return self.children[box]

    def can_split(self, box: int) -> bool:
        return self.splittable and self.depth[box] < self.max_depth


def _mean_rates(rates: SlotRates, effective: np.ndarray) -> np.ndarray:
    """(1/N) sum_n r_n of effective gains (M, N) -> (M,)."""
    m, n = effective.shape
    return rates.rate(np.tile(np.arange(n), m), effective.ravel()).reshape(m, n).mean(axis=1)


def static_product(problems: list, rel: np.ndarray, rates: SlotRates, caps: list, seeds_m: np.ndarray,
                   settings: CertifySettings) -> tuple[StaticCertificate, np.ndarray]:
    """The static worst case over the product of the K regions, certified (module docstring).

    problems: the K single-jammer problems; rel (K,) p_k / p_0; rates: the slot rates of effective gains at p_0;
    caps: (N,) certified per-slot sups of each jammer's gain; seeds_m (S, K, 3) admissible products tried first.
    Returns (the certificate, jammer_m jammer 0's position), the K positions (K, 3)."""
    k_jam, n = len(problems), problems[0].n_slots
    slots = np.arange(n)
    factors = [_Factor(pr, cap, pr.region.radius_m, settings.max_depth) for pr, cap in zip(problems, caps)]
    tol = settings.tolerance_bps_hz * (1.0 - PRUNE_SAFETY)

    # the incumbent: the best seed product
    g_seed = np.stack([gains_at(pr.model, np.tile(slots, len(seeds_m)), np.repeat(seeds_m[:, k], n, axis=0),
                                pr.chunk).reshape(len(seeds_m), n) for k, pr in enumerate(problems)])   # (K, S, N)
    values = _mean_rates(rates, np.einsum("k,ksn->sn", rel, g_seed))
    values = np.where(np.all(np.isfinite(g_seed), axis=(0, 2)), values, np.inf)
    best = int(np.argmin(values))
    incumbent, inc_point = float(values[best]), seeds_m[best].copy()

    def bounds(ids: np.ndarray):
        """(lower bound, value at the product point) of product boxes ids (M, K)."""
        ub = sum(rel[k] * np.asarray(factors[k].ub)[ids[:, k]] for k in range(k_jam))
        gp = [np.asarray(factors[k].g_point)[ids[:, k]] for k in range(k_jam)]
        val = _mean_rates(rates, np.where(np.isfinite(sum(gp)), sum(rel[k] * gp[k] for k in range(k_jam)), 0.0))
        has = np.all([np.all(np.isfinite(g), axis=1) for g in gp], axis=0)
        return _mean_rates(rates, ub), np.where(has, val, np.inf)

    heap, counter, boxes = [], 0, 0
    settled = np.inf

    def push(ids: np.ndarray):
        nonlocal incumbent, inc_point, counter, boxes, settled
        if not len(ids):
            return
        lb, val = bounds(ids)
        boxes += len(ids)
        i = int(np.argmin(val))
        if val[i] < incumbent:
            incumbent = float(val[i])
            inc_point = np.stack([factors[k].point[ids[i, k]] for k in range(k_jam)])
        for row, b in zip(ids, lb):
            heapq.heappush(heap, (float(b), counter, tuple(int(x) for x in row)))
            counter += 1

    push(np.zeros((1, k_jam), dtype=int))
    while heap and boxes < settings.max_boxes_static_product:
        batch = [heapq.heappop(heap) for _ in range(min(SPLIT_BATCH, len(heap)))]
        children = []
        for lb, _, ids in batch:
            if lb >= incumbent - tol:
                settled = min(settled, lb)
                continue
            gaps = []
            for k in range(k_jam):
                f = factors[k]
                if not f.can_split(ids[k]):
                    gaps.append(-np.inf)
                    continue
                gp = np.asarray(f.g_point[ids[k]])
                gap = rel[k] * np.mean(np.asarray(f.ub[ids[k]]) - np.where(np.isfinite(gp), gp, 0.0))
                gaps.append(gap if np.isfinite(gap) else np.finfo(float).max)
            k = int(np.argmax(gaps))
            if not np.isfinite(gaps[k]) or gaps[k] == -np.inf:
                settled = min(settled, lb)                  # nothing left to split: settled as it is
                continue
            for c in factors[k].split(ids[k]):
                row = list(ids)
                row[k] = int(c)
                children.append(row)
        push(np.asarray(children, dtype=int).reshape(-1, k_jam))
    remaining = min((h[0] for h in heap), default=np.inf)
    lower = float(min(settled, remaining, incumbent))
    cert = StaticCertificate(jammer_m=inc_point[0].copy(), worst_rate_bps_hz=incumbent, rate_lower_bound_bps_hz=lower,
                             boxes_explored=int(boxes), iterations=int(counter),
                             converged=bool(incumbent - lower <= settings.tolerance_bps_hz),
                             tolerance_bps_hz=float(settings.tolerance_bps_hz))
    return cert, inc_point


def certify_several(system: System, uav_m, theta, p_w, g0,
                    settings: CertifySettings | None = None) -> SeveralCertificate:
    """Per-slot and static certified worst cases with the system's K >= 2 jammers (module docstring).
    Arguments as :func:`irs_lib.evaluation.certify.per_slot.certify_per_slot`."""
    settings = CertifySettings() if settings is None else settings
    views = system.jammer_views()
    k_jam = len(views)
    powers = system.jammer_powers_w
    p0 = float(system.jammer_power_w)
    rel = powers / p0
    tol = settings.tolerance_bps_hz
    uav = np.asarray(uav_m, dtype=float)
    theta = np.asarray(theta, dtype=float)
    p = np.asarray(p_w, dtype=float)
    centre_gain = [channel_gain(v, uav, theta, v.jammer_center_m[None, :])[:, 0] for v in views]
    sub = replace(settings, tolerance_bps_hz=tol / k_jam)
    per = []
    for k, view in enumerate(views):
        background = sum(powers[j] * centre_gain[j] for j in range(k_jam) if j != k)
        per.append(certify_per_slot(view, uav, theta, p, g0, sub, background_w=background))
    problems = [prepare(view, uav, theta, p, g0, settings) for view in views]
    rates = SlotRates(problems[0].rates.signal_w, p0, float(system.noise_w))
    n = len(uav)
    slots = np.arange(n)
    seeds = np.concatenate([np.stack([v.jammer_center_m for v in views])[None],
                            np.stack([c.worst_jammer_m for c in per], axis=1)])              # (1 + N, K, 3)
    ok = np.all([pr.region.admissible(seeds[:, k]) for k, pr in enumerate(problems)], axis=0)
    static, static_points = static_product(problems, rel, rates, [c.gain_upper_bound for c in per], seeds[ok],
                                           settings)
    # every slot is offered the static positions, so per-slot worst <= static worst holds exactly
    worst, upper, points = [], [], []
    for k, (pr, c) in enumerate(zip(problems, per)):
        g_static = gains_at(pr.model, slots, np.repeat(static_points[k][None, :], n, axis=0), pr.chunk)
        better = g_static > c.worst_gain
        worst.append(np.where(better, g_static, c.worst_gain))
        upper.append(np.maximum(c.gain_upper_bound, worst[-1]))
        points.append(np.where(better[:, None], static_points[k][None, :], c.worst_jammer_m))
    g_eff = sum(r * g for r, g in zip(rel, worst))
    ub_eff = sum(r * g for r, g in zip(rel, upper))
    worst_rate, rate_lb = rates.rate(slots, g_eff), rates.rate(slots, ub_eff)
    per_slot = PerSlotCertificate(
        worst_gain=g_eff, worst_jammer_m=points[0], gain_upper_bound=ub_eff, worst_rate_bps_hz=worst_rate,
        rate_lower_bound_bps_hz=rate_lb, boxes_explored=np.sum([c.boxes_explored for c in per], axis=0),
        iterations=np.max([c.iterations for c in per], axis=0), slot_converged=worst_rate - rate_lb <= tol,
        tolerance_bps_hz=float(tol))
    return SeveralCertificate(per_slot=per_slot, per_jammer=per, slot_worst_jammers_m=np.stack(points),
                              static=static, static_jammers_m=static_points)
