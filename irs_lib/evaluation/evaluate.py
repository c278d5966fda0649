"""The evaluators: the certified one, the only source of reported rates, and the sampled design-side one.

:func:`evaluate` (reported; no seed for the worst cases) computes from a solution (q, p, theta), under the
system's channel model (``system.channel_model``: far_field, eq. 7-8, or exact, each element at its own
distance) and cascade convention (paper or physical), each under its own name:

- ``rate_nominal_bps_hz``: the jammer at the nominal centre;
- ``rate_per_slot_worst_bps_hz``: for each slot the worst admissible jammer position, found and
  certified by branch and bound (:mod:`irs_lib.evaluation.certify`, docs/certified_worst_case.md),
  averaged over slots; ``rate_per_slot_worst_lower_bound_bps_hz`` is the certified lower bound, and
  their difference ``per_slot_bracket_width_bps_hz`` is at most ``evaluation.certify_tolerance_bps_hz``
  in every slot (unless the box budget ran out: ``certify_converged`` is then false);
- ``rate_static_worst_bps_hz`` with ``rate_static_worst_lower_bound_bps_hz``: one jammer position for
  the whole flight, the one that minimises the average rate, certified the same way;
- ``rate_mc_mean_bps_hz`` (with its standard error) and ``rate_mc_p05_bps_hz``: mean and 5th
  percentile of the average rate over independent positions uniform in the admissible volume
  (seeded by ``evaluation.seed``).

:func:`sampled_evaluation` is the fast sampled search (dense samples of the volume and of every
boundary surface, then a compass refinement) with its own seed: Algorithm 2 accepts or rejects its
steps on it (``design.acceptance_seed``), so the numbers a design was selected on are never the
numbers that are reported. The admissible region: docs/admissible_region.md.
Every gain of either evaluator is computed under the system's channel model and convention, which the gain
functions, :func:`jamming_gain_upper_bound` and the branch and bound read (its bound for each model:
docs/certified_worst_case.md, sections 4-5 and 10). A model or convention the branch and bound has no bound
for is refused (:class:`~irs_lib.core.errors.CertificationError`): no reported rate comes from the sampled
search.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irs_lib.config.schema import EvaluationParams
from irs_lib.core.chunks import chunk_size, slot_chunks
from irs_lib.core.errors import ConfigError
from irs_lib.core.selection import top_k_stable
from irs_lib.core.units import linear_to_db
from irs_lib.evaluation.certify import CertifySettings, certify_per_slot, certify_worst_case, check_certifiable
from irs_lib.evaluation.certify.several import certify_several
from irs_lib.model.channel_model import channel_model_of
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
    rate_static_worst_lower_bound_bps_hz: float = float("nan")
    rate_mc_mean_stderr_bps_hz: float = float("nan")
    method: str = "sampled"                 # "certified" (reported) or "sampled" (design side)
    certify_tolerance_bps_hz: float = float("nan")
    certify_converged: bool = False
    certify_boxes: int = 0                  # the per-slot search's (box, slot) pairs plus the static search's boxes
    certify_static_boxes: int = 0           # the static search's boxes alone (its budget: max_boxes_static)
    # several jammers only (None for one): the static worst positions (K, 3) and each slot's (K, N, 3); the
    # gain arrays above are then effective gains at jammer 0's power, sum_k (p_k / p_0) g_k, and the position
    # fields above jammer 0's
    static_worst_jammers_m: np.ndarray | None = None
    slot_worst_jammers_m: np.ndarray | None = None

    @property
    def per_slot_bracket_width_bps_hz(self) -> float:
        return self.rate_per_slot_worst_bps_hz - self.rate_per_slot_worst_lower_bound_bps_hz

    @property
    def static_bracket_width_bps_hz(self) -> float:
        return self.rate_static_worst_bps_hz - self.rate_static_worst_lower_bound_bps_hz

    def metrics(self) -> dict:
        """The evaluator's part of metrics.json (stable names)."""
        return {
            "rate_nominal_bps_hz": self.rate_nominal_bps_hz,
            "rate_per_slot_worst_bps_hz": self.rate_per_slot_worst_bps_hz,
            "rate_per_slot_worst_lower_bound_bps_hz": self.rate_per_slot_worst_lower_bound_bps_hz,
            "per_slot_bracket_width_bps_hz": self.per_slot_bracket_width_bps_hz,
            "rate_static_worst_bps_hz": self.rate_static_worst_bps_hz,
            "rate_static_worst_lower_bound_bps_hz": self.rate_static_worst_lower_bound_bps_hz,
            "static_bracket_width_bps_hz": self.static_bracket_width_bps_hz,
            "static_worst_jammer_m": [float(x) for x in self.static_worst_jammer_m],
            "rate_mc_mean_bps_hz": self.rate_mc_mean_bps_hz,
            "rate_mc_mean_stderr_bps_hz": self.rate_mc_mean_stderr_bps_hz,
            "rate_mc_p05_bps_hz": self.rate_mc_p05_bps_hz,
            "evaluator": self.method,
            "certify_tolerance_bps_hz": self.certify_tolerance_bps_hz,
            "certify_converged": self.certify_converged,
            "certify_boxes": self.certify_boxes,
            "certify_static_boxes": self.certify_static_boxes,
            "evaluator_candidates": self.n_candidates,
            "evaluator_mc_samples": self.n_mc,
            **({} if self.static_worst_jammers_m is None else {
                "n_jammers": int(len(self.static_worst_jammers_m)),
                "static_worst_jammers_m": [[float(x) for x in row] for row in self.static_worst_jammers_m]}),
        }


