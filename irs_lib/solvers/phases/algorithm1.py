"""IRS phase design for fixed trajectory and power: sub-problem (P2), Algorithm 1 of the paper.

Data of N slots (all complex128, transmit powers included, watts):
    a: (N, L+1)     signal vectors, received signal amplitude a[n] @ s[n] (no conjugation);
    b: (N, T, L+1)  jammer vectors of T sampled jammer positions, amplitude b[n, t] @ s[n];
    noise_w: (N,)   noise power.
with s = [e^{j theta_1}, ..., e^{j theta_L}, 1] (the last entry is the direct path).

Algorithm 1 (per slot, all slots batched): from the signal-aligned phases, repeat
    alpha_t = |b_t @ s|^2 / sum_t' |b_t' @ s|^2                                   (eq. 12)
    s = argmax |a @ s|^2 / (s^H B s + sigma^2),  B = sum_t alpha_t conj(b_t) b_t^T   (P2.3)
    R_irs = log2(1 + that ratio)
until |R_irs^(i) - R_irs^(i-1)| <= mu1 (R_irs^(0) = 0 as in the paper) or an iteration cap.
The paper's initialisation "v = I_{L+1}" is a typo; the signal-aligned phases are used instead.

P2.3 methods (``P2Settings.method``, the list :data:`irs_lib.solvers.phases.methods.P2_METHODS`):
"bcd" (exact coordinate ascent, :mod:`irs_lib.solvers.phases.bcd`), "sdr" (the paper's SDR P2.5
through cvxpy, :mod:`irs_lib.solvers.phases.sdr`), "sdr_fast" (P2.5 by
:mod:`irs_lib.solvers.phases.ipm`); closed-form and benchmark schemes "align" and "random"; and
"maxmin" (beyond the paper: the worst sampled position maximised directly by
:mod:`irs_lib.solvers.phases.maxmin`, started from Algorithm 1 with "bcd"). Every setting of a
design is one :class:`irs_lib.solvers.phases.settings.P2Settings`.

b-bit phases (``P2Settings.phase_bits``): after Algorithm 1, P2.3 is solved over the alphabet
{2 pi k / 2^b} at Algorithm 1's last weights by the discrete coordinate ascent from the rounded
continuous phases (:mod:`irs_lib.solvers.phases.discrete`); the design's phases are then exactly on
the alphabet, and the SDR bounds (computed with the same weights) bound it as well.

Every solver sees noise-normalised data (a / sqrt(noise), b / sqrt(noise), noise = 1: SINR units);
the SDR solvers rescale further themselves. Rates are log2(1 + SINR) in bit/s/Hz.

Derivations: docs/p2_phases.md.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from irs_lib.core.chunks import chunk_size, slot_chunks
from irs_lib.core.errors import ConfigError
from irs_lib.model.gains import unit_modulus_vector
from irs_lib.model.jamming_samples import FactoredJamming, group_slices
from irs_lib.model.rate import rate_from_sinr_bps_hz
from irs_lib.solvers.phases.bcd import solve_p23_bcd, solve_p23_bcd_chunked
from irs_lib.solvers.phases.discrete import quantise_phases_rad, solve_p23_discrete
from irs_lib.solvers.phases.ipm import solve_p25_ipm
from irs_lib.solvers.phases.maxmin import (
    MaxminBoundOptions,
    MaxminOptions,
    design_maxmin_batched,
    maxmin_sdr_bound,
)
from irs_lib.solvers.phases.methods import P2_METHODS
from irs_lib.solvers.phases.sdr import solve_p23_sdr, solve_p25_cvxpy
from irs_lib.solvers.phases.settings import P2Settings
from irs_lib.solvers.phases.unit_modulus import TWO_PI, aligned_unit_modulus, phases_of, signal_matrix

METHODS = P2_METHODS


@dataclass(frozen=True)
class PhaseDesign:
    """Designed phases of N slots and what they achieve.

    theta: (N, L) radians in [0, 2 pi). s: (N, L+1) unit modulus, last entry 1.
    objective_bps_hz: (N,) R_irs = log2(1 + |a@s|^2 / (s^H B s + sigma^2)) with B weighted by
        `alpha` (the weights of the last P2.3 solve; for the non-iterative methods and "maxmin",
        eq. 12 evaluated at the final s).
    worst_sample_bps_hz: (N,) log2(1 + |a@s|^2 / (max_t |b_t@s|^2 + sigma^2)) over the T samples (several
        jammers: the sum over jammers of each one's max, :func:`worst_sample_power`).
    alpha_iterations: (N,) Algorithm-1 iterations (0 for "align", "random", L = 0).
    sdr_bound_bps_hz: (N,) log2(1 + SDR value of P2.5 with the same alpha) where an SDR was solved
        for the slot ("sdr", "sdr_fast", or the slots in P2Settings.sdr_slots), NaN elsewhere. It bounds
        objective_bps_hz from above. For "maxmin" it is the max-min SDR bound instead
        (:func:`irs_lib.solvers.phases.maxmin.maxmin_sdr_bound`), which bounds worst_sample_bps_hz from above.
    status: per slot "converged" (|dR| <= mu1), "iteration_cap", or "closed_form" / "random" /
        "no_irs" for the methods without iterations; "maxmin" adds "+maxmin_improved" when the
        worst-sample refinement improved the slot.
    time_s: wall time of the whole design (s).
    alpha: (N, T) the weights behind objective_bps_hz (sum 1 per slot; uniform when no jamming).
    method: the P2.3 method used.
    phase_bits: None (continuous phases) or b: theta then lies exactly on {2 pi k / 2^b}, and
        "+discrete_sweep_cap" is added to the status of a slot whose discrete ascent hit its sweep cap.
    continuous_objective_bps_hz: with phase_bits, (N,) R_irs of the continuous design before the
        discrete step (the same alpha); None for continuous phases.
    """

    theta: np.ndarray
    s: np.ndarray
    objective_bps_hz: np.ndarray
    worst_sample_bps_hz: np.ndarray
    alpha_iterations: np.ndarray
    sdr_bound_bps_hz: np.ndarray
    status: list
    time_s: float
    alpha: np.ndarray
    method: str
    phase_bits: int | None = None
    continuous_objective_bps_hz: np.ndarray | None = None


def sample_powers(b, s: np.ndarray) -> np.ndarray:
    """Jamming power of every sample, |b[n, t] @ s[n]|^2: b (N, T, M) or FactoredJamming, s (N, M) -> (N, T)."""
    if isinstance(b, FactoredJamming):
        return b.powers(s)
    return np.abs(np.matmul(b, s[:, :, None])[:, :, 0]) ** 2


def _normalised(power: np.ndarray) -> np.ndarray:
    total = power.sum(axis=1, keepdims=True)
    uniform = np.full_like(power, 1.0 / max(power.shape[1], 1))
    return np.where(total > 0, power / np.where(total > 0, total, 1.0), uniform)


def jamming_weights(b: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Weights of eq. (12), alpha_t = |b_t@s|^2 / sum_t' |b_t'@s|^2: (N, T), each row sums to 1.

    A slot whose samples all give zero jamming gets uniform weights (then B = 0 either way).
    Samples of several jammers (a FactoredJamming with ``groups``): eq. (12) within each jammer's samples, so
    each jammer's weights sum to 1 and s^H B s = sum_k sum_{t in k} alpha_t |b_t@s|^2 stands for the summed
    interference sum_k max_{t in k} |b_t@s|^2 (docs/p2_phases.md, "Several jammers").
    """
    power = sample_powers(b, s)
    groups = getattr(b, "groups", None)
    if groups is None:
        return _normalised(power)
    return np.concatenate([_normalised(power[:, sl]) for sl in group_slices(groups)], axis=1)


def worst_sample_power(b, power: np.ndarray) -> np.ndarray:
    """The worst sampled interference of each slot, (N,): max_t of the sample powers (N, T), or with several
    jammers (``b.groups``) the sum over jammers of each one's largest sample power."""
    groups = getattr(b, "groups", None)
    if not power.shape[1]:
        return np.zeros(len(power))
    if groups is None:
        return power.max(axis=1)
    return np.sum([power[:, sl].max(axis=1) for sl in group_slices(groups)], axis=0)


def weighted_jamming_matrix(b, alpha: np.ndarray) -> np.ndarray:
    """B = sum_t alpha_t conj(b_t) b_t^T (so s^H B s = sum_t alpha_t |b_t@s|^2): (N, M, M)."""
    if isinstance(b, FactoredJamming):
        return b.weighted_matrix(alpha)
    weighted = np.ascontiguousarray(np.swapaxes(np.conj(b) * alpha[:, :, None], 1, 2))
    return np.matmul(weighted, b)


def _rates(a, b, s, alpha):
    """(objective, worst) in bit/s/Hz for noise-normalised a (N, M), b (N, T, M)."""
    signal = np.abs(np.sum(a * s, axis=1)) ** 2
    power = sample_powers(b, s)
    weighted = np.sum(alpha * power, axis=1)
    worst = worst_sample_power(b, power)
    return rate_from_sinr_bps_hz(signal / (weighted + 1.0)), rate_from_sinr_bps_hz(signal / (worst + 1.0))


def worst_sample_rate_bps_hz(a, b, noise_w, s) -> np.ndarray:
    """log2(1 + |a@s|^2 / (max_t |b_t@s|^2 + noise)) per slot, for raw a (N, M), b (N, T, M),
    noise_w (N,) and s (N, M)."""
    a_n, b_n = _normalise(np.asarray(a, complex), np.asarray(b, complex), np.asarray(noise_w, float))
    return _rates(a_n, b_n, np.asarray(s, complex), np.zeros(b_n.shape[:2]))[1]


def _normalise(a, b, noise_w):
    root = np.sqrt(noise_w)
    if isinstance(b, FactoredJamming):
        return a / root[:, None], b.scaled(1.0 / root)
    return a / root[:, None], b / root[:, None, None]


def _check(a, b, noise_w):
    a = np.asarray(a)
    b = b if isinstance(b, FactoredJamming) else np.asarray(b)
    noise_w = np.asarray(noise_w, dtype=float)
    if a.ndim != 2 or a.shape[1] < 1:
        raise ConfigError(f"a must be (N, L+1), got {a.shape}")
    n_slots, m = a.shape
    if b.ndim != 3 or b.shape[0] != n_slots or b.shape[2] != m:
        raise ConfigError(f"b must be (N, T, L+1) = ({n_slots}, T, {m}), got {b.shape}")
    noise_w = np.broadcast_to(noise_w, (n_slots,))
    if not np.all(np.isfinite(noise_w)) or np.any(noise_w <= 0):
        raise ConfigError("noise_w must be finite and > 0")
    if isinstance(b, FactoredJamming):
        if not (np.all(np.isfinite(a)) and b.is_finite()):
            raise ConfigError("a and b must be finite")
        return a.astype(complex), b, noise_w
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ConfigError("a and b must be finite")
    return a.astype(complex), b.astype(complex), noise_w


def _sdr_solver(method: str, sdr_solver: str):
    """The P2.5 solve(A, B, noise) -> SdrResult for "sdr" (cvxpy) or "sdr_fast" (the structured IPM)."""
    if method == "sdr_fast":
        return solve_p25_ipm
    return lambda A, B, noise: solve_p25_cvxpy(A, B, noise, solver=sdr_solver)


def _bound_bps_hz(results) -> np.ndarray:
    return rate_from_sinr_bps_hz(np.array([r.value for r in results], dtype=float))


def design_phases(a, b, noise_w, settings: P2Settings, rng: np.random.Generator | None = None) -> PhaseDesign:
    """Design the IRS phases of N slots, (P2) / Algorithm 1.

    a: (N, L+1), b: (N, T, L+1) complex (W^0.5, powers included) or a FactoredJamming; noise_w: (N,) W.
    settings: the method (see the module docstring), Algorithm 1's stopping rule (mu1 in bit/s/Hz,
    the paper's 1e-3; max_alpha_iterations), the SDR's randomisations and solver, the slots whose
    SDR bound is recorded in sdr_bound_bps_hz and the solver of those bounds, the coordinate
    ascent's stopping rule and the max-min refinement's extra starts (:class:`P2Settings`).
    rng: generator for "random" and the randomisations (default: numpy.random.default_rng(0)).
    With L = 0 (no IRS) no solver is called.

    Alignment ("align", theta_l = angle(a_{L+1}) - angle(a_l)) maximises |a@s|^2 exactly and is
    optimal for P2.3 when the jamming does not depend on the phases (no reflected jamming); with
    reflected jamming P2.3 has no closed form in general, and "align" is the starting point of
    Algorithm 1 and a baseline.
    """
    start_time = time.perf_counter()
    if not isinstance(settings, P2Settings):
        raise ConfigError(f"settings must be a P2Settings, got {type(settings).__name__}")
    method = settings.method
    a, b, noise_w = _check(a, b, noise_w)
    rng = rng if rng is not None else np.random.default_rng(0)
    n_slots, m = a.shape
    idx_sdr = settings.sdr_slot_indices(n_slots)
    a_n, b_n = _normalise(a, b, noise_w)
    bounds = np.full(n_slots, np.nan)

    if m == 1 or method in ("align", "random"):
        if m == 1:
            s, status = np.ones((n_slots, 1), dtype=complex), "no_irs"
        elif method == "align":
            s, status = aligned_unit_modulus(a_n), "closed_form"
        else:
            s, status = unit_modulus_vector(rng.uniform(0.0, TWO_PI, (n_slots, m - 1))), "random"
        alpha = jamming_weights(b_n, s)
        iterations = np.zeros(n_slots, dtype=int)
        statuses = [status] * n_slots
    else:
        p23_method = "bcd" if method == "maxmin" else method
        s, alpha, iterations, statuses, sdr_results = _algorithm1(a_n, b_n, p23_method, settings, rng)
        if sdr_results is not None:
            bounds = _bound_bps_hz(sdr_results)
        if method == "maxmin":
            refined = design_maxmin_batched(a_n, b_n, phases_of(s),
                                            MaxminOptions(n_extra_starts=settings.maxmin_extra_starts))
            s, improved = refined.s, refined.improved
            alpha = jamming_weights(b_n, s)
            statuses = [st + "+maxmin_improved" if imp else st for st, imp in zip(statuses, improved)]

    if idx_sdr is not None and m > 1 and method == "maxmin":
        bounds[idx_sdr] = _maxmin_bounds(a_n, b_n, s, idx_sdr, settings.bound_method)
    elif idx_sdr is not None and m > 1 and method not in ("sdr", "sdr_fast"):
        bounds[idx_sdr] = _normalised_sdr_bounds(a_n, b_n, alpha, idx_sdr, settings.bound_method, settings.sdr_solver)

    theta, continuous_objective = None, None
    if settings.phase_bits is not None:            # P2.3 over the alphabet at the same weights alpha
        continuous_objective = _rates(a_n, b_n, s, alpha)[0]
        s, theta, capped = _p23_discrete(a_n, b_n, alpha, s, settings.phase_bits, settings.bcd_max_sweeps)
        statuses = [st + "+discrete_sweep_cap" if cap else st for st, cap in zip(statuses, capped)]
    objective, worst = _rates(a_n, b_n, s, alpha)
    return PhaseDesign(theta=phases_of(s) if theta is None else theta, s=s, objective_bps_hz=objective,
                       worst_sample_bps_hz=worst, alpha_iterations=iterations, sdr_bound_bps_hz=bounds,
                       status=statuses, time_s=time.perf_counter() - start_time, alpha=alpha, method=method,
                       phase_bits=settings.phase_bits, continuous_objective_bps_hz=continuous_objective)


def rounded_phase_design(a, b, noise_w, design: PhaseDesign, bits: int) -> PhaseDesign:
    """A continuous design's phases rounded to the b-bit alphabet, nothing re-optimised (the baseline
    ``quantised`` scheme): theta on {2 pi k / 2^b}, objective_bps_hz and worst_sample_bps_hz at the
    rounded phases with the design's own weights alpha, continuous_objective_bps_hz its objective
    before rounding, the SDR bounds kept (same weights: they bound the rounded phases too) and
    "+rounded" added to every status. a, b, noise_w as in :func:`design_phases` (the design's data)."""
    a, b, noise_w = _check(a, b, noise_w)
    a_n, b_n = _normalise(a, b, noise_w)
    theta = quantise_phases_rad(design.theta, bits)
    s = unit_modulus_vector(theta)
    objective, worst = _rates(a_n, b_n, s, design.alpha)
    return replace(design, theta=theta, s=s, objective_bps_hz=objective, worst_sample_bps_hz=worst,
                   status=[st + "+rounded" for st in design.status], phase_bits=bits,
                   continuous_objective_bps_hz=design.objective_bps_hz)


def _normalised_sdr_bounds(a_n, b_n, alpha, idx, bound_method, sdr_solver) -> np.ndarray:
    """log2(1 + P2.5 value) of the slots idx for noise-normalised data and weights alpha."""
    B = weighted_jamming_matrix(b_n[idx], alpha[idx])
    solve = _sdr_solver(bound_method, sdr_solver)
    return _bound_bps_hz([solve(signal_matrix(a_n[n]), B[i], 1.0) for i, n in enumerate(idx)])


def sdr_bounds_bps_hz(a, b, noise_w, alpha, slots, bound_method: str = "sdr_fast",
                      sdr_solver: str = "CLARABEL") -> np.ndarray:
    """The SDR bound log2(1 + P2.5 value) of P2.3 on the given slots, for weights alpha (N, T).

    a, b, noise_w as in :func:`design_phases`; returns (len(slots),) bit/s/Hz. With the alpha of a
    PhaseDesign it certifies how far that design's objective_bps_hz is from the relaxation.
    """
    a, b, noise_w = _check(a, b, noise_w)
    a_n, b_n = _normalise(a, b, noise_w)
    idx = np.asarray(list(slots), dtype=int).reshape(-1)
    return _normalised_sdr_bounds(a_n, b_n, np.asarray(alpha, dtype=float), idx, bound_method, sdr_solver)


def _maxmin_bounds(a_n, b_n, s, idx, bound_method) -> np.ndarray:
    """log2(1 + max-min SDR bound) of the slots idx at the phases s, noise-normalised data:
    "sdr_fast" the dual bound through the structured IPM, "sdr" the Charnes-Cooper SDP (cvxpy, SCS)."""
    options = MaxminBoundOptions(method="dual" if bound_method == "sdr_fast" else "charnes_cooper")
    factored = isinstance(b_n, FactoredJamming)
    return rate_from_sinr_bps_hz([maxmin_sdr_bound(a_n[n], b_n[n:n + 1] if factored else b_n[n], s[n], options).value
                                  for n in idx])


def maxmin_sdr_bounds_bps_hz(a, b, noise_w, s, slots, bound_method: str = "sdr_fast") -> np.ndarray:
    """The max-min SDR bound log2(1 + value) on the worst-sample rate, on the given slots.

    a, b, noise_w as in :func:`design_phases`; s (N, L+1) the phases whose worst samples the
    relaxation keeps (any s gives a valid bound; the design's own gives a tight subset);
    bound_method "sdr_fast" (dual bound by the IPM) or "sdr" (cvxpy). Returns (len(slots),)
    bit/s/Hz, >= the worst_sample_bps_hz of every design on those slots.
    """
    a, b, noise_w = _check(a, b, noise_w)
    a_n, b_n = _normalise(a, b, noise_w)
    idx = np.asarray(list(slots), dtype=int).reshape(-1)
    return _maxmin_bounds(a_n, b_n, np.asarray(s, dtype=complex), idx, bound_method)


def _algorithm1(a, b, method: str, settings: P2Settings, rng):
    """Algorithm 1 on noise-normalised data, batched; slots leave the batch when they converge.

    a (N, M), b (N, T, M) or a FactoredJamming; method: the P2.3 solver, "bcd", "sdr" or "sdr_fast";
    settings: its stopping rule (mu1, max_alpha_iterations), the SDR's randomisations (drawn from
    rng) and solver, the coordinate ascent's bcd_tol and bcd_max_sweeps.
    Returns s (N, M), alpha (N, T) of the last P2.3 solve, iterations (N,), statuses, and the list
    of the last SdrResult per slot for the SDR methods (else None).
    """
    mu1, max_iterations = settings.mu1, int(settings.max_alpha_iterations)
    n_slots = a.shape[0]
    s = aligned_unit_modulus(a)
    alpha = jamming_weights(b, s)
    previous = np.zeros(n_slots)                  # R_irs^(0) = 0
    iterations = np.zeros(n_slots, dtype=int)
    active = np.ones(n_slots, dtype=bool)
    sdr_results = [None] * n_slots if method in ("sdr", "sdr_fast") else None
    solve = _sdr_solver(method, settings.sdr_solver) if sdr_results is not None else None
    for iteration in range(1, max_iterations + 1):
        idx = np.flatnonzero(active)
        b_i = b[idx]
        alpha_i = jamming_weights(b_i, s[idx])
        if method == "bcd":
            s_i = _p23_bcd(a[idx], b_i, alpha_i, s[idx], settings.bcd_tol, settings.bcd_max_sweeps)
        else:
            s_i = np.empty_like(s[idx])
            for sl in _explicit_chunks(b_i):
                s_i[sl], results = solve_p23_sdr(a[idx[sl]], weighted_jamming_matrix(b_i[sl], alpha_i[sl]), 1.0,
                                                 settings.n_randomisations, rng, solve=solve)
                for n, result in zip(idx[sl], results):
                    sdr_results[n] = result
        s[idx] = s_i
        alpha[idx] = alpha_i
        iterations[idx] = iteration
        signal = np.abs(np.sum(a[idx] * s_i, axis=1)) ** 2
        rate = rate_from_sinr_bps_hz(signal / (np.sum(alpha_i * sample_powers(b[idx], s_i), axis=1) + 1.0))
        done = np.abs(rate - previous[idx]) <= mu1
        previous[idx] = rate
        active[idx[done]] = False
        if not np.any(active):
            break
    statuses = ["iteration_cap" if act else "converged" for act in active]
    return s, alpha, iterations, statuses, sdr_results


def _explicit_chunks(b) -> list[slice]:
    """Chunks of the slots of b (n, T, M) whose explicit B (n, M, M) and temporaries fit
    :data:`irs_lib.core.chunks.CHUNK_BUDGET_BYTES`."""
    n, _, m = b.shape
    return slot_chunks(n, chunk_size(3 * 16 * m * m))


def _p23_bcd(a, b, alpha, s_warm, tol, max_sweeps) -> np.ndarray:
    """P2.3 by coordinate ascent for the slots of a (n, M), b (n, T, M) with weights alpha (n, T): s (n, M).

    With a factored b whose explicit B does not pay (``FactoredJamming.explicit_fits``, L > 128 at
    T = 10^3) B stays an operator (:meth:`FactoredJamming.weighted`, O(n T) memory, no O(M^3)
    start); otherwise the explicit B, chunk by chunk, with the result of one batch.
    """
    if isinstance(b, FactoredJamming) and not b.explicit_fits:
        return solve_p23_bcd(a, b.weighted(alpha), 1.0, s_warm=s_warm, tol=tol, max_sweeps=max_sweeps).s
    return solve_p23_bcd_chunked(a, lambda sl: weighted_jamming_matrix(b[sl], alpha[sl]), 1.0, s_warm,
                                 _explicit_chunks(b), tol=tol, max_sweeps=max_sweeps).s


def _p23_discrete(a, b, alpha, s_continuous, bits: int, max_sweeps: int):
    """P2.3 over the b-bit alphabet for the slots of a (n, M), b (n, T, M) with weights alpha (n, T),
    from the rounded continuous solution s_continuous (n, M): (s (n, M), theta (n, L) on the alphabet,
    capped (n,) bool: the slot hit the sweep cap). B as in :func:`_p23_bcd`; a slot's result does not
    depend on the other slots (its ascent stops at a fixed point), so chunks need no extra sweeps."""
    n_slots, m = a.shape
    if m == 1:
        return s_continuous, np.zeros((n_slots, 0)), np.zeros(n_slots, dtype=bool)
    if isinstance(b, FactoredJamming) and not b.explicit_fits:
        results = [solve_p23_discrete(a, b.weighted(alpha), 1.0, s_continuous, bits, max_sweeps)]
    else:
        results = [solve_p23_discrete(a[sl], weighted_jamming_matrix(b[sl], alpha[sl]), 1.0, s_continuous[sl], bits,
                                      max_sweeps) for sl in _explicit_chunks(b)]
    s, theta, converged = (np.concatenate([getattr(r, f) for r in results]) for f in ("s", "theta_rad", "converged"))
    return s, theta, ~converged
