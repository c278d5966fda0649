"""Transmit power allocation for a fixed trajectory and fixed IRS phases: sub-problem (P1).

With the trajectory Q and the phases Gamma fixed, the rate of slot n is
log2(1 + p[n] * gain_per_w[n]), where ``gain_per_w[n] = g0[n] / (p_m g_m[n] + sigma^2)`` is the
SINR per watt of transmit power (1/W; the received signal power per watt over the jamming-plus-noise
power, eq. R0 of the paper). (P1) is

    max_p  (1/N) sum_n log2(1 + p[n] gain_per_w[n])
    s.t.   (1/N) sum_n p[n] <= p_avg_w,   0 <= p[n] <= p_max_w,

a concave problem whose optimum is the capped water-filling p[n] = clip(level - 1/gain[n], 0, p_max).

All solvers here work with powers divided by ``p_avg_w`` (x = p / p_avg, dimensionless) and with the
SNR at average power ``gain_per_w * p_avg_w``: raw gains are ~1e10 /W and raw powers ~1 W, the
scaled numbers are near 1.

Derivations: docs/p1_power.md.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cvxpy as cp
import numpy as np
from scipy.optimize import brentq

from irs_lib.core.errors import ConfigError, SolverError
from irs_lib.model.rate import rate_from_sinr_bps_hz


def _check_inputs(gain_per_w, p_avg_w: float, p_max_w: float) -> np.ndarray:
    gain = np.asarray(gain_per_w, dtype=float)
    if gain.ndim != 1 or gain.size == 0:
        raise ConfigError(f"gain_per_w must be a non-empty 1-D array, got shape {gain.shape}")
    if not np.all(np.isfinite(gain)) or np.any(gain < 0):
        raise ConfigError("gain_per_w must be finite and >= 0")
    if not (np.isfinite(p_avg_w) and p_avg_w > 0):
        raise ConfigError(f"p_avg_w must be finite and > 0, got {p_avg_w}")
    if not (np.isfinite(p_max_w) and p_max_w > 0):
        raise ConfigError(f"p_max_w must be finite and > 0, got {p_max_w}")
    return gain


def water_filling(gain_per_w, p_avg_w: float, p_max_w: float) -> np.ndarray:
    """Exact solution of (P1): capped water-filling.

    Parameters
    ----------
    gain_per_w: (N,) SINR per watt of each slot (1/W), >= 0.
    p_avg_w: average power budget (W), mean(p) <= p_avg_w.
    p_max_w: peak power (W), 0 <= p[n] <= p_max_w.

    Returns
    -------
    (N,) transmit power per slot (W): p[n] = clip(level - 1/gain[n], 0, p_max_w), with the water
    level found by `scipy.optimize.brentq` so that mean(p) = p_avg_w. Slots with gain 0 get 0 W.
    When the cap makes the average constraint slack (K * p_max <= N * p_avg, K the number of slots
    with positive gain) every slot with positive gain gets p_max_w.

    Internally x = p / p_avg_w and snr = gain * p_avg_w, so the root is found on numbers near 1; the
    level is then recomputed in closed form on the active set found by the root finder, which makes
    mean(p) = p_avg_w hold to rounding.
    """
    gain = _check_inputs(gain_per_w, p_avg_w, p_max_w)
    n_slots = gain.size
    cap = p_max_w / p_avg_w                      # peak power in units of the average power
    snr = gain * p_avg_w                          # SNR at average power, dimensionless
    positive = snr > 0
    x = np.zeros(n_slots)
    n_positive = int(np.count_nonzero(positive))
    if n_positive == 0:
        return x
    if n_positive * cap <= n_slots:               # the peak cap makes the average budget slack
        x[positive] = cap
        return x * p_avg_w

    inv = 1.0 / snr[positive]                     # water-filling "floor" of each useful slot

    def excess(level: float) -> float:
        return float(np.sum(np.clip(level - inv, 0.0, cap)) - n_slots)

    # Bracket: at level min(inv) no slot has power, excess = -N < 0. At level inv_(j) + cap, with
    # inv_(j) the (j+1)-th smallest floor and j + 1 = ceil(N / cap) <= K, the j + 1 best slots are
    # all capped, so excess >= (j + 1) cap - N >= 0. (max(inv) + cap would also do, but a hopeless
    # slot with a floor of 1e30 would then set brentq's tolerance.)
    ordered = np.sort(inv)
    j = min(int(np.ceil(n_slots / cap)) - 1, n_positive - 1)
    lo, hi = float(ordered[0]), float(ordered[j] + cap)
    level = brentq(excess, lo, hi, xtol=1e-15 * max(1.0, abs(hi)), rtol=4 * np.finfo(float).eps,
                   maxiter=500)
    # Closed-form polish on the active set: sum over free slots of (level - inv) = N - cap * #capped.
    raw = level - inv
    capped = raw >= cap
    free = (raw > 0) & ~capped
    if np.any(free):
        polished = (n_slots - cap * np.count_nonzero(capped) + inv[free].sum()) / np.count_nonzero(free)
        raw_p = polished - inv
        # accept the polish only if it keeps the same active set (it does unless at a kink)
        if np.array_equal(raw_p >= cap, capped) and np.array_equal((raw_p > 0) & ~capped, free):
            level = polished
    x[positive] = np.clip(level - inv, 0.0, cap)
    return x * p_avg_w


@lru_cache(maxsize=16)
def _p1_problem(n_useful: int):
    """(P1) over the K = n_useful slots with positive gain, in scaled units, built once per K.

    x = p / p_avg (dimensionless), inv_snr = 1 / (gain * p_avg), cap = p_max / p_avg. The objective
    uses log(1 + snr x) = log(snr) + log(inv_snr + x): the constant is dropped, which keeps the data
    bounded when the SNR is large (log(1 + 1e10 x) makes the conic solvers fail).
    """
    x = cp.Variable(n_useful, nonneg=True)
    inv_snr = cp.Parameter(n_useful, nonneg=True)
    cap = cp.Parameter(nonneg=True)
    budget = cp.Parameter(nonneg=True)
    objective = cp.Maximize(cp.sum(cp.log(inv_snr + x)))
    constraints = [cp.sum(x) <= budget, x <= cap]
    problem = cp.Problem(objective, constraints)
    if not problem.is_dcp(dpp=True):
        raise RuntimeError("P1 problem is not DPP")
    return problem, x, inv_snr, cap, budget


def power_cvxpy(gain_per_w, p_avg_w: float, p_max_w: float, solver: str = "CLARABEL") -> np.ndarray:
    """(P1) solved by a conic solver through cvxpy, for cross-checking `water_filling`.

    Same arguments and return value (W) as `water_filling`. Slots with gain 0 get 0 W (they add
    nothing to the rate); the others form a problem built once per their number K with
    `cp.Parameter` (DPP) in scaled units and re-solved. Raises SolverError("P1", status) unless the
    solver reports `cp.OPTIMAL`. The solution is clipped to [0, p_max_w] (interior-point iterates sit
    a solver tolerance inside the bounds).
    """
    gain = _check_inputs(gain_per_w, p_avg_w, p_max_w)
    useful = gain > 0
    p = np.zeros(gain.size)
    if not np.any(useful):
        return p
    problem, x, inv_snr, cap, budget = _p1_problem(int(np.count_nonzero(useful)))
    inv_snr.value = 1.0 / (gain[useful] * p_avg_w)
    cap.value = p_max_w / p_avg_w
    budget.value = float(gain.size)
    try:
        problem.solve(solver=solver, warm_start=False)
    except cp.SolverError as exc:
        raise SolverError("P1", "solver_error", str(exc)) from exc
    if problem.status != cp.OPTIMAL:
        raise SolverError("P1", str(problem.status))
    p[useful] = np.clip(np.asarray(x.value, dtype=float), 0.0, cap.value) * p_avg_w
    return p


def p1_objective_bps_hz(p_w, gain_per_w) -> float:
    """Objective of (P1): (1/N) sum_n log2(1 + p[n] gain_per_w[n]) in bit/s/Hz (R0 at fixed Q, Gamma).

    p_w: (N,) power (W); gain_per_w: (N,) SINR per watt (1/W, :func:`irs_lib.model.rate.sinr_per_w`).
    """
    return float(np.mean(rate_from_sinr_bps_hz(np.asarray(p_w, dtype=float) * np.asarray(gain_per_w, dtype=float))))


@dataclass(frozen=True)
class KktResiduals:
    """Karush-Kuhn-Tucker residuals of a (P1) solution, all relative (dimensionless).

    The marginal rate of slot n is m[n] = gain[n] / (1 + p[n] gain[n]) (1/W, in nats per watt);
    at the optimum there is a multiplier lam >= 0 (1/W) with m = lam on slots with 0 < p < p_max,
    m <= lam where p = 0 and m >= lam where p = p_max, and lam * (p_avg - mean(p)) = 0.

    Attributes
    ----------
    multiplier_per_w: the estimated lam (1/W): the mean marginal over the free slots; 0 when the
        budget is slack; otherwise (no free slot) the smallest value allowed by the capped slots.
    stationarity: max |m - lam| / lam over free slots (0 if none).
    zero_power: max (m - lam)_+ / lam over slots with p = 0.
    capped: max (lam - m)_+ / lam over slots with p = p_max.
    primal: max of (mean(p) - p_avg)_+ / p_avg, (-p)_+ / p_max and (p - p_max)_+ / p_max.
    complementarity: lam * |p_avg - mean(p)| / (lam * p_avg) when lam > 0, else 0.
    """

    multiplier_per_w: float
    stationarity: float
    zero_power: float
    capped: float
    primal: float
    complementarity: float

    def max(self) -> float:
        """Largest residual."""
        return max(self.stationarity, self.zero_power, self.capped, self.primal, self.complementarity)


def kkt_residuals(p_w, gain_per_w, p_avg_w: float, p_max_w: float, rel_tol: float = 1e-9) -> KktResiduals:
    """KKT residuals of a candidate solution p_w (N,) (W) of (P1); see `KktResiduals`.

    A slot counts as at a bound when it lies within rel_tol * p_max_w of it.
    """
    gain = _check_inputs(gain_per_w, p_avg_w, p_max_w)
    p = np.asarray(p_w, dtype=float)
    if p.shape != gain.shape:
        raise ConfigError(f"p_w has shape {p.shape}, gain_per_w {gain.shape}")
    marginal = gain / (1.0 + p * gain)
    at_zero = p <= rel_tol * p_max_w
    at_cap = p >= (1.0 - rel_tol) * p_max_w
    free = ~at_zero & ~at_cap
    mean_p = float(p.mean())
    budget_slack = mean_p < p_avg_w * (1.0 - 1e3 * rel_tol)
    if budget_slack:
        lam = 0.0
    elif np.any(free):
        lam = float(marginal[free].mean())
    elif np.any(at_cap):
        lam = float(marginal[at_cap].min())
    else:
        lam = float(marginal.max())
    scale = lam if lam > 0 else max(float(marginal.max()), np.finfo(float).tiny)
    stationarity = float(np.max(np.abs(marginal[free] - lam)) / scale) if np.any(free) else 0.0
    zero_power = float(np.max(np.maximum(marginal[at_zero] - lam, 0.0)) / scale) if np.any(at_zero) else 0.0
    capped = float(np.max(np.maximum(lam - marginal[at_cap], 0.0)) / scale) if np.any(at_cap) else 0.0
    primal = max(max(mean_p - p_avg_w, 0.0) / p_avg_w,
                 float(np.max(np.maximum(-p, 0.0))) / p_max_w,
                 float(np.max(np.maximum(p - p_max_w, 0.0))) / p_max_w)
    complementarity = abs(p_avg_w - mean_p) / p_avg_w if lam > 0 else 0.0
    return KktResiduals(lam, stationarity, zero_power, capped, primal, complementarity)