def jamming_gain_upper_bound(system: System, uav_m: np.ndarray) -> np.ndarray:
    """Certified upper bound on g_m[n] over all admissible jammer positions, (N,).

    |h_mu + h_mr^H Gamma h_ru| <= |h_mu| + sum_l |h_mr,l| |h_ru,l|
                               <= sqrt(rho)/d_mu,min[n] + L * sqrt(rho)/d_mr,min * sqrt(rho)/d_ru[n],
    with d_mu,min the distance from the UAV to the hemisphere and d_mr,min the closest admissible
    jammer-IRS distance (triangle inequality; holds for any phases). With D_m = 0 the region is one
    point and the bound is the exact gain there (no IRS) or the constructive sum (with one).
    Each channel model has its own (:meth:`irs_lib.model.channel_model.ChannelModel.jamming_gain_upper_bound`;
    under the exact model each element has its own distances).
    """
    return channel_model_of(system).jamming_gain_upper_bound(system, uav_m, JammerRegion.from_system(system))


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


def sampled_evaluation(solution: Solution, system: System, settings: EvaluationParams, seed: int, *,
                       chunk_slots: int | None = None) -> Evaluation:
    """The design-side evaluation: the sampled search with its own ``seed`` (see the module docstring).

    Its per-slot and static worst cases are the best positions found among the samples (an upper
    bound on the true worst-case rate); its lower bound is the constructive one of
    :func:`jamming_gain_upper_bound`. Algorithm 2 decides on it; nothing reported comes from it.

    The slots are processed in chunks (``chunk_slots``, rounded to a multiple of
    :data:`irs_lib.core.chunks.SLOT_BLOCK`; default: as many as fit
    :data:`irs_lib.core.chunks.CHUNK_BUDGET_BYTES`): memory is O(chunk x (samples + L)) for the
    temporaries plus O(N x refine_candidates) for the results, time is linear in N, and every chunk
    size gives the same numbers (tests/evaluation/test_evaluate.py).
    """
    solution.validate(system)
    if system.n_jammers > 1:
        return _sampled_several(solution, system, settings, seed, chunk_slots)
    uav, theta, p = solution.uav_m, solution.theta, solution.p_w
    n = system.n_slots
    region = JammerRegion.from_system(system)
    g0 = signal_gain(system, uav, theta)                                   # (N,)

    def rates_from_gain(gm, sl=slice(None)):                               # gains (n, ...) of the slots sl -> rates
        shape = (gm.shape[0],) + (1,) * (gm.ndim - 1)
        return slot_rates_bps_hz(p[sl].reshape(shape), g0[sl].reshape(shape), gm, system.jammer_power_w, system.noise_w)

    rng = np.random.default_rng(seed)
    rng_mc = np.random.default_rng([seed, 1])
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
        top[sl] = np.sort(top_k_stable(gm, c_pool), axis=1)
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
    best = top_k_stable(gains, c)                                         # (N, c)
    pts_all = np.concatenate([pool.tx_m, extra])
    x0 = pts_all[np.take_along_axis(index, best, axis=1)]                 # (N, c, 3)
    f0 = np.take_along_axis(gains, best, axis=1)
    if refine:
        for sl in chunks:                   # the searches of different slots are independent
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


