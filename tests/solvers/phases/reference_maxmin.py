"""An independent per-slot max-min refinement, the reference of the batched one
(:mod:`irs_lib.solvers.phases.maxmin`): per slot, from theta0 and the P2.3 solutions against the
samples that jam hardest there, scipy's L-BFGS-B on the smoothed worst-sample log-SINR for each
sharpness in turn; the best worst sample over every stage and start. Used by
tests/solvers/phases/test_maxmin.py and benchmarks/bench_maxmin.py.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from irs_lib.model.gains import unit_modulus_vector
from irs_lib.solvers.phases.bcd import solve_p23_bcd
from irs_lib.solvers.phases.maxmin import worst_sample_sinr
from irs_lib.solvers.phases.unit_modulus import phases_of


def _reference_objective(theta, a, b, beta):
    """-F_beta of one slot and its gradient: theta (L,), a (L+1,), b (T, L+1) noise-normalised."""
    s = unit_modulus_vector(theta)
    u, w = a @ s, b @ s
    log_den = np.log(np.abs(w) ** 2 + 1.0)
    weights = np.exp(beta * (log_den - log_den.max()))
    smax = log_den.max() + np.log(weights.sum()) / beta
    weights /= weights.sum()
    d_signal = -2.0 * np.imag(np.conj(u) * a[:-1] * s[:-1]) / abs(u) ** 2
    d_den = -2.0 * np.imag((weights / np.exp(log_den) * np.conj(w)) @ b[:, :-1] * s[:-1])
    return -(np.log(abs(u) ** 2) - smax), -(d_signal - d_den)


def reference_maxmin(a, b, theta0, n_extra_starts=4, betas=(4.0, 16.0, 64.0, 256.0, 1024.0)):
    """a (N, L+1), b (N, T, L+1) dense, noise-normalised; theta0 (N, L). Returns (s (N, L+1), worst
    SINR (N,)) of the best point found, never below theta0's worst sample."""
    s0 = unit_modulus_vector(theta0)
    best = worst_sample_sinr(a, b, s0)
    s_best = s0.copy()
    k = min(n_extra_starts, b.shape[1])
    top = np.argsort(-np.abs(np.matmul(b, s0[:, :, None])[:, :, 0]) ** 2, axis=1, kind="stable")[:, :k]
    b_top = b[np.arange(len(a))[:, None], top].reshape(len(a) * k, -1)
    extra = solve_p23_bcd(np.repeat(a, k, axis=0), np.conj(b_top)[:, :, None] * b_top[:, None, :], 1.0).s
    starts = np.concatenate([s0[:, None], extra.reshape(len(a), k, -1)], axis=1)
    for n in range(len(a)):
        for start in starts[n]:
            theta = phases_of(start)
            for beta in betas:
                theta = minimize(_reference_objective, theta, args=(a[n], b[n], beta), jac=True,
                                 method="L-BFGS-B", options={"maxiter": 300}).x
                value = worst_sample_sinr(a[n:n + 1], b[n:n + 1], unit_modulus_vector(theta)[None])[0]
                if value > best[n]:
                    best[n], s_best[n] = value, unit_modulus_vector(theta)
    return s_best, best
