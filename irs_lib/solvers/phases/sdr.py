"""Semidefinite relaxation of (P2.3): the paper's Charnes-Cooper SDP (P2.5) and rank-one recovery.

(P2.4) lifts s to V = s s^H (diag(V) = 1) and drops rank(V) = 1; with k = 1 / (tr(B V) + sigma^2)
and V_tilde = k V the ratio becomes the SDP

    (P2.5)  max_{V_tilde, k}  tr(A V_tilde)
            s.t.  diag(V_tilde) = k (all L+1 entries),  tr(B V_tilde) + k sigma^2 = 1,
                  V_tilde >= 0 (Hermitian PSD),  k >= 0.

Its optimum is an upper bound on the SINR of (P2.3) and equals it when the optimal V has rank one.
`solve_p25_cvxpy` solves it with a conic solver through cvxpy (problem built once per size with
`cp.Parameter`s, re-solved per slot); `recover_unit_modulus` turns V into unit-modulus phases
(leading eigenvector, then Gaussian randomisation); `solve_p23_sdr` does both for N slots with any
P2.5 solver of the signature solve(A, B, noise) -> SdrResult.

Scaling: the caller's A, B and noise may be in watts (~1e-12). Before the solver sees them, B and
noise are divided by tr(B) + noise (so V_tilde = I / (tr B + noise), k = 1 / (tr B + noise) is
feasible with entries of size one) and A by that factor times the value of a good feasible point
(`feasible_lower_bound`), so the scaled optimum is >= 1 and near it. (Scaling by an upper bound
such as the pencil eigenvalue lambda_max(A, B + noise/M I) is no good: with strong low-rank
jamming it exceeds the value by 1e4 and Clarabel then stops "optimal" 0.2 % low.) Results are
mapped back to the caller's units.

Derivations: docs/p2_phases.md.
"""

from __future__ import annotations

import time
import warnings
from functools import lru_cache
from typing import Callable

import cvxpy as cp
import numpy as np

from irs_lib.core.errors import ConfigError, SolverError
from irs_lib.solvers.phases.result import SdrResult
from irs_lib.solvers.phases.unit_modulus import project_unit_modulus, ratio, signal_matrix

#: Default solver options. Clarabel's default gap tolerance 1e-8 stalls ("AlmostSolved", i.e.
#: optimal_inaccurate) on ~4 % of small instances with a rank-one optimum; at 1e-7 none failed in
#: 160 test instances and the value stayed within 8e-7 (relative, from below) of SCS at 1e-8.
CLARABEL_OPTIONS = {"tol_gap_abs": 1e-7, "tol_gap_rel": 1e-7}
SCS_OPTIONS = {"eps_abs": 1e-8, "eps_rel": 1e-8, "max_iters": 200_000}
DEFAULT_OPTIONS = {"CLARABEL": CLARABEL_OPTIONS, "SCS": SCS_OPTIONS}


def _hermitian(X: np.ndarray) -> np.ndarray:
    return 0.5 * (X + np.conj(np.swapaxes(X, -1, -2)))


@lru_cache(maxsize=1)     # its compiled data grow as m^4 (19 MB at m = 17): one size kept
def _p25_problem(m: int):
    """(P2.5) for M = L + 1, built once: Hermitian Parameters A, B, a scalar Parameter noise."""
    A = cp.Parameter((m, m), hermitian=True)
    B = cp.Parameter((m, m), hermitian=True)
    noise = cp.Parameter(nonneg=True)
    V_tilde = cp.Variable((m, m), hermitian=True)
    k = cp.Variable(nonneg=True)
    scale = cp.real(cp.trace(B @ V_tilde)) + k * noise == 1
    constraints = [V_tilde >> 0, cp.real(cp.diag(V_tilde)) == k, scale]
    problem = cp.Problem(cp.Maximize(cp.real(cp.trace(A @ V_tilde))), constraints)
    if not problem.is_dcp(dpp=True):
        raise RuntimeError("P2.5 problem is not DPP")
    return problem, A, B, noise, V_tilde, k, scale