def _jammer_seed(seed: int, k: int) -> int:
    """The seed of jammer k's sampled search: the given one for jammer 0, a derived one for the others."""
    return seed if k == 0 else int((seed + 1_000_003 * k) % 2**32)


def _effective(system: System, gains: list) -> np.ndarray:
    """sum_k (p_k / p_0) g_k: the effective gain at jammer 0's power of per-jammer gains (same shapes)."""
    rel = system.jammer_powers_w / system.jammer_power_w
    return sum(r * np.asarray(g) for r, g in zip(rel, gains))


def _mc_several(solution: Solution, system: System, views: list, positions: list) -> np.ndarray:
    """The average rate of each Monte Carlo draw, (M,): draw m puts jammer k at positions[k][m] (index-wise)."""
    uav, theta, p = solution.uav_m, solution.theta, solution.p_w
    g0 = signal_gain(system, uav, theta)
    m = max(len(x) for x in positions)
    gains = [channel_gain(v, uav, theta, x)[:, np.arange(m) % len(x)] for v, x in zip(views, positions)]
    return np.mean(slot_rates_bps_hz(p[:, None], g0[:, None], _effective(system, gains), system.jammer_power_w,
                                     system.noise_w), axis=0)


def _sampled_several(solution: Solution, system: System, settings: EvaluationParams, seed: int,
                     chunk_slots: int | None) -> Evaluation:
    """:func:`sampled_evaluation` with several jammers: each jammer's own sampled search (its view of the system,
    its own seed), combined. Per slot the worst interference is the sum of each jammer's worst; the static
    position is each jammer's own static worst (an attained product point: an upper bound on the product's
    static worst rate); the Monte Carlo positions are drawn per jammer, independently."""
    views = system.jammer_views()
    parts = [sampled_evaluation(solution, v, settings, _jammer_seed(seed, k), chunk_slots=chunk_slots)
             for k, v in enumerate(views)]
    uav, theta, p = solution.uav_m, solution.theta, solution.p_w
    g0 = parts[0].slot_signal_gain

    def rates(g):
        return slot_rates_bps_hz(p, g0, g, system.jammer_power_w, system.noise_w)

    gm_nominal = _effective(system, [e.slot_nominal_jamming_gain for e in parts])
    gm_worst = _effective(system, [e.slot_worst_jamming_gain for e in parts])
    gm_ub = _effective(system, [e.slot_jamming_gain_upper_bound for e in parts])
    static = np.stack([e.static_worst_jammer_m for e in parts])
    gm_static = _effective(system, [channel_gain(v, uav, theta, x[None, :])[:, 0] for v, x in zip(views, static)])
    gm_worst = np.maximum(gm_worst, gm_static)
    mc = [JammerRegion.from_system(v) for v in views]
    mc = [r.center_m[None, :] if r.radius_m == 0.0 else
          r.sample_volume(settings.mc_samples, np.random.default_rng([_jammer_seed(seed, k), 1]), include_center=False)
          for k, r in enumerate(mc)]
    avg_mc = _mc_several(solution, system, views, mc)
    return Evaluation(
        rate_nominal_bps_hz=float(np.mean(rates(gm_nominal))),
        rate_per_slot_worst_bps_hz=float(np.mean(rates(gm_worst))),
        rate_per_slot_worst_lower_bound_bps_hz=float(np.mean(rates(gm_ub))),
        rate_static_worst_bps_hz=float(np.mean(rates(gm_static))),
        rate_mc_mean_bps_hz=float(np.mean(avg_mc)),
        rate_mc_p05_bps_hz=float(np.percentile(avg_mc, 5)),
        static_worst_jammer_m=static[0],
        slot_signal_gain=g0,
        slot_nominal_jamming_gain=gm_nominal,
        slot_worst_jamming_gain=gm_worst,
        slot_jamming_gain_upper_bound=gm_ub,
        slot_worst_jammer_m=parts[0].slot_worst_jammer_m,
        slot_nominal_rate_bps_hz=rates(gm_nominal),
        slot_worst_rate_bps_hz=rates(gm_worst),
        n_candidates=int(sum(e.n_candidates for e in parts)),
        n_mc=int(max(len(x) for x in mc)),
        static_worst_jammers_m=static,
        slot_worst_jammers_m=np.stack([e.slot_worst_jammer_m for e in parts]),
    )


