"""Max-min IRS phase design (beyond the paper), batched over slots, and its SDR certificate.

Problem (one slot; noise-normalised data, so every ratio is an SINR):

    (P2-mm)  max_theta  min_{t = 1..T}  |a @ s|^2 / (|b_t @ s|^2 + 1),   s = [e^{j theta}, 1] in C^{L+1}

a = a[n] (L+1,) is the GN link vector and b_t = b[n, t] (L+1,) the link vector of jammer sample t,
both with the transmit powers included and divided by sqrt(noise power) (what
:mod:`irs_lib.solvers.phases.algorithm1` passes to its solvers); log2(1 + the objective) is
PhaseDesign.worst_sample_bps_hz. Algorithm 1 of the paper replaces the min by the eq.
(12)-weighted mean (P2.3), which is >= the min for any weights in the simplex, so its solution
only approximates (P2-mm).

Method (`design_maxmin_batched`)
--------------------------------
The min is smoothed in log units: with ell_t = log(|b_t @ s|^2 + 1),

    F_beta(theta) = log |a @ s|^2 - (1/beta) log sum_t exp(beta ell_t)
                  in [log worst SINR - log(T)/beta, log worst SINR],

a smooth lower bound of the log of the (P2-mm) objective. It is maximised by L-BFGS through a
continuation in the sharpness beta (`DEFAULT_BETAS`, 4 to 4096; the settings are one
`MaxminOptions`), for all slots (and starts) at once: the iterates of P problems are one (P, L)
array, the two-loop recursion and the backtracking (Armijo) line search run on all rows
together. Each row climbs the beta ladder at its own pace: it moves to the next beta when one
iteration gained less than stage_tol log(T)/beta (a fraction of the smoothing error), keeping
its curvature pairs (F_beta changes little between neighbouring betas), and leaves the batch
after the last one. Every evaluation uses all T samples: with the factored jammer vectors
(:class:`irs_lib.model.jamming_samples.FactoredJamming`) the amplitudes b_t @ s of all slots are
one (N, L) @ (L, T) product and the gradient one (N, T) @ (T, L) product, O(N T L) an evaluation
(no (N, T, L+1) or (N, L+1, L+1) array, nothing O(L^3); memory O(N (T + L)); measured times in
docs/p2_phases.md, "Measured costs").
Every evaluated point is scored by its true worst sample over all T (which the evaluation gives
for free) and replaces the incumbent of its row only if it is better, so the result is never
worse than the start theta0 on the worst sample (monotone by construction).

Why not an active set of the worst samples: at the paper's IRS-M deployment the max-min design
equalises the jamming of hundreds of samples (at max-min optima of 4 slots checked, 23-59
samples were within 1 % of the worst and 230-430 within 10 %; in all 100 slots every sample's
jamming was above half the worst), so a few dozen samples miss binding ones, and the full
factored product costs little more than gathering a few hundred vectors.
Element-wise ascent on the exact min was not used: with many samples active at once a single
phase can rarely raise all of them, so it can stall at a kink of the min.

Optional extra starts (``MaxminOptions.n_extra_starts``): the solutions of P2.3 against each of
the k samples that jam hardest at theta0 alone (max |a@s|^2 / (|b_t@s|^2 + 1), by the exact
coordinate ascent of :mod:`irs_lib.solvers.phases.bcd`). Each start adds one L-BFGS row per slot
(k starts: about k + 1 times the cost, plus their P2.3 solves). (P2-mm) has local maxima on
i.i.d. channels, where they matter (at L = 4-16 a single start ended up to 0.44 bit/s/Hz below
the best of five); in line of sight they gained nothing measurable (IRS-M, L = 100, 2 extra
starts: +2e-5 bit/s/Hz), so the default is 0.

Certificate (`maxmin_sdr_bound`)
--------------------------------
The SDR of (P2-mm) lifts s to V = s s^H and drops rank(V) = 1:

    (P2-mm-SDR)  max_{V, t}  t   s.t.  tr(A V) >= t (tr(B_k V) + 1), k in K,
                                       V >= 0 (Hermitian PSD), diag(V) = 1,

A = conj(a) a^T, B_k = conj(b_k) b_k^T (the lifting of P2.4/P2.5). Its value bounds (P2-mm) from
above. Dropping samples only enlarges the feasible set, so with K a subset of the T samples (by
default the `DEFAULT_BOUND_SAMPLES` worst at the design) the value is still an upper bound on
the max-min over all T samples: the SDP stays small. Three ways to compute it:

* "charnes_cooper" (default): the min of ratios with a common numerator is tr(A V) / max_k
  (tr(B_k V) + 1); with X = kappa V, kappa = 1 / max_k (...) (as P2.5 does for one ratio) it is the
  single SDP  max tr(A X)  s.t.  tr(B_k X) + kappa <= 1 (k in K), diag(X) = kappa, X >= 0,
  kappa >= 0, solved once by cvxpy (exact, no bisection).
* "bisection": the quasi-convex form above, bisection on t with the feasibility SDP (built once
  per slot with t a cp.Parameter, re-solved): max tau s.t. tr(A V) - t (tr(B_k V) + 1) >= tau,
  tau <= 1; t is feasible iff tau* >= 0. Slower (~20 solves); kept as a cross-check.
* "dual": by Lagrange duality (strong: the SDP is strictly feasible) the value equals the
  minimum over weights lambda in the simplex of h(lambda), the P2.5 value with
  B = sum_k lambda_k B_k, and every lambda gives a certified upper bound. P2.5 is solved by the
  structured interior-point method (`irs_lib.solvers.phases.ipm`, O(L^3) a step, against O(L^6) for a
  general conic solver through cvxpy), lambda starts from the smoothed min's multipliers at s
  (lambda_k ~ pi_k / (|b_k@s|^2 + 1), pi the softmax weights at beta = 4096) and is improved by
  trust-region cutting planes (each relaxed solution V_i gives h(lambda) >=
  tr(A V_i) / sum_k lambda_k (tr(B_k V_i) + 1); the model's minimiser is a small LP), keeping the
  smallest bound. The only practical option at L = 100 (at most ``dual_solves`` P2.5 solves,
  O(L^3) an iteration each): at IRS-M (L = 100, K = 32) 20 solves left 0.002-0.006 dB to the
  design; on i.i.d. channels with L = 6-12 it stayed 0.1-0.8 dB above the exact relaxation (the
  cutting planes converge slowly there).

cvxpy sees well-scaled data: the jamming and the noise divided by d = the worst jamming plus
noise at the design, and A by d times the design's worst SINR, so every constraint is of size
one at the design and the scaled optimum is >= 1 (tooling notes: in raw units the conic solvers
return wrong "optimal" answers). The default solver is SCS: Clarabel stopped "optimal_inaccurate"
on 3 of 6 i.i.d. problems tried (L = 6, T = 20; on all 6 with its default tolerances), where SCS
at 1e-8 was optimal and agreed with the bisection.
Statuses other than cp.OPTIMAL raise irs_lib.core.errors.SolverError("P2", status). The settings
of a bound are one `MaxminBoundOptions`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache

import cvxpy as cp
import numpy as np
from scipy.optimize import linprog

from irs_lib.core.errors import ConfigError, SolverError
from irs_lib.core.selection import top_k_stable
from irs_lib.core.units import linear_to_db
from irs_lib.model.gains import unit_modulus_vector
from irs_lib.model.jamming_samples import FactoredJamming
from irs_lib.solvers.phases.bcd import bcd_maximise_ratio
from irs_lib.solvers.phases.ipm import solve_p25_ipm
from irs_lib.solvers.phases.sdr import DEFAULT_OPTIONS
from irs_lib.solvers.phases.unit_modulus import (
    aligned_unit_modulus,
    phases_of,
    project_unit_modulus,
    signal_matrix,
)

#: Sharpness stages of the smoothed min (log units), 4 to 4096: log(T)/beta = 0.0017 nats
#: (0.007 dB) at the last one for T = 1000. Starting low matters on i.i.d. channels: over 72 slots
#: (L = 4-16, 4 extra starts) a ladder from 32 ended up to 0.053 bit/s/Hz below the five-start
#: per-slot reference of tests/solvers/phases/reference_maxmin.py (6 slots by more than 1e-3), the
#: ladder from 4 at most 0.0018 below (2 slots); in line of sight the low stages cost about one
#: iteration each.
DEFAULT_BETAS = tuple(4.0 * 2.0**k for k in range(11))
#: Stage rule (`MaxminOptions.stage_tol`). At IRS-M (N = L = 100, T = 1000, from Algorithm 1's
#: phases, mean worst-sample rate 0.9729 bit/s/Hz), mean rate and L-BFGS iterations a slot (the
#: cost is linear in them): 0.01 -> 1.0849 (36), 0.003 -> 1.0855 (50), 0.001 -> 1.0857 (68; every
#: slot at or above the per-slot reference), 0.0003 -> 1.0857 (107).
DEFAULT_STAGE_TOL = 1e-3
DEFAULT_STAGE_ITER = 50
DEFAULT_MAX_ITER = 400
#: Samples kept in the SDR certificate (the worst at the design).
DEFAULT_BOUND_SAMPLES = 32
_MEMORY = 8            # L-BFGS pairs kept
_ARMIJO = 1e-4
_BACKTRACKS = 30
_FIRST_STEP_RAD = 0.1  # largest phase change of the first (steepest-descent) step
_START_BATCH_ENTRIES = 1 << 23   # entries of the (M, M) matrices of the extra starts held at once (128 MiB)
BOUND_METHODS = ("charnes_cooper", "bisection", "dual")


@dataclass(frozen=True)
class MaxminOptions:
    """Settings of `design_maxmin_batched` (module docstring, "Method").

    betas: increasing sharpness stages of the smoothed min (log units). A slot moves to the next
    stage when one L-BFGS iteration raised F_beta by less than stage_tol log(T+1)/beta (nats;
    log(T)/beta is the smoothing error), after stage_iter iterations in the stage, or when
    max|grad| < gtol (1/rad); max_iter caps its iterations over all stages. n_extra_starts: P2.3
    solutions against the k samples jamming hardest at theta0, as further starts (each multiplies
    the cost). chunk_slots: slots solved together; the memory is O(chunk (T + memory L)) a start
    (no O(L^2) array per slot, nothing O(L^3)).
    """

    betas: tuple = DEFAULT_BETAS
    stage_tol: float = DEFAULT_STAGE_TOL
    stage_iter: int = DEFAULT_STAGE_ITER
    max_iter: int = DEFAULT_MAX_ITER
    n_extra_starts: int = 0
    gtol: float = 1e-7
    chunk_slots: int = 256

    def __post_init__(self):
        betas = np.asarray(self.betas, dtype=float)
        if betas.ndim != 1 or betas.size == 0 or not np.all(betas > 0) or np.any(np.diff(betas) <= 0):
            raise ConfigError(f"MaxminOptions.betas must be positive and increasing, got {self.betas!r}")
        for name, low in (("stage_iter", 1), ("max_iter", 0), ("n_extra_starts", 0), ("chunk_slots", 1)):
            if getattr(self, name) < low:
                raise ConfigError(f"MaxminOptions.{name} must be >= {low}, got {getattr(self, name)!r}")
        if not (self.stage_tol >= 0 and self.gtol >= 0):
            raise ConfigError(f"MaxminOptions.stage_tol and gtol must be >= 0, got {self.stage_tol!r}, {self.gtol!r}")


@dataclass(frozen=True)
class MaxminBoundOptions:
    """Settings of `maxmin_sdr_bound` (module docstring, "Certificate").

    n_samples: how many of the samples jamming hardest at the design the relaxation keeps (None:
    all T; any subset gives a valid bound). method: one of BOUND_METHODS, "charnes_cooper" (one
    cvxpy SDP), "bisection" (cvxpy, ~20 feasibility SDPs) or "dual" (P2.5 by
    irs_lib.solvers.phases.ipm for weighted jamming, at most dual_solves solves, the first with the
    smoothed-min multipliers at the design at sharpness dual_beta; None: start from the LP).
    solver, solver_options: the cvxpy solver and its options (default:
    :data:`irs_lib.solvers.phases.sdr.DEFAULT_OPTIONS` of the solver). rel_tol: relative width of the
    bisection bracket, and of the dual's bound-to-model gap at which it stops.
    """

    n_samples: int | None = DEFAULT_BOUND_SAMPLES
    method: str = "charnes_cooper"
    solver: str = "SCS"
    solver_options: dict | None = None
    rel_tol: float = 1e-4
    dual_solves: int = 20
    dual_beta: float | None = DEFAULT_BETAS[-1]

    def __post_init__(self):
        if self.method not in BOUND_METHODS:
            raise ConfigError(f"MaxminBoundOptions.method must be one of {BOUND_METHODS}, got {self.method!r}")
        if self.n_samples is not None and self.n_samples < 0:
            raise ConfigError(f"MaxminBoundOptions.n_samples must be >= 0 or None, got {self.n_samples!r}")
        if not self.rel_tol > 0:
            raise ConfigError(f"MaxminBoundOptions.rel_tol must be > 0, got {self.rel_tol!r}")
        if self.dual_solves < 1:
            raise ConfigError(f"MaxminBoundOptions.dual_solves must be >= 1, got {self.dual_solves!r}")


@dataclass(frozen=True)
class MaxminResult:
    """Result of `design_maxmin_batched` for N slots.

    s: (N, L+1) unit modulus, last entry 1; theta: (N, L) radians in [0, 2 pi).
    worst_sinr: (N,) min_t |a@s|^2 / (|b_t@s|^2 + 1) over all T samples (linear SINR, noise units).
    start_worst_sinr: (N,) the same at theta0; worst_sinr >= start_worst_sinr always.
    improved: (N,) bool, worst_sinr > start_worst_sinr.
    iterations: (N,) L-BFGS iterations summed over stages and starts.
    time_s: wall time (s).
    """

    s: np.ndarray
    theta: np.ndarray
    worst_sinr: np.ndarray
    start_worst_sinr: np.ndarray
    improved: np.ndarray
    iterations: np.ndarray
    time_s: float


@dataclass(frozen=True)
class MaxminBound:
    """Upper bound of one slot's (P2-mm) by its SDR (`maxmin_sdr_bound`).

    value: bound on max_s min_t SINR (linear, noise units); value_db: 10 log10(value).
    samples: indices of the samples kept (the bound holds for all T samples).
    method: "charnes_cooper", "bisection" or "dual"; status: solver status of the last solve;
    solves: number of SDP solves; solve_time_s: wall time (s).
    """

    value: float
    value_db: float
    samples: np.ndarray
    method: str
    status: str
    solves: int
    solve_time_s: float

    def gap_db(self, achieved_sinr: float) -> float:
        """bound - achieved in dB of SINR (>= 0 up to solver tolerance)."""
        return float(self.value_db - linear_to_db(max(float(achieved_sinr), 1e-300)))


# ---------------------------------------------------------------------------------------------
# jammer vectors, dense (N, T, L+1) or factored


class _Jammer:
    """The T jammer vectors of P problems (rows), each row a slot of b: the amplitudes b_t @ s and
    the adjoint sum_t c_t b_t[:L] as single matrix products when b is a FactoredJamming (the
    conjugated sample factors are stored once, contiguous)."""

    def __init__(self, b, slot_of: np.ndarray):
        self.n_rows = slot_of.size
        self.factored = isinstance(b, FactoredJamming)
        if self.factored:
            self.h_mr_conj = np.ascontiguousarray(b.f_mr)   # (T, L): the cascade factors conj(h_mr) of the paper's form
            self.h_mr_conj_t = np.ascontiguousarray(self.h_mr_conj.T)     # (L, T)
            self.h_ru = b.h_ru[slot_of]                                    # (P, L)
            self.h_mu = b.h_mu[slot_of]                                    # (P, T)
        else:
            self.b = np.asarray(b)[slot_of]                                # (P, T, L+1)

    def _take(self, x: np.ndarray, rows: np.ndarray) -> np.ndarray:
        return x if rows.size == self.n_rows else x[rows]        # rows: all rows in order, or a subset

    def amplitudes(self, s: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """b[row, t] @ s for s (p, L+1): (p, T)."""
        if self.factored:
            reflected = (self._take(self.h_ru, rows) * s[:, :-1]) @ self.h_mr_conj_t
            return reflected + self._take(self.h_mu, rows) * s[:, -1:]
        return np.matmul(self._take(self.b, rows), s[:, :, None])[:, :, 0]

    def reflected_adjoint(self, c: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """sum_t c[p, t] b[row, t, :L] for c (p, T): (p, L)."""
        if self.factored:
            return (c @ self.h_mr_conj) * self._take(self.h_ru, rows)
        return np.matmul(c[:, None, :], self._take(self.b, rows)[:, :, :-1])[:, 0, :]


def _amplitudes(b, s: np.ndarray) -> np.ndarray:
    """b[n, t] @ s[n]: (N, T)."""
    if isinstance(b, FactoredJamming):
        return b.amplitudes(s)
    return np.matmul(b, s[:, :, None])[:, :, 0]


def _sample_vectors(b, slots: np.ndarray, samples: np.ndarray) -> np.ndarray:
    """b[slots[p], samples[p, k]] as a dense (P, K, L+1) array."""
    if isinstance(b, FactoredJamming):
        refl = b.f_mr[samples] * b.h_ru[slots][:, None, :]
        return np.concatenate([refl, b.h_mu[slots[:, None], samples][..., None]], axis=-1)
    return np.asarray(b)[slots[:, None], samples]


def worst_sample_sinr(a: np.ndarray, b, s: np.ndarray) -> np.ndarray:
    """min_t |a@s|^2 / (|b_t@s|^2 + 1): a (N, L+1), b (N, T, L+1) or FactoredJamming (noise-normalised),
    s (N, L+1) -> (N,) linear SINR (|a@s|^2 when T = 0)."""
    u = np.sum(a * s, axis=1)
    signal = u.real**2 + u.imag**2
    if b.shape[1] == 0:
        return signal
    w = _amplitudes(b, s)
    return signal / ((w.real**2 + w.imag**2).max(axis=1) + 1.0)


def _smoothed(theta: np.ndarray, a: np.ndarray, jammer: _Jammer, rows: np.ndarray, beta: np.ndarray):
    """-F_beta (see the module docstring), its gradient, and the true worst SINR, for p rows.

    theta (p, L), a (p, L+1) the rows' signal vectors, jammer: the rows' jammer vectors, beta (p,).
    Returns f (p,), g (p, L), worst (p,). d|c@s|^2 / d theta_l = -2 Im(conj(c@s) c_l s_l).
    """
    s = unit_modulus_vector(theta)
    u = np.sum(a * s, axis=1)
    w = jammer.amplitudes(s, rows)
    signal = u.real**2 + u.imag**2
    den = w.real**2 + w.imag**2 + 1.0
    top = den.max(axis=1)
    log_top = np.log(top)
    beta = np.broadcast_to(np.asarray(beta, dtype=float), log_top.shape)
    pi = np.exp(beta[:, None] * (np.log(den) - log_top[:, None]))
    total = pi.sum(axis=1)
    pi /= total[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):      # no signal: f = inf, never accepted
        f = log_top + np.log(total) / beta - np.log(signal)
        d_signal = np.imag(np.conj(u)[:, None] * a[:, :-1] * s[:, :-1]) / signal[:, None]
    d_den = np.imag(jammer.reflected_adjoint((pi / den) * np.conj(w), rows) * s[:, :-1])
    return f, 2.0 * (d_signal - d_den), signal / top


# ---------------------------------------------------------------------------------------------
# batched L-BFGS


def _two_loop(g, S, Y, rho, gamma):
    """L-BFGS product H g for P rows at once: g (P, L), S, Y (P, m, L) oldest first, rho (P, m)
    (0 for empty pairs, which then drop out), gamma (P,) initial scaling."""
    q = g.copy()
    m = S.shape[1]
    alpha = np.empty(rho.shape)
    for i in range(m - 1, -1, -1):
        alpha[:, i] = rho[:, i] * np.einsum("pl,pl->p", S[:, i], q)
        q -= alpha[:, i, None] * Y[:, i]
    r = gamma[:, None] * q
    for i in range(m):
        beta = rho[:, i] * np.einsum("pl,pl->p", Y[:, i], r)
        r += S[:, i] * (alpha[:, i] - beta)[:, None]
    return r


def _lbfgs(fun, x0: np.ndarray, on_eval, stage_tol: np.ndarray, stage_iter: int, gtol: float,
           max_iter: int, memory: int = _MEMORY) -> tuple[np.ndarray, np.ndarray]:
    """Minimise P independent smooth functions at once by L-BFGS with backtracking (Armijo), each
    through a sequence of stages k = 0, 1, ... (the continuation in beta).

    fun(x (p, L), rows (p,), stage (p,)) -> (f (p,), g (p, L), aux (p,)) evaluates the problems
    `rows` at x in their current stages; on_eval(rows, x, aux) sees every evaluated point. A row
    moves to its next stage when one iteration decreased f by less than stage_tol[k] (k its
    stage), after stage_iter iterations in the stage, when max|g| < gtol or when the line search
    failed; the curvature pairs are kept across stages (the functions change little from one to
    the next). A row stops after its last stage or max_iter iterations in all.
    Returns x (P, L) and the iterations (P,).
    """
    P, L = x0.shape
    n_stages = len(stage_tol)
    rows = np.arange(P)
    x = np.array(x0, dtype=float)
    stage = np.zeros(P, dtype=int)
    f, g, aux = fun(x, rows, stage)
    on_eval(rows, x, aux)
    S = np.zeros((P, memory, L))
    Y = np.zeros((P, memory, L))
    rho = np.zeros((P, memory))
    gamma = np.ones(P)
    paired = np.zeros(P, dtype=bool)
    iterations = np.zeros(P, dtype=int)
    in_stage = np.zeros(P, dtype=int)
    running = np.isfinite(f) & np.all(np.isfinite(g), axis=1)
    for _ in range(max_iter):
        idx = np.flatnonzero(running)
        if idx.size == 0:
            break
        gi = g[idx]
        d = -_two_loop(gi, S[idx], Y[idx], rho[idx], gamma[idx])
        slope = np.einsum("pl,pl->p", gi, d)
        steep = ~(slope < 0.0)
        d[steep] = -gi[steep]
        slope[steep] = -np.einsum("pl,pl->p", gi[steep], gi[steep])
        g_max = np.max(np.abs(gi), axis=1)
        step = np.where(paired[idx] & ~steep, 1.0, np.minimum(1.0, _FIRST_STEP_RAD / np.maximum(g_max, 1e-300)))
        x_new, f_new, g_new = x[idx].copy(), f[idx].copy(), gi.copy()
        ok = np.zeros(idx.size, dtype=bool)
        pend = np.arange(idx.size)
        for _ in range(_BACKTRACKS):
            xt = x[idx[pend]] + step[pend, None] * d[pend]
            ft, gt, at = fun(xt, idx[pend], stage[idx[pend]])
            on_eval(idx[pend], xt, at)
            accept = ft <= f[idx[pend]] + _ARMIJO * step[pend] * slope[pend]
            sel = pend[accept]
            x_new[sel], f_new[sel], g_new[sel], ok[sel] = xt[accept], ft[accept], gt[accept], True
            pend = pend[~accept]
            if pend.size == 0:
                break
            step[pend] *= 0.5
        sv = x_new - x[idx]
        yv = g_new - gi
        sy = np.einsum("pl,pl->p", sv, yv)
        yy = np.einsum("pl,pl->p", yv, yv)
        ss = np.einsum("pl,pl->p", sv, sv)
        upd = ok & (sy > 1e-10 * np.sqrt(ss * yy))
        u = idx[upd]
        S[u, :-1], Y[u, :-1], rho[u, :-1] = S[u, 1:], Y[u, 1:], rho[u, 1:]
        S[u, -1], Y[u, -1], rho[u, -1] = sv[upd], yv[upd], 1.0 / sy[upd]
        gamma[u] = sy[upd] / yy[upd]
        paired[u] = True
        decrease = f[idx] - f_new
        x[idx], f[idx], g[idx] = x_new, f_new, g_new
        iterations[idx] += 1
        in_stage[idx] += 1
        advance = (~ok | (np.max(np.abs(g_new), axis=1) < gtol) | (decrease < stage_tol[stage[idx]])
                   | (in_stage[idx] >= stage_iter))
        nxt = idx[advance]
        stage[nxt] += 1
        in_stage[nxt] = 0
        running[nxt[stage[nxt] >= n_stages]] = False
        nxt = nxt[stage[nxt] < n_stages]
        if nxt.size:                                   # the new stage's f and g at the same x
            f[nxt], g[nxt], aux_n = fun(x[nxt], nxt, stage[nxt])
    return x, iterations


# ---------------------------------------------------------------------------------------------
# the design


def _check_inputs(a, b, theta0):
    a = np.asarray(a, dtype=complex)
    if not isinstance(b, FactoredJamming):
        b = np.asarray(b, dtype=complex)
    theta0 = np.asarray(theta0, dtype=float)
    if a.ndim != 2 or b.ndim != 3 or b.shape[0] != a.shape[0] or b.shape[2] != a.shape[1]:
        raise ConfigError(f"need a (N, L+1), b (N, T, L+1); got {a.shape}, {b.shape}")
    if theta0.shape != (a.shape[0], a.shape[1] - 1) or not np.all(np.isfinite(theta0)):
        raise ConfigError(f"theta0 must be finite (N, L) = ({a.shape[0]}, {a.shape[1] - 1}), got {theta0.shape}")
    return a, b, theta0


def design_maxmin_batched(a, b, theta0, options: MaxminOptions = MaxminOptions()) -> MaxminResult:
    """Maximise the worst sampled SINR (P2-mm) of N slots from theta0 (see the module docstring).

    a: (N, L+1) signal vectors; b: (N, T, L+1) jammer vectors or a FactoredJamming, both
    noise-normalised (SINR units); theta0: (N, L) start phases (rad), e.g. Algorithm 1's.
    options: the stages, stopping rules, extra starts and chunking (:class:`MaxminOptions`).

    The result is never worse than theta0 on the worst of all T samples; slots without signal
    (a = 0), without samples (T = 0) or without IRS (L = 0) keep theta0.
    """
    start_time = time.perf_counter()
    a, b, theta0 = _check_inputs(a, b, theta0)
    n_slots, m = a.shape
    s_best = unit_modulus_vector(theta0)
    start_worst = worst_sample_sinr(a, b, s_best)
    best = start_worst.copy()
    iterations = np.zeros(n_slots, dtype=int)
    work = np.flatnonzero(start_worst > 0) if (m > 1 and b.shape[1] > 0) else np.zeros(0, dtype=int)
    k_extra = min(int(options.n_extra_starts), b.shape[1])
    for lo in range(0, work.size, int(options.chunk_slots)):
        chunk = work[lo:lo + int(options.chunk_slots)]
        starts = [theta0[chunk]]
        if k_extra > 0:
            starts += _harmful_sample_starts(a, b, chunk, s_best[chunk], k_extra)
        n_chunk = chunk.size
        slot_of = np.tile(chunk, len(starts))
        a_p, jammer = a[slot_of], _Jammer(b, slot_of)
        x = np.concatenate(starts, axis=0)
        row_best = np.full(slot_of.size, -np.inf)       # set by the first evaluation
        x_best = x.copy()

        def on_eval(rows, x_rows, worst):
            better = worst > row_best[rows]
            row_best[rows[better]] = worst[better]
            x_best[rows[better]] = x_rows[better]

        betas_arr = np.asarray(options.betas, dtype=float)
        x, its = _lbfgs(lambda th, rows, stage: _smoothed(th, a_p[rows], jammer, rows, betas_arr[stage]),
                        x, on_eval, options.stage_tol * np.log(b.shape[1] + 1.0) / betas_arr,
                        int(options.stage_iter), options.gtol, int(options.max_iter))
        np.add.at(iterations, slot_of, its)
        pick = np.argmax(row_best.reshape(len(starts), n_chunk), axis=0)          # best start per slot
        rows = pick * n_chunk + np.arange(n_chunk)
        better = row_best[rows] > best[chunk]
        best[chunk[better]] = row_best[rows[better]]
        s_best[chunk[better]] = unit_modulus_vector(x_best[rows[better]])
    s_best[:, :-1] /= np.abs(s_best[:, :-1])
    return MaxminResult(s=s_best, theta=phases_of(s_best), worst_sinr=best, start_worst_sinr=start_worst,
                        improved=best > start_worst, iterations=iterations,
                        time_s=time.perf_counter() - start_time)


def _harmful_sample_starts(a, b, chunk, s, k) -> list[np.ndarray]:
    """k start phase sets (each (n, L)): for the k samples with the most jamming power at s, the
    P2.3 solution against that sample alone (B = conj(b_t) b_t^T): exact coordinate ascent
    (`bcd_maximise_ratio`) from the better of the aligned phases and the projected generalised
    eigenvector, which for a rank-one B is (Sherman-Morrison, noise 1)
    conj(a) - conj(b_t) (b_t @ conj(a)) / (1/M + |b_t|^2): O(M) instead of a linear solve.
    The dense B of a start is (M, M), so the starts are solved _START_BATCH_ENTRIES / M^2 at a time.
    """
    power = np.abs(_amplitudes(b[chunk], s)) ** 2
    top = top_k_stable(power, k)                                             # (n, k)
    n, m = chunk.size, a.shape[1]
    slots = np.repeat(chunk, k)
    v = _sample_vectors(b, slots, top.reshape(-1, 1))[:, 0, :]                # (n k, M)
    a_r = a[slots]
    projection = np.sum(v * np.conj(a_r), axis=1) / (1.0 / m + np.sum(np.abs(v) ** 2, axis=1))
    eig = np.conj(a_r) - np.conj(v) * projection[:, None]
    candidates = np.stack([aligned_unit_modulus(a_r), project_unit_modulus(eig)])     # (2, n k, M)
    value = np.abs(np.sum(a_r * candidates, axis=2)) ** 2 / (np.abs(np.sum(v * candidates, axis=2)) ** 2 + 1.0)
    s0 = candidates[np.argmax(value, axis=0), np.arange(n * k)]
    out = np.empty((n * k, m - 1))
    step = max(1, _START_BATCH_ENTRIES // (m * m))
    for lo in range(0, n * k, step):
        sl = slice(lo, lo + step)
        B = np.conj(v[sl])[:, :, None] * v[sl][:, None, :]
        out[sl] = phases_of(bcd_maximise_ratio(a_r[sl], B, 1.0, s0[sl]).s)
    return list(out.reshape(n, k, m - 1).transpose(1, 0, 2))


# ---------------------------------------------------------------------------------------------
# the SDR certificate


def _slot_samples(b_slot, s: np.ndarray, n_samples: int | None):
    """Dense (K, L+1) vectors of the K = n_samples samples jamming hardest at s (all when None) and
    their indices. b_slot: (T, L+1) or a one-slot FactoredJamming."""
    if isinstance(b_slot, FactoredJamming):
        if b_slot.shape[0] != 1:
            raise ConfigError("a FactoredJamming passed as b_slot must hold one slot")
        amp = b_slot.amplitudes(s[None])[0]
    else:
        b_slot = np.asarray(b_slot, dtype=complex)
        amp = b_slot @ s
    n_all = amp.size
    k = n_all if n_samples is None else min(int(n_samples), n_all)
    idx = np.sort(np.argsort(-np.abs(amp), kind="stable")[:k])
    if isinstance(b_slot, FactoredJamming):
        return _sample_vectors(b_slot, np.zeros(1, dtype=int), idx[None])[0], idx
    return b_slot[idx], idx


def maxmin_sdr_bound(a_slot, b_slot, s=None, options: MaxminBoundOptions = MaxminBoundOptions()) -> MaxminBound:
    """Upper bound on the (P2-mm) value of one slot by its SDR (module docstring, "Certificate").

    a_slot: (L+1,) signal vector; b_slot: (T, L+1) jammer vectors or a one-slot FactoredJamming,
    both noise-normalised. s: (L+1,) the design whose worst samples are kept (default: the
    signal-aligned phases). options: the samples kept, the method and its solver
    (:class:`MaxminBoundOptions`).
    Returns a MaxminBound (value in linear SINR; value_db). Raises SolverError("P2", status) when a
    cvxpy solve is not cp.OPTIMAL.
    """
    method = options.method
    start_time = time.perf_counter()
    a_slot = np.asarray(a_slot, dtype=complex).reshape(-1)
    m = a_slot.size
    s = aligned_unit_modulus(a_slot) if s is None else np.asarray(s, dtype=complex).reshape(-1)
    if s.size != m or (not isinstance(b_slot, FactoredJamming) and np.shape(b_slot)[-1] != m):
        raise ConfigError("a_slot, b_slot and s must have L+1 entries")
    vectors, idx = _slot_samples(b_slot, s, options.n_samples)
    if vectors.shape[0] == 0 or m == 1:
        # no samples: the max of |a@s|^2 is (sum |a_l|)^2; no IRS: s = [1] (the kept samples' min)
        if vectors.shape[0] == 0:
            value = float(np.sum(np.abs(a_slot)) ** 2)
        else:
            value = float(abs(a_slot[0]) ** 2 / (np.max(np.abs(vectors[:, 0]) ** 2) + 1.0))
        return MaxminBound(value, float(linear_to_db(max(value, 1e-300))), idx, method, "closed_form", 0,
                           time.perf_counter() - start_time)
    # the value attained by V = s s^H (or by the aligned phases when better, e.g. no signal at s)
    s_low = max((s, aligned_unit_modulus(a_slot)),
                key=lambda x: abs(a_slot @ x) ** 2 / np.max(np.abs(vectors @ x) ** 2 + 1.0))
    lower = float(abs(a_slot @ s_low) ** 2 / np.max(np.abs(vectors @ s_low) ** 2 + 1.0))
    if not lower > 0:                   # no signal at all
        return MaxminBound(0.0, -np.inf, idx, method, "no_signal", 0, time.perf_counter() - start_time)
    if method == "dual":
        value, status, solves = _dual_bound(a_slot, vectors, s_low, options.rel_tol, options.dual_solves,
                                            options.dual_beta)
    else:
        d = float(abs(a_slot @ s_low) ** 2 / lower)       # the worst den there: scaled to 1
        A_s = signal_matrix(a_slot) / (d * lower)
        b_s = vectors / np.sqrt(d)
        solver = options.solver
        solver_options = _solver_options(solver, options.solver_options)
        if method == "charnes_cooper":
            value_s, status, solves = _charnes_cooper(A_s, b_s, 1.0 / d, solver, solver_options)
        else:
            value_s, status, solves = _bisection(A_s, b_s, 1.0 / d, solver, solver_options, options.rel_tol)
        value = value_s * lower
    return MaxminBound(float(value), float(linear_to_db(value)), idx, method, status, solves,
                       time.perf_counter() - start_time)


def _solver_options(solver: str, options: dict | None) -> dict:
    if options is not None:
        return dict(options)
    return dict(DEFAULT_OPTIONS.get(solver, {}))


def _real_parts(vectors: np.ndarray):
    """(Re B_k, Im B_k) flattened row-major, B_k = conj(b_k) b_k^T: (K, m^2) each, so that
    tr(B_k X) = Re_k . vec(Re X) + Im_k . vec(Im X) for Hermitian X (vec row-major)."""
    B = np.conj(vectors)[:, :, None] * vectors[:, None, :]
    k = vectors.shape[0]
    return np.real(B).reshape(k, -1), np.imag(B).reshape(k, -1)


def _traces(B_re, B_im, X):
    return B_re @ cp.vec(cp.real(X), order="C") + B_im @ cp.vec(cp.imag(X), order="C")


def _solve(problem, solver: str, options: dict) -> str:
    try:
        problem.solve(solver=solver, warm_start=False, **options)
    except cp.SolverError as exc:
        raise SolverError("P2", "solver_error", f"{solver}: {exc}") from exc
    if problem.status != cp.OPTIMAL:
        raise SolverError("P2", str(problem.status), f"{solver}, max-min SDR")
    return str(problem.status)


@lru_cache(maxsize=1)     # its compiled data grow as m^4, like P2.5's (sdr.py): one size kept
def _charnes_cooper_problem(m: int, k: int):
    """The Charnes-Cooper SDP of (P2-mm-SDR) for M = m, K = k, built once (DPP Parameters)."""
    A = cp.Parameter((m, m), hermitian=True)
    B_re = cp.Parameter((k, m * m))
    B_im = cp.Parameter((k, m * m))
    noise = cp.Parameter(nonneg=True)
    X = cp.Variable((m, m), hermitian=True)
    kappa = cp.Variable(nonneg=True)
    constraints = [X >> 0, cp.real(cp.diag(X)) == kappa, _traces(B_re, B_im, X) + noise * kappa <= 1]
    problem = cp.Problem(cp.Maximize(cp.real(cp.trace(A @ X))), constraints)
    if not problem.is_dcp(dpp=True):
        raise RuntimeError("max-min SDR problem is not DPP")
    return problem, A, B_re, B_im, noise


def _charnes_cooper(A_s, b_s, noise_s, solver, options):
    problem, A, B_re, B_im, noise = _charnes_cooper_problem(A_s.shape[0], b_s.shape[0])
    A.value = 0.5 * (A_s + np.conj(A_s.T))
    B_re.value, B_im.value = _real_parts(b_s)
    noise.value = noise_s
    status = _solve(problem, solver, options)
    return float(problem.value), status, 1


def _bisection(A_s, b_s, noise_s, solver, options, rel_tol):
    """Bisection on t of (P2-mm-SDR) in the scaled units (value >= 1 there: V = s s^H gives 1)."""
    m = A_s.shape[0]
    B_re, B_im = _real_parts(b_s)
    t = cp.Parameter(nonneg=True)
    tau = cp.Variable()
    V = cp.Variable((m, m), hermitian=True)
    signal = cp.real(cp.trace(A_s @ V))
    constraints = [V >> 0, cp.real(cp.diag(V)) == 1, tau <= 1,
                   signal - t * (_traces(B_re, B_im, V) + noise_s) >= tau]
    problem = cp.Problem(cp.Maximize(tau), constraints)
    solves, status = 0, "optimal"

    def feasible(value: float) -> bool:
        nonlocal solves, status
        t.value = value
        status = _solve(problem, solver, options)
        solves += 1
        return float(tau.value) >= 0.0

    lo, hi = 1.0, 2.0                      # t = 1 is attained (V = s s^H); double until infeasible
    while feasible(hi):
        lo, hi = hi, 2.0 * hi
    while hi - lo > rel_tol * lo:
        mid = 0.5 * (lo + hi)
        if feasible(mid):
            lo = mid
        else:
            hi = mid
    return hi, status, solves


def _dual_bound(a_slot, vectors, s, rel_tol, max_solves, beta=None):
    """min over weights lambda in the simplex of h(lambda) = the P2.5 value with B = sum_k lambda_k
    conj(b_k) b_k^T (noise-normalised data), by Kelley's cutting planes.

    Every h(lambda) is certified by irs_lib.solvers.phases.ipm and bounds (P2-mm-SDR) from above; the
    smallest found is returned. Every solve's V_i (PSD, unit diagonal) gives h(lambda) >=
    c_i / (lambda . d_i) with c_i = tr(A V_i), d_ik = tr(B_k V_i) + 1, so
    min_lambda max_i c_i / (lambda . d_i) = 1 / (max tau s.t. lambda . d_i / c_i >= tau, an LP)
    is a lower bound on the SDR value, and its minimiser is the next lambda. Stops when bound and
    model agree to rel_tol, or after max_solves solves. V_0 = s s^H starts the model.
    Returns (bound, status of its solve, solves).
    """


    A = signal_matrix(a_slot)
    k = vectors.shape[0]

    def cut(V):
        signal = float(np.real(a_slot @ V @ np.conj(a_slot)))
        den = np.real(np.einsum("ki,ij,kj->k", vectors, V, np.conj(vectors))) + 1.0
        return den / signal

    cuts = [cut(np.outer(s, np.conj(s)))]
    best, status, solves = np.inf, "", 0
    lam_best, radius = None, 1.0
    cost = np.r_[np.zeros(k), -1.0]
    while solves < max_solves:
        lp_result = linprog(cost, A_ub=np.c_[-np.array(cuts), np.ones(len(cuts))], b_ub=np.zeros(len(cuts)),
                            A_eq=np.r_[np.ones(k), 0.0][None], b_eq=[1.0], bounds=[(0, None)] * k + [(None, None)],
                            method="highs")
        if lp_result.status != 0:
            raise SolverError("P2", f"linprog status {lp_result.status}", "max-min SDR dual weights")
        model = 1.0 / lp_result.x[-1]                     # lower bound on the SDR value
        if np.isfinite(best) and best - model <= rel_tol * best:
            break
        lam = lp_result.x[:k]
        if solves == 0 and beta is not None:       # first: the smoothed min's multipliers at s
            den = np.abs(vectors @ s) ** 2 + 1.0                    # alpha_t ~ pi_t / den_t
            lam = np.exp(beta * (np.log(den) - np.log(den.max()))) / den
        elif lam_best is not None:                   # the model's minimiser within a box around the best
            box = [(max(0.0, lam_k - radius), lam_k + radius) for lam_k in lam_best] + [(None, None)]
            lp_result = linprog(cost, A_ub=np.c_[-np.array(cuts), np.ones(len(cuts))], b_ub=np.zeros(len(cuts)),
                                A_eq=np.r_[np.ones(k), 0.0][None], b_eq=[1.0], bounds=box, method="highs")
            if lp_result.status == 0:
                lam = lp_result.x[:k]
        lam = np.clip(lam, 0.0, None)
        lam /= lam.sum()
        result = solve_p25_ipm(A, (np.conj(vectors).T * lam) @ vectors, 1.0)
        solves += 1
        if result.value < best:
            best, status, lam_best = float(result.value), result.status, lam
            radius = min(1.0, 2.0 * radius)
        else:
            radius *= 0.5
        cuts.append(cut(result.V))
    return best, status, solves