def feasible_lower_bound(A: np.ndarray, B: np.ndarray, noise: float) -> float:
    """A value of (P2.5) attained by a feasible point, > 0 unless A = 0: the best ratio of V = I and
    of V = s s^H for s the unit-modulus projections of the leading eigenvector of A (the
    signal-aligned phases when A = conj(a) a^T) and of the leading eigenvector of the pencil
    (A, B + (noise / M) I) (on the torus ||s||^2 = M, so s^H B s + noise = s^H (B + noise / M I) s).

    A, B (M, M) Hermitian PSD, noise > 0; used to scale A so that the scaled optimum is >= 1.
    """
    m = A.shape[0]
    C = B + (noise / m) * np.eye(m)
    L_inv = np.linalg.inv(np.linalg.cholesky(C))
    pencil_vec = np.conj(L_inv.T) @ np.linalg.eigh(_hermitian(L_inv @ A @ np.conj(L_inv.T)))[1][:, -1]
    s = project_unit_modulus(np.stack([np.linalg.eigh(A)[1][:, -1], pencil_vec]))
    identity = np.real(np.trace(A)) / (np.real(np.trace(B)) + noise)
    return float(max(identity, np.max(ratio(s, A, B, noise))))


def _check_slot(A, B, noise):
    A = np.asarray(A, dtype=complex)
    B = np.asarray(B, dtype=complex)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or B.shape != A.shape:
        raise ConfigError(f"A and B must be (M, M) and equal in shape; got {A.shape}, {B.shape}")
    if not (np.isfinite(noise) and noise > 0):
        raise ConfigError(f"noise must be finite and > 0, got {noise}")
    return _hermitian(A), _hermitian(B), float(noise)


def solve_p25_cvxpy_any_status(A: np.ndarray, B: np.ndarray, noise: float, solver: str = "CLARABEL",
                               solver_options: dict | None = None) -> tuple[SdrResult | None, str]:
    """Solve (P2.5) for one slot with cvxpy and return (result, status) whatever the status.

    The one cvxpy formulation of P2.5 (built once per size, :func:`_p25_problem`); the benchmark
    uses it to report non-optimal statuses. result is None when the solver raised or returned no
    value; otherwise an :class:`SdrResult` in the caller's units (see :func:`solve_p25_cvxpy`).
    """
    A, B, noise = _check_slot(A, B, noise)
    m = A.shape[0]
    beta = 1.0 / (np.real(np.trace(B)) + noise)
    lower = feasible_lower_bound(A, B, noise)
    if lower <= 0:   # no signal at all
        return SdrResult(0.0, np.eye(m, dtype=complex), beta, "optimal", 0.0, 0, 0.0), cp.OPTIMAL
    gamma = beta / lower
    problem, A_par, B_par, noise_par, V_tilde, k, scale = _p25_problem(m)
    A_par.value = _hermitian(gamma * A)
    B_par.value = _hermitian(beta * B)
    noise_par.value = beta * noise
    options = dict(DEFAULT_OPTIONS.get(solver, {}) if solver_options is None else solver_options)
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():       # "solution may be inaccurate": the status says so
            warnings.simplefilter("ignore", UserWarning)
            problem.solve(solver=solver, warm_start=False, **options)
    except cp.SolverError as exc:
        return None, f"solver_error: {exc}"
    elapsed = time.perf_counter() - start
    status = str(problem.status)
    if problem.value is None or V_tilde.value is None or k.value is None or not np.isfinite(problem.value):
        return None, status
    value_scaled = float(problem.value)
    dual = scale.dual_value
    dual_scaled = abs(float(np.real(dual))) if dual is not None else float("nan")
    gap = abs(value_scaled - dual_scaled) / max(1.0, abs(value_scaled))
    k_scaled = float(k.value)
    V = _hermitian(np.asarray(V_tilde.value, dtype=complex) / k_scaled)
    iterations = int(problem.solver_stats.num_iters) if problem.solver_stats.num_iters is not None else -1
    return SdrResult(value=value_scaled * lower, V=V, k=k_scaled * beta, status=status,
                     duality_gap=gap, iterations=iterations, solve_time_s=elapsed), status