def _evaluate_several(solution: Solution, system: System, settings: EvaluationParams,
                      certify_settings: CertifySettings) -> Evaluation:
    """:func:`evaluate` with several jammers (:mod:`irs_lib.evaluation.certify.several`)."""
    uav, theta, p = solution.uav_m, solution.theta, solution.p_w
    views = system.jammer_views()
    g0 = signal_gain(system, uav, theta)
    cert = certify_several(system, uav, theta, p, g0, certify_settings)
    gm_nominal = _effective(system, [channel_gain(v, uav, theta, v.jammer_center_m[None, :])[:, 0] for v in views])
    rate_nominal_slots = slot_rates_bps_hz(p, g0, gm_nominal, system.jammer_power_w, system.noise_w)
    mc = [_mc_positions(JammerRegion.from_system(v), settings, k) for k, v in enumerate(views)]
    avg_mc = _mc_several(solution, system, views, mc)
    return _certified_evaluation(g0, gm_nominal, rate_nominal_slots, avg_mc, int(max(len(x) for x in mc)), cert,
                                 certify_settings.tolerance_bps_hz, static_worst_jammers_m=cert.static_jammers_m,
                                 slot_worst_jammers_m=cert.slot_worst_jammers_m)


def _mc_positions(region: JammerRegion, settings: EvaluationParams, jammer: int = 0) -> np.ndarray:
    """The Monte Carlo jammer positions of the reported evaluation, (M, 3): uniform in the admissible volume
    (jammer k > 0 of several: its own generator, independent of the others')."""
    if region.radius_m == 0.0:
        return region.center_m[None, :]
    rng = np.random.default_rng([settings.seed, 1] if jammer == 0 else [settings.seed, 1, jammer])
    return region.sample_volume(settings.mc_samples, rng, include_center=False)


def evaluate(solution: Solution, system: System, settings: EvaluationParams,
             tolerance_bps_hz: float | None = None) -> Evaluation:
    """All reported rates of one solution: certified worst cases (no seed), nominal and Monte Carlo, under the
    system's channel model and cascade convention (a CertificationError, before any work, where the branch
    and bound has no bound for them).

    tolerance_bps_hz: the bracket each certified worst case must reach (default
    ``settings.certify_tolerance_bps_hz``). Evaluating the same solution twice gives the same numbers.
    """
    solution.validate(system)
    check_certifiable(system)
    uav, theta, p = solution.uav_m, solution.theta, solution.p_w
    certify_settings = CertifySettings.from_params(settings, tolerance_bps_hz)
    if system.n_jammers > 1:
        return _evaluate_several(solution, system, settings, certify_settings)
    tol = certify_settings.tolerance_bps_hz
    region = JammerRegion.from_system(system)
    g0 = signal_gain(system, uav, theta)
    cert = certify_worst_case(system, uav, theta, p, g0, certify_settings)
    gm_nominal = channel_gain(system, uav, theta, region.center_m[None, :])[:, 0]
    rate_nominal_slots = slot_rates_bps_hz(p, g0, gm_nominal, system.jammer_power_w, system.noise_w)
    mc = _mc_positions(region, settings)
    avg_mc = np.mean(slot_rates_bps_hz(p[:, None], g0[:, None], channel_gain(system, uav, theta, mc),
                                       system.jammer_power_w, system.noise_w), axis=0)          # (M,)
    return _certified_evaluation(g0, gm_nominal, rate_nominal_slots, avg_mc, int(len(mc)), cert, tol)


