"""The evaluator: the only source of reported rates (docs/admissible_region.md).

From a solution (q, p, theta) and the true channel model it computes, each under its own name:

- ``rate_nominal_bps_hz``: the jammer at the nominal centre;
- ``rate_per_slot_worst_bps_hz``: for each slot the worst admissible jammer position (dense samples
  of the volume and of every boundary surface, the static search's positions, then a compass-search
  refinement), averaged over slots; next to it ``rate_per_slot_worst_lower_bound_bps_hz``, a certified
  lower bound from an upper bound on each slot's jamming gain (direct and reflected amplitudes added
  constructively at the closest admissible distances), so the true per-slot worst rate lies in
  [lower bound, found worst]; ``per_slot_bracket_width_bps_hz`` is the width;
- ``rate_static_worst_bps_hz``: one jammer position for the whole flight, the one that minimises the
  average rate (searched over all samples, including the Monte Carlo ones, then refined);
- ``rate_mc_mean_bps_hz`` and ``rate_mc_p05_bps_hz``: mean and 5th percentile of the average rate over
  independent positions uniform in the admissible volume.

By construction per-slot worst <= static worst <= the average rate at every sampled position (the
nominal one and the Monte Carlo ones included). The evaluator draws its own samples (its own seed),
never the design's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irs_lib.config.schema import EvaluationParams
from irs_lib.core.chunks import chunk_size, slot_chunks
from irs_lib.model.gains import SharedTransmitters, channel_gain, signal_gain
from irs_lib.model.jammer import JammerRegion
from irs_lib.model.rate import slot_rates_bps_hz
from irs_lib.model.solution import Solution
from irs_lib.model.system import System

_DIRECTIONS = np.concatenate([np.eye(3), -np.eye(3)])  # compass directions, (6, 3)


@dataclass(frozen=True)
class Evaluation:
    """Rates in bit/s/Hz; per-slot arrays have shape (N,), positions (N, 3) or (3,) metres."""

    rate_nominal_bps_hz: float
    rate_per_slot_worst_bps_hz: float
    rate_per_slot_worst_lower_bound_bps_hz: float
    rate_static_worst_bps_hz: float
    rate_mc_mean_bps_hz: float
    rate_mc_p05_bps_hz: float
    static_worst_jammer_m: np.ndarray
    slot_signal_gain: np.ndarray
    slot_nominal_jamming_gain: np.ndarray
    slot_worst_jamming_gain: np.ndarray
    slot_jamming_gain_upper_bound: np.ndarray
    slot_worst_jammer_m: np.ndarray
    slot_nominal_rate_bps_hz: np.ndarray
    slot_worst_rate_bps_hz: np.ndarray
    n_candidates: int
    n_mc: int

    @property
    def per_slot_bracket_width_bps_hz(self) -> float:
        return self.rate_per_slot_worst_bps_hz - self.rate_per_slot_worst_lower_bound_bps_hz

    def metrics(self) -> dict:
        """The evaluator's part of metrics.json (stable names)."""
        return {
            "rate_nominal_bps_hz": self.rate_nominal_bps_hz,
            "rate_per_slot_worst_bps_hz": self.rate_per_slot_worst_bps_hz,
            "rate_per_slot_worst_lower_bound_bps_hz": self.rate_per_slot_worst_lower_bound_bps_hz,
            "per_slot_bracket_width_bps_hz": self.per_slot_bracket_width_bps_hz,
            "rate_static_worst_bps_hz": self.rate_static_worst_bps_hz,
            "static_worst_jammer_m": [float(x) for x in self.static_worst_jammer_m],
            "rate_mc_mean_bps_hz": self.rate_mc_mean_bps_hz,
            "rate_mc_p05_bps_hz": self.rate_mc_p05_bps_hz,
            "evaluator_candidates": self.n_candidates,
            "evaluator_mc_samples": self.n_mc,
        }


def jamming_gain_upper_bound(system: System, uav_m: np.ndarray) -> np.ndarray:
    """Certified upper bound on g_m[n] over all admissible jammer positions, (N,).

    |h_mu + h_mr^H Gamma h_ru| <= |h_mu| + sum_l |h_mr,l| |h_ru,l|
                               <= sqrt(rho)/d_mu,min[n] + L * sqrt(rho)/d_mr,min * sqrt(rho)/d_ru[n],
    with d_mu,min the distance from the UAV to the hemisphere and d_mr,min the closest admissible
    jammer-IRS distance (triangle inequality; holds for any phases). With D_m = 0 the region is one
    point and the bound is the exact gain there (no IRS) or the constructive sum (with one).
    """
    region = JammerRegion.from_system(system)
    uav = np.asarray(uav_m, dtype=float)
    d_mu = np.maximum(region.closest_distance_m(uav), 1e-12)
    amp = np.sqrt(system.rho) / d_mu
    if system.n_elements:
        d_ru = np.linalg.norm(uav - system.irs_m, axis=-1)
        amp = amp + system.n_elements * system.rho / (region.closest_irs_distance_m() * d_ru)
    return amp**2