def solve_p25_cvxpy(A: np.ndarray, B: np.ndarray, noise: float, solver: str = "CLARABEL",
                    solver_options: dict | None = None) -> SdrResult:
    """Solve (P2.5) for one slot with cvxpy.

    A: (M, M) Hermitian PSD signal matrix (conj(a) a^T); B: (M, M) Hermitian PSD weighted jamming;
    noise: noise power, same units as A and B. solver: any cvxpy SDP solver ("CLARABEL", "SCS");
    solver_options: passed to the solver (default: `DEFAULT_OPTIONS` for the solver, if any).

    Returns an SdrResult in the caller's units: value (the SDR bound on the SINR), V = V_tilde / k
    (diag 1), k, status, duality_gap (|value - dual value| relative, from the multiplier of the
    normalisation constraint, whose optimum equals the value), iterations, solve_time_s.
    Raises SolverError("P2", status) unless the status is `cp.OPTIMAL`.
    """
    result, status = solve_p25_cvxpy_any_status(A, B, noise, solver, solver_options)
    if result is None or status != cp.OPTIMAL:
        raise SolverError("P2", status, solver)
    return result


def recover_unit_modulus(V: np.ndarray, A: np.ndarray, B: np.ndarray, noise: float,
                         n_randomisations: int, rng: np.random.Generator | None) -> np.ndarray:
    """Unit-modulus s (last entry 1) from a relaxed solution V of (P2.5).

    V: (M, M) Hermitian PSD (V = V_tilde / k); A, B, noise: the slot's data, used to score
    candidates by the true P2.3 ratio s^H A s / (s^H B s + noise). Candidates: the projection of the
    leading eigenvector (optimal when V has rank one), then n_randomisations draws xi ~ CN(0, V)
    projected to unit modulus; the best is returned. The phases are theta_i = angle(v_i / v_{L+1}),
    i = 1..L (the paper prints v_{N+1}, n = 1..L). rng is required when n_randomisations > 0.
    """
    V = _hermitian(np.asarray(V, dtype=complex))
    A = np.asarray(A, dtype=complex)
    B = np.asarray(B, dtype=complex)
    eigval, eigvec = np.linalg.eigh(V)
    candidates = [eigvec[:, -1]]
    if n_randomisations > 0:
        if rng is None:
            raise ConfigError("recover_unit_modulus needs an rng for Gaussian randomisation")
        m = V.shape[0]
        z = (rng.standard_normal((n_randomisations, m))
             + 1j * rng.standard_normal((n_randomisations, m))) / np.sqrt(2.0)
        xi = (z * np.sqrt(np.clip(eigval, 0.0, None))) @ eigvec.T     # rows ~ CN(0, V)
        candidates.extend(xi)
    s = project_unit_modulus(np.stack(candidates))
    values = ratio(s, A, B, noise)
    return s[int(np.argmax(values))]


def solve_p23_sdr(a: np.ndarray, B: np.ndarray, noise, n_randomisations: int,
                  rng: np.random.Generator | None,
                  solve: Callable[[np.ndarray, np.ndarray, float], SdrResult] | None = None):
    """(P2.3) for N slots through the SDR: solve (P2.5) per slot, then `recover_unit_modulus`.

    a: (N, M) signal vectors; B: (N, M, M) weighted jamming; noise: (N,) or scalar;
    solve: a P2.5 solver solve(A, B, noise) -> SdrResult (default `solve_p25_cvxpy` with Clarabel).
    Returns (s (N, M), results: list of N SdrResult).
    """
    a = np.asarray(a, dtype=complex)
    noise = np.broadcast_to(np.asarray(noise, dtype=float), a.shape[:1])
    solve = solve or solve_p25_cvxpy
    s = np.empty_like(a)
    results = []
    for n in range(a.shape[0]):
        A_n = signal_matrix(a[n])
        result = solve(A_n, B[n], float(noise[n]))
        s[n] = recover_unit_modulus(result.V, A_n, B[n], float(noise[n]), n_randomisations, rng)
        results.append(result)
    return s, results