def _certified_evaluation(g0, gm_nominal, rate_nominal_slots, avg_mc, n_mc: int, cert, tolerance_bps_hz: float,
                          **several) -> Evaluation:
    """The Evaluation of a certified search ``cert`` (its ``per_slot`` and ``static`` parts), with the nominal
    gains and rates (N,) and the Monte Carlo average rates (M,); ``several``: the fields of several jammers."""
    ps, st = cert.per_slot, cert.static
    stderr = float(np.std(avg_mc, ddof=1) / np.sqrt(len(avg_mc))) if len(avg_mc) > 1 else 0.0
    return Evaluation(
        rate_nominal_bps_hz=float(np.mean(rate_nominal_slots)),
        rate_per_slot_worst_bps_hz=float(ps.mean_worst_rate_bps_hz),
        rate_per_slot_worst_lower_bound_bps_hz=float(ps.mean_rate_lower_bound_bps_hz),
        rate_static_worst_bps_hz=float(st.worst_rate_bps_hz),
        rate_mc_mean_bps_hz=float(np.mean(avg_mc)),
        rate_mc_p05_bps_hz=float(np.percentile(avg_mc, 5)),
        static_worst_jammer_m=st.jammer_m,
        slot_signal_gain=g0,
        slot_nominal_jamming_gain=gm_nominal,
        slot_worst_jamming_gain=ps.worst_gain,
        slot_jamming_gain_upper_bound=ps.gain_upper_bound,
        slot_worst_jammer_m=ps.worst_jammer_m,
        slot_nominal_rate_bps_hz=rate_nominal_slots,
        slot_worst_rate_bps_hz=ps.worst_rate_bps_hz,
        n_candidates=0,
        n_mc=n_mc,
        rate_static_worst_lower_bound_bps_hz=float(st.rate_lower_bound_bps_hz),
        rate_mc_mean_stderr_bps_hz=stderr,
        method="certified",
        certify_tolerance_bps_hz=tolerance_bps_hz,
        certify_converged=bool(ps.converged and st.converged),
        certify_boxes=int(np.sum(ps.boxes_explored) + st.boxes_explored),
        certify_static_boxes=int(st.boxes_explored),
        **several,
    )


def slot_worst_case(solution: Solution, system: System, settings: EvaluationParams, slot: int,
                    tolerance_bps_hz: float | None = None) -> dict:
    """The certified worst jammer position of one slot (0-based) with its bracket, as a JSON-ready dict:
    slot, uav_m, jammer_m, worst rate, certified lower bound, bracket, jamming gain (dB), converged, and the
    channel model and cascade convention certified (the design's own; a CertificationError where the
    branch and bound has no bound for them)."""
    solution.validate(system)
    check_certifiable(system)
    if system.n_jammers > 1:
        raise ConfigError("slot_worst_case: one jammer only; with several scenario.jammers use evaluate(), whose "
                          "slot_worst_rate_bps_hz and slot_worst_jammers_m give every slot's certified worst case")
    if not 0 <= slot < system.n_slots:
        raise ConfigError(f"--slot {slot}: must lie in [0, {system.n_slots - 1}] (0-based slot index)")
    certify_settings = CertifySettings.from_params(settings, tolerance_bps_hz)
    tol = certify_settings.tolerance_bps_hz
    sl = slice(slot, slot + 1)
    uav, theta, p = solution.uav_m[sl], solution.theta[sl], solution.p_w[sl]
    g0 = signal_gain(system, uav, theta)
    ps = certify_per_slot(system, uav, theta, p, g0, certify_settings)
    return {
        "slot": slot,
        "uav_m": [float(x) for x in uav[0]],
        "worst_jammer_m": [float(x) for x in ps.worst_jammer_m[0]],
        "rate_worst_bps_hz": float(ps.worst_rate_bps_hz[0]),
        "rate_lower_bound_bps_hz": float(ps.rate_lower_bound_bps_hz[0]),
        "bracket_bps_hz": float(ps.bracket_bps_hz[0]),
        "jamming_gain_worst_db": float(linear_to_db(ps.worst_gain[0])),
        "tolerance_bps_hz": tol,
        "converged": bool(ps.converged),
        "boxes": int(ps.boxes_explored[0]),
        "channel_model": system.channel_model,
        "cascade_convention": system.cascade_convention,
    }