def _compass_maximise(f, x0: np.ndarray, region: JammerRegion, step0_m: float, iterations: int):
    """Vectorised compass search: maximise f over admissible points from B starts.

    f maps (B, K, 3) -> (B, K). Each iteration tries x +- step e_k (projected to the hemisphere,
    inadmissible trials rejected); a row moves to its best improving trial, else halves its step.
    Returns (x (B, 3), f(x) (B,)); f(x) never decreases.
    """
    x = np.array(x0, dtype=float)
    fx = f(x[:, None, :])[:, 0]
    step = np.full(len(x), step0_m)
    for _ in range(iterations):
        trials = region.project_to_hemisphere(x[:, None, :] + step[:, None, None] * _DIRECTIONS[None])
        ok = region.admissible(trials)
        ft = np.where(ok, f(trials), -np.inf)
        best = np.argmax(ft, axis=1)
        fbest = ft[np.arange(len(x)), best]
        improve = fbest > fx
        x[improve] = trials[improve, best[improve]]
        fx[improve] = fbest[improve]
        step[~improve] *= 0.5
    return x, fx


def _slot_mean(total: np.ndarray, chunk_values: np.ndarray) -> np.ndarray:
    """total plus the chunk's values (n, ...) summed over its slots (axis 0), added slot by slot in order.

    Accumulated over the chunks this gives the same sum for any chunking, and the same as numpy's
    sum over axis 0 of the whole (N, M) array (which adds the rows in order when M > 1).
    """
    return np.cumsum(np.concatenate([total[None], chunk_values]), axis=0)[-1]


def evaluate(solution: Solution, system: System, settings: EvaluationParams, *, chunk_slots: int | None = None) -> Evaluation:
    """All reported rates of one solution (see the module docstring).

    The slots are processed in chunks (``chunk_slots``, rounded to a multiple of
    :data:`irs_lib.core.chunks.SLOT_BLOCK`; default: as many as fit
    :data:`irs_lib.core.chunks.CHUNK_BUDGET_BYTES`): memory is O(chunk x (samples + L)) for the
    temporaries plus O(N x refine_candidates) for the results, time is linear in N, and every chunk
    size gives the same numbers (tests/evaluation/test_evaluate.py).
    """
    solution.validate(system)
    uav, theta, p = solution.uav_m, solution.theta, solution.p_w
    n = system.n_slots
    region = JammerRegion.from_system(system)
    g0 = signal_gain(system, uav, theta)                                   # (N,)

    def rates_from_gain(gm, sl=slice(None)):                               # gains (n, ...) of the slots sl -> rates
        shape = (gm.shape[0],) + (1,) * (gm.ndim - 1)
        return slot_rates_bps_hz(p[sl].reshape(shape), g0[sl].reshape(shape), gm, system.jammer_power_w, system.noise_w)

    rng = np.random.default_rng(settings.seed)
    rng_mc = np.random.default_rng([settings.seed, 1])
    centre = region.center_m[None, :]
    if region.radius_m == 0.0:
        candidates = centre
        mc = centre
    else:
        parts = [
            region.sample_volume(settings.volume_samples, rng, include_center=True),
            region.sample_cap(settings.surface_samples, rng) if settings.surface_samples else np.zeros((0, 3)),
            region.sample_base(settings.surface_samples, rng) if settings.surface_samples else np.zeros((0, 3)),
            region.sample_exclusion_sphere(settings.surface_samples, rng),
        ]
        candidates = np.concatenate(parts)
        mc = region.sample_volume(settings.mc_samples, rng_mc, include_center=False)
    pool = SharedTransmitters(system, np.concatenate([candidates, mc]))
    k_static = min(settings.refine_candidates, len(pool))
    c = min(settings.refine_candidates, len(pool) + k_static)              # refined candidates per slot
    # a chunk's temporaries per slot: a few (P,) complex rows of pool gains, or the c * 6 link
    # vectors (L + 1 entries) of a compass step
    per_slot = 16 * 8 * max(len(pool), c * len(_DIRECTIONS) * (system.n_elements + 1))
    chunks = slot_chunks(n, chunk_size(per_slot, chunk_slots))

    def shared_gains(pts):                                                 # (M, 3) -> (N, M)
        tx = SharedTransmitters(system, pts)
        return np.concatenate([tx.gain(uav[sl], theta[sl]) for sl in chunks])

    def mean_rates(tx):                                                    # slot-average rate of each transmitter, (M,)
        total = np.zeros(len(tx))
        for sl in chunks:
            total = _slot_mean(total, rates_from_gain(tx.gain(uav[sl], theta[sl]), sl))
        return total / n

    gm_nominal = shared_gains(centre)[:, 0]
    rate_nominal_slots = rates_from_gain(gm_nominal)

    # the pool, one chunk at a time: its slot-average rates and each slot's strongest positions
    c_pool = min(c, len(pool))
    total = np.zeros(len(pool))
    top = np.empty((n, c_pool), dtype=int)                                 # pool indices, ascending
    top_gain = np.empty((n, c_pool))
    for sl in chunks:
        gm = pool.gain(uav[sl], theta[sl])                                 # (n, P)
        total = _slot_mean(total, rates_from_gain(gm, sl))
        top[sl] = np.sort(np.argsort(-gm, axis=1, kind="stable")[:, :c_pool], axis=1)
        top_gain[sl] = np.take_along_axis(gm, top[sl], axis=1)
    avg_pool = total / n                                                   # (P,)
    avg_mc = avg_pool[len(candidates):]

    refine = region.radius_m > 0.0 and settings.refine_iterations > 0
    step0 = max(region.radius_m / 8.0, 1e-3)

    # static worst: one position for the whole flight
    order = np.argsort(avg_pool, kind="stable")[:k_static]
    static_x, static_val = pool.tx_m[order], avg_pool[order]
    if refine:
        def neg_avg(pts):                                                  # (B, K, 3) -> (B, K)
            b, k = pts.shape[:2]
            return -mean_rates(SharedTransmitters(system, pts.reshape(-1, 3))).reshape(b, k)

        static_x, neg = _compass_maximise(neg_avg, static_x, region, step0, settings.refine_iterations)
        static_val = -neg
    i_best = int(np.argmin(static_val))
    static_worst = float(static_val[i_best])
    static_pos = static_x[i_best]

    # per-slot worst: each slot's own worst position, from its c strongest of the pool and the
    # static candidates (the c strongest of the union are among the pool's c strongest and these;
    # a stable sort over the indices in ascending order breaks ties as one over all of them would)
    extra = static_x                                                       # static candidates for every slot
    gains = np.concatenate([top_gain, shared_gains(extra)], axis=1)       # (N, c_pool + k_static)
    index = np.concatenate([top, np.broadcast_to(len(pool) + np.arange(len(extra)), (n, len(extra)))], axis=1)
    best = np.argsort(-gains, axis=1, kind="stable")[:, :c]               # (N, c)
    pts_all = np.concatenate([pool.tx_m, extra])
    x0 = pts_all[np.take_along_axis(index, best, axis=1)]                 # (N, c, 3)
    f0 = np.take_along_axis(gains, best, axis=1)
    if refine:
        for sl in chunks:                                                  # the searches of different slots are independent
            m = x0[sl].shape[0]

            def slot_gain(pts, sl=sl, m=m):                                # (m*c, K, 3) -> (m*c, K)
                k = pts.shape[1]
                return channel_gain(system, uav[sl], theta[sl], pts.reshape(m, c * k, 3)).reshape(m * c, k)

            xr, fr = _compass_maximise(slot_gain, x0[sl].reshape(m * c, 3), region, step0, settings.refine_iterations)
            x0[sl], f0[sl] = xr.reshape(m, c, 3), fr.reshape(m, c)
    j = np.argmax(f0, axis=1)
    gm_worst = f0[np.arange(n), j]
    pos_worst = x0[np.arange(n), j]
    # the static position is a candidate of every slot, so gm_worst >= its gain (kept exactly)
    gm_worst = np.maximum(gm_worst, shared_gains(static_pos[None, :])[:, 0])
    rate_worst_slots = rates_from_gain(gm_worst)

    gm_ub = jamming_gain_upper_bound(system, uav)
    rate_lb = float(np.mean(rates_from_gain(gm_ub)))

    return Evaluation(
        rate_nominal_bps_hz=float(np.mean(rate_nominal_slots)),
        rate_per_slot_worst_bps_hz=float(np.mean(rate_worst_slots)),
        rate_per_slot_worst_lower_bound_bps_hz=rate_lb,
        rate_static_worst_bps_hz=static_worst,
        rate_mc_mean_bps_hz=float(np.mean(avg_mc)),
        rate_mc_p05_bps_hz=float(np.percentile(avg_mc, 5)),
        static_worst_jammer_m=static_pos,
        slot_signal_gain=g0,
        slot_nominal_jamming_gain=gm_nominal,
        slot_worst_jamming_gain=gm_worst,
        slot_jamming_gain_upper_bound=gm_ub,
        slot_worst_jammer_m=pos_worst,
        slot_nominal_rate_bps_hz=rate_nominal_slots,
        slot_worst_rate_bps_hz=rate_worst_slots,
        n_candidates=int(len(pool) + len(extra)),
        n_mc=int(len(mc)),
    )
