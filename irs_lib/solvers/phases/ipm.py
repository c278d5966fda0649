"""Structured primal-dual interior-point method for the Charnes-Cooper SDR (P2.5): "sdr_fast".

Problem (one slot, n = L + 1)
-----------------------------
A = conj(a) a^T (rank one, Hermitian PSD), B Hermitian PSD (n x n), noise sigma > 0 (same power
units as A and B, e.g. W). P2.5 is

    (P2.5)  max_{X, x}  tr(A X)
            s.t.  diag(X) = x 1          (n equalities; X = V_tilde, x = k)
                  tr(B X) + sigma x = 1
                  X >= 0 (Hermitian PSD),  x >= 0.

Its optimal value is the optimum of the relaxed ratio max tr(A V)/(tr(B V) + sigma) over V >= 0,
diag(V) = 1 (P2.4 without the rank constraint), an upper bound on the SINR of P2.3.

Dual (derivation)
-----------------
Multipliers u_i for X_ii - x = 0 and t for 1 - tr(B X) - sigma x = 0 give the Lagrangian

    tr(A X) - sum_i u_i (X_ii - x) + t (1 - tr(B X) - sigma x)
        = t - tr((t B + diag(u) - A) X) + x (1^T u - sigma t).

Its supremum over X >= 0, x >= 0 is finite (and equal to t) iff Z := t B + diag(u) - A >= 0 and
z := sigma t - 1^T u >= 0, so the dual has n + 1 variables and one n x n LMI:

    (D2.5)  min_{t, u}  t   s.t.  Z = t B + diag(u) - A >= 0,   z = sigma t - 1^T u >= 0.

For feasible points t - tr(A X) = <Z, X> + z x >= 0 (weak duality). Both problems are strictly
feasible (X = I/(tr B + sigma) = x I; u = c 1 with c > lambda_max(A) and sigma t > n c), so strong
duality holds, the optimal t is the P2.5 value, and at the optimum Z X = 0, z x = 0. Any (t, u)
with Z >= 0 and z >= 0 certifies value <= t; any V >= 0 with diag(V) = 1 gives
value >= tr(A V)/(tr(B V) + sigma).

Method
------
Both problems are one SDP over the cone (n x n Hermitian PSD) x R_+: primal blocks (X, x), dual
slacks (Z, z), constraint operator

    calA(X, x) = (tr(B X) + sigma x,  X_11 - x, ..., X_nn - x) = (1, 0, ..., 0),
    calA^T(t, u) = (t B + diag(u),  sigma t - 1^T u).

An infeasible-start primal-dual path-following method with the HKM direction and Mehrotra's
predictor-corrector. With W = Z^{-1}, residuals r_p = b - calA(X, x), R_D = t B + diag(u) - A - Z,
r_z = sigma t - 1^T u - z, and the linearised complementarity dX Z + X dZ = R_C, dx z + x dz = r_c,
eliminating dZ = dt B + diag(du) + R_D, dz = sigma dt - 1^T du + r_z and
dX = G W - X (dt B + diag(du)) W (G = R_C - X R_D), dx = g - (x/z)(sigma dt - 1^T du)
(g = (r_c - x r_z)/z) leaves the Schur-complement system M [dt; du] = calA(G W, g) - r_p with the
(n+1) x (n+1) real matrix

    M_00 = Re tr(B X B W) + sigma^2 x / z
    M_0j = Re (X B W)_jj - sigma x / z
    M_ij = Re (X_ij W_ji) + x / z        (a Hadamard product X o W^T)

so a step costs a few n x n matrix products and factorisations, O(n^3), against O(n^6) for a
solver that puts the vectorised PSD cone into its KKT system.

Step lengths: the largest alpha with X + alpha dX >= 0 is 1/max(0, -lambda_min(L^{-1} dX L^{-H}))
(X = L L^H). For n > _EXACT_MAX_N lambda_min is estimated by Rayleigh-Ritz on a block Krylov
space (block of 4 vectors; 2 levels for the predictor, whose step only sets the centring
parameter, and 3 levels for the corrector, started from the predictor's Ritz vector), which costs
O(n^2) a vector and never underestimates lambda_min, so the step can only be too long: every new
iterate is checked by a Cholesky factorisation (which the next iteration needs anyway) and the
step is shrunk by _SHRINK where it fails. step_rule="eig" computes lambda_min by a full
eigenvalue decomposition instead (slower; used to cross-check). Once the dual residual is at
rounding level (1e-14) it is dropped from the Newton system, which saves two products.

Scaling and start
-----------------
Before the solve, A, B and sigma are divided by d = tr(B) + sigma (tr B_s + sigma_s = 1), and A
further by sqrt(ell ub), the geometric middle of a lower bound ell (the better of the feasible
points V = I and V = s s^H with s phase-aligned with a: exact in line of sight) and an upper bound
ub (the smaller of the trace relaxation tr V = n, close when a high-rank V nulls the jammer, and
sum_ij |A_ij| / (jamming floor + sigma), close in line of sight, where the jamming floor
tr B - sum_{i != j} |B_ij| <= tr(B V) is positive because the direct jammer path dominates), so
the scaled value is near 1 in both regimes. The scaled x* = 1/(tr(B_s V*) + sigma_s) lies between
about 1 and x_max = 1/(floor_s + sigma_s): x_max ~ 1 in line of sight, 1/sigma_s when the jammer
can be nulled (i.i.d. channels with T < n). The start is X = xi I, x = xi with xi = sqrt(x_max),
Z = zeta I, z = zeta (zeta = _START_Z), t = u = 0.
Results are mapped back: value = t_s sqrt(ell ub), k = x_s / d, V = X_s / x_s rescaled to unit
diagonal; the reported gap is |t - p| / max(ell, |p|) (p the ratio of the returned V), i.e.
|primal - dual| / max(1, |primal|) of the problem with A divided by ell (value >= 1 there).

Termination (per slot, scaled problem): relative gap (t - p)/max(ell_s, |p|) with
p = tr(A X)/(tr(B X) + sigma x) and ell_s the scaled lower bound, relative diagonal residual
max_i |X_ii - x|/x, |r_p0| and the relative dual residuals all <= tol; or a stall in the end game
(see _solve_scaled). The reported value is a certified upper bound (dual point checked by
Cholesky), the reported gap compares it with the exact ratio of the returned V, and the status is
"optimal" when that gap is <= 10 tol.

Cost at n = 101: 11-12 iterations in line of sight, 20-25 for i.i.d. channels whose jammer a
high-rank V can null, each a dozen n x n products and factorisations. Known hard regime: i.i.d.
channels with T < n and noise 1e-4 of the signal (1/sigma_s ~ 1e6, the jammer nulled exactly):
40-70 iterations, and a few slots stop "stalled" at a relative gap near 1e-8 (status says so).

Derivations: docs/p2_phases.md.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.linalg import lapack as _lapack

from irs_lib.core.errors import ConfigError
from irs_lib.solvers.phases.result import SdrResult

__all__ = ["P25Certificate", "solve_p25_ipm", "solve_p25_ipm_batch", "solve_p25_ipm_certified"]

_START_Z = 1.0  # zeta: Z0 = zeta I, z0 = zeta (scaled problem)
_EXACT_MAX_N = 32  # up to this n the step lengths use a full eigenvalue decomposition
_KRYLOV_BLOCK = 4
_KRYLOV_LEVELS_PREDICTOR = 2  # the predictor's step only sets the centring parameter
_KRYLOV_LEVELS = 3
_KRYLOV_SEED = 20240601  # fixed start block of the Krylov spaces (deterministic results)
_SHRINK = 0.8  # step shrink factor when a new iterate fails the Cholesky test
_STALL_ITERATIONS = 5  # iterations without a 10 % drop of the merit before a slot stops


@dataclass(frozen=True)
class P25Certificate:
    """Dual certificate of one P2.5 solve, in the caller's units.

    Attributes
    ----------
    t: dual objective of (D2.5). t B + diag(u) - A >= 0 (Cholesky test) and sigma t >= sum(u)
        hold, so t is a certified upper bound on the P2.5 value (linear SINR).
    u: (n,) real multipliers of the diagonal constraints (caller's power units).
    primal_value: tr(A V)/(tr(B V) + sigma) of the returned V (a lower bound on the P2.5 value).
    repaired: True when the last dual iterate had to be shifted to pass the test.
    """

    t: float
    u: np.ndarray
    primal_value: float
    repaired: bool


def _ct(M: np.ndarray) -> np.ndarray:
    """Conjugate transpose of a stack of matrices (..., p, q) -> (..., q, p)."""
    return np.conj(np.swapaxes(M, -1, -2))


def _herm(M: np.ndarray) -> np.ndarray:
    """Hermitian part (M + M^H)/2 of a stack of square matrices (..., n, n)."""
    return 0.5 * (M + _ct(M))


def _plus_diag(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    """M + diag(v) for a stack M (N, n, n) and v (N, n), as a new array, in O(n^2)."""
    out = np.array(M, dtype=complex)
    idx = np.arange(M.shape[-1])
    out[:, idx, idx] += v
    return out


def _real_diag(M: np.ndarray) -> np.ndarray:
    """Real part of the diagonal of a stack (N, n, n) -> (N, n)."""
    return np.real(np.diagonal(M, axis1=-2, axis2=-1))


def _real_trace_prod(P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Re tr(P Q) = Re sum_ij P_ij Q_ji for stacks (N, n, n), in O(n^2) -> (N,)."""
    return np.real(np.einsum("kij,kji->k", P, Q))


def _inner(P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Frobenius inner product Re tr(P^H Q) of stacks (N, n, n) -> (N,)."""
    return np.real(np.einsum("kij,kij->k", np.conj(P), Q))


def _step_from_eig(lam_min: np.ndarray) -> np.ndarray:
    """alpha_max = 1/max(0, -lambda_min): inf where lambda_min >= 0; (N,) -> (N,)."""
    with np.errstate(divide="ignore"):
        return np.where(lam_min < 0.0, -1.0 / np.minimum(lam_min, -1e-300), np.inf)


def _max_step_pos(v: np.ndarray, dv: np.ndarray) -> np.ndarray:
    """Largest alpha with v + alpha dv >= 0 for positive scalars v; (N,) -> (N,)."""
    with np.errstate(divide="ignore"):
        return np.where(dv < 0.0, -v / np.minimum(dv, -1e-300), np.inf)


_KRYLOV_STARTS: dict[int, np.ndarray] = {}


def _krylov_start(n: int) -> np.ndarray:
    """Fixed complex Gaussian start block (n, _KRYLOV_BLOCK) of the Ritz step estimate (cached)."""
    if n not in _KRYLOV_STARTS:
        rng = np.random.default_rng(_KRYLOV_SEED)
        shape = (n, _KRYLOV_BLOCK)
        _KRYLOV_STARTS[n] = rng.standard_normal(shape) + 1j * rng.standard_normal(shape)
    return _KRYLOV_STARTS[n]


def _min_eig_scaled(L_inv, D, start, levels: int, exact: bool, want_vector: bool):
    """lambda_min of S = L_inv D L_inv^H for stacks (N, n, n), and an approximate eigenvector.

    exact: full eigenvalue decomposition of S (no vector returned). Otherwise Rayleigh-Ritz on the
    block Krylov space span{R, S R, ..., S^levels R} (R: the fixed start block, its first column
    replaced by `start` (N, n) when given; each block column-normalised, one QR of the whole
    basis); the Ritz value is >= lambda_min. Returns (lam (N,), vec (N, n) unit Ritz vector, or
    None when exact or not want_vector).
    """
    N, n, _ = D.shape
    if exact:
        return np.linalg.eigvalsh(_herm(L_inv @ D @ _ct(L_inv)))[:, 0], None
    L_inv_h = np.ascontiguousarray(_ct(L_inv))

    def apply_s(V):
        return L_inv @ (D @ (L_inv_h @ V))

    R = np.broadcast_to(_krylov_start(n), (N, n, _KRYLOV_BLOCK)).copy()
    if start is not None:
        R[:, :, 0] = start
    blocks = [R / np.linalg.norm(R, axis=1, keepdims=True)]
    for _ in range(levels):
        V = apply_s(blocks[-1])
        blocks.append(V / (np.linalg.norm(V, axis=1, keepdims=True) + 1e-300))
    K = np.linalg.qr(np.concatenate(blocks, axis=2))[0]
    T = _herm(_ct(K) @ apply_s(K))
    if not want_vector:
        return np.linalg.eigvalsh(T)[:, 0], None
    lam, vec = np.linalg.eigh(T)
    v = (K @ vec[:, :, :1])[:, :, 0]
    return lam[:, 0], v / np.linalg.norm(v, axis=1, keepdims=True)


def _tri_inv(L: np.ndarray) -> np.ndarray:
    """Inverses of lower-triangular matrices (N, n, n), one LAPACK trtri call per matrix."""
    out = np.empty_like(L)
    for i in range(L.shape[0]):
        inv, info = _lapack.ztrtri(L[i], lower=1)
        if info != 0:
            raise np.linalg.LinAlgError("singular triangular factor")
        out[i] = np.tril(inv)
    return out


def _cholesky(P: np.ndarray):
    """Cholesky factors of a stack (N, n, n): (L, ok), ok (N,) False where P is not PD."""
    try:
        return np.linalg.cholesky(P), np.ones(P.shape[0], dtype=bool)
    except np.linalg.LinAlgError:
        pass
    L = np.zeros_like(P)
    ok = np.zeros(P.shape[0], dtype=bool)
    for i in range(P.shape[0]):
        try:
            L[i] = np.linalg.cholesky(P[i])
            ok[i] = True
        except np.linalg.LinAlgError:
            pass
    return L, ok


def _advance_psd(P: np.ndarray, L: np.ndarray, D: np.ndarray, alpha: np.ndarray, tries: int = 30):
    """New point P + alpha D (stacks (N, n, n), alpha (N,)) that passes a Cholesky test.

    A slot whose new point fails has its step shrunk by _SHRINK up to `tries` times; one that
    still fails keeps P (alpha = 0). Returns (P_new, L_new, alpha_used).
    """
    alpha = alpha.copy()
    Pn = P + alpha[:, None, None] * D
    Ln, ok = _cholesky(Pn)
    for i in np.flatnonzero(~ok):
        for _ in range(tries):
            alpha[i] *= _SHRINK
            Pn[i] = P[i] + alpha[i] * D[i]
            try:
                Ln[i] = np.linalg.cholesky(Pn[i])
                break
            except np.linalg.LinAlgError:
                continue
        else:
            alpha[i] = 0.0
            Pn[i], Ln[i] = P[i], L[i]
    return Pn, Ln, alpha


def _jamming_floor(B: np.ndarray) -> np.ndarray:
    """Lower bound on tr(B V) over V >= 0 with diag(V) = 1: max(0, tr B - sum_{i != j} |B_ij|).

    |V_ij| <= sqrt(V_ii V_jj) = 1 bounds the off-diagonal part. Positive when one entry (the
    direct jammer-UAV path in line of sight) dominates: the jammer then cannot be nulled.
    B: (N, n, n) -> (N,) (power units of B).
    """
    absB = np.abs(B)
    diag = np.real(np.diagonal(B, axis1=1, axis2=2))
    off = absB.sum(axis=(1, 2)) - np.abs(diag).sum(axis=1)
    return np.maximum(0.0, diag.sum(axis=1) - off)


def _upper_bound(A: np.ndarray, B: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Upper bound on the P2.5 value: the smaller of two relaxations.

    Trace relaxation (diag(V) = 1 -> tr(V) = n): tr(A V)/(tr(B V) + sigma) = tr(A V)/tr(C V) with
    C = B + (sigma/n) I, whose maximum over V >= 0 is lambda_max(C^{-1} A) <= tr(C^{-1} A) (equal
    for rank-one A): close when a high-rank V nulls the jammer. Entry bound: tr(A V) <=
    sum_ij |A_ij| (= (sum |a_i|)^2 for A = conj(a) a^T) over the jamming floor plus sigma: close
    in line of sight. A, B: (N, n, n); sigma: (N,). Returns (N,) (linear SINR).
    """
    n = A.shape[-1]
    C = _plus_diag(B, np.broadcast_to((sigma / n)[:, None], (A.shape[0], n)))
    trace_bound = np.real(np.trace(np.linalg.solve(C, A), axis1=1, axis2=2))
    entry_bound = np.abs(A).sum(axis=(1, 2)) / (_jamming_floor(B) + sigma)
    return np.minimum(trace_bound, entry_bound)


def _lower_bound(A: np.ndarray, B: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Lower bound on the P2.5 value from two feasible points: V = I and V = s s^H.

    s is the unit-modulus vector with the phases of the column of A of largest diagonal (for
    A = conj(a) a^T, s = exp(-1j angle(a)) up to a common phase: the maximiser of s^H A s).
    A, B: (N, n, n); sigma: (N,). Returns (N,) (linear SINR).
    """
    N = A.shape[0]
    j = np.argmax(_real_diag(A), axis=1)
    s = np.exp(1j * np.angle(A[np.arange(N), :, j]))
    num = np.real(np.einsum("ki,kij,kj->k", np.conj(s), A, s))
    den = np.real(np.einsum("ki,kij,kj->k", np.conj(s), B, s)) + sigma
    trA = np.real(np.trace(A, axis1=1, axis2=2))
    trB = np.real(np.trace(B, axis1=1, axis2=2))
    return np.maximum(num / den, trA / (trB + sigma))


@dataclass(frozen=True)
class _Residuals:
    """Residuals of the scaled P2.5 / D2.5 at one iterate, for a stack of N slots (module docstring):
    r_p = b - calA(X, x) (N, n+1), R_D = t B + diag(u) - A - Z (N, n, n), r_z = sigma t - 1^T u - z (N,)."""

    r_p: np.ndarray
    R_D: np.ndarray
    r_z: np.ndarray


@dataclass(frozen=True)
class _Linearisation:
    """Data of the HKM Newton system at one iterate, for a stack of N slots (shapes in brackets).

    X (N,n,n), x (N,), W = Z^{-1} (N,n,n), BW = B W, XBW = X B W (N,n,n), M Schur matrix (N,n+1,n+1)
    (ill-conditioned near the optimum: solved by LU each time, never inverted), w = x/z (N,),
    B (N,n,n), sig (N,), residuals (:class:`_Residuals`).
    """

    X: np.ndarray
    x: np.ndarray
    W: np.ndarray
    BW: np.ndarray
    XBW: np.ndarray
    M: np.ndarray
    w: np.ndarray
    B: np.ndarray
    sig: np.ndarray
    residuals: _Residuals


def _linearise(X, x, Z_inv, z, B, sig, residuals: _Residuals) -> _Linearisation:
    """Schur complement M of the HKM system (module docstring) at (X, x, Z, z); shapes above."""
    N, n, _ = X.shape
    BW = B @ Z_inv
    XBW = X @ BW
    w = x / z
    M = np.empty((N, n + 1, n + 1))
    M[:, 0, 0] = _real_trace_prod(B, XBW) + sig**2 * w
    M[:, 0, 1:] = _real_diag(XBW) - (sig * w)[:, None]
    M[:, 1:, 0] = M[:, 0, 1:]
    M[:, 1:, 1:] = np.real(X * np.swapaxes(Z_inv, 1, 2)) + w[:, None, None]
    return _Linearisation(X, x, Z_inv, BW, XBW, M, w, B, sig, residuals)


def _direction(lin: _Linearisation, GW: np.ndarray, g: np.ndarray):
    """Newton direction for the right-hand side G W (N, n, n), g (N,) of the HKM system.

    Returns (dX, dx, dt, du, dZ, dz) with shapes (N,n,n), (N,), (N,), (N,n), (N,n,n), (N,).
    """
    h = np.concatenate(
        [(_real_trace_prod(lin.B, GW) + lin.sig * g)[:, None], _real_diag(GW) - g[:, None]], axis=1
    ) - lin.residuals.r_p
    y = np.linalg.solve(lin.M, h[:, :, None])[:, :, 0]
    dt, du = y[:, 0], y[:, 1:]
    sum_du = du.sum(axis=1)
    dX = _herm(GW - dt[:, None, None] * lin.XBW - (lin.X * du[:, None, :]) @ lin.W)
    dx = g - lin.w * (lin.sig * dt - sum_du)
    dZ = _plus_diag(dt[:, None, None] * lin.B + lin.residuals.R_D, du)
    dz = lin.sig * dt - sum_du + lin.residuals.r_z
    return dX, dx, dt, du, dZ, dz


def _solve_scaled(A, B, sig, floor, xi, tol, max_iter, exact_steps):
    """Mehrotra predictor-corrector HKM method on the scaled P2.5 / D2.5 for a stack of slots.

    A, B: (N, n, n) scaled data; sig: (N,) scaled noise; floor: (N,) a positive lower bound on
    the scaled value (the gap is relative to max(floor, |primal|)); xi: (N,) start scale of X and
    x (X0 = xi I); stopping rule and start in the module docstring. Returns a dict of final
    iterates X (N,n,n), x (N,), t (N,), u (N,n), and status (N,) ("optimal", "max_iter", or
    "stalled": once max(|gap|, pinf, dinf) < sqrt(tol), no 10 % drop of it in _STALL_ITERATIONS
    iterations, as rounding ends the progress of ill-conditioned slots near the optimum), gap (N,),
    iterations (N,).
    """
    N, n, _ = A.shape
    eye = np.eye(n)
    exact = exact_steps or n <= _EXACT_MAX_N
    zeta = np.full(N, _START_Z)
    X = xi[:, None, None] * eye + 0j
    Lx = np.sqrt(xi)[:, None, None] * eye + 0j
    Z = zeta[:, None, None] * eye + 0j
    Lz = np.sqrt(zeta)[:, None, None] * eye + 0j
    x, z = xi.copy(), zeta.copy()
    t = np.zeros(N)
    u = np.zeros((N, n))
    status = np.array(["max_iter"] * N, dtype=object)
    gap = np.full(N, np.nan)
    iters = np.zeros(N, dtype=int)
    stalls = np.zeros(N, dtype=int)
    best_merit = np.full(N, np.inf)
    nc = n + 1  # barrier parameter count: n (matrix block) + 1 (scalar block)
    active = np.arange(N)
    for it in range(max_iter + 1):
        if active.size == 0:
            break
        a = slice(None) if active.size == N else active  # a view while every slot is active
        Xa, xa, Za, za, ta, ua = X[a], x[a], Z[a], z[a], t[a], u[a]
        Aa, Ba, sa, fl = A[a], B[a], sig[a], floor[a]
        trBX = _real_trace_prod(Ba, Xa)
        r0 = 1.0 - trBX - sa * xa
        ri = xa[:, None] - _real_diag(Xa)
        R_D = _plus_diag(ta[:, None, None] * Ba - Aa - Za, ua)
        r_z = sa * ta - ua.sum(axis=1) - za
        pobj = _real_trace_prod(Aa, Xa) / (trBX + sa * xa)
        rel_gap = (ta - pobj) / np.maximum(fl, np.abs(pobj))
        pinf = np.maximum(np.abs(r0), np.max(np.abs(ri), axis=1) / xa)
        dinf = np.maximum(
            np.linalg.norm(R_D, axis=(1, 2)) / np.maximum(1.0, np.linalg.norm(Za, axis=(1, 2))),
            np.abs(r_z) / np.maximum(1.0, za),
        )
        gap[active] = rel_gap
        iters[active] = it
        rel_gap_a = rel_gap
        done = (np.abs(rel_gap) <= tol) & (pinf <= tol) & (dinf <= tol)
        status[active[done]] = "optimal"
        if done.any():
            keep = ~done
            active = active[keep]
            if active.size == 0:
                break
            a = active
            Xa, xa, Za, za, ta, ua = Xa[keep], xa[keep], Za[keep], za[keep], ta[keep], ua[keep]
            Ba, sa, R_D, r_z = Ba[keep], sa[keep], R_D[keep], r_z[keep]
            rel_gap_a = rel_gap[keep]
            r0, ri, dinf, pinf = r0[keep], ri[keep], dinf[keep], pinf[keep]
        if it == max_iter:
            break
        r_p = np.concatenate([r0[:, None], ri], axis=1)
        Lx_inv, Lz_inv = _tri_inv(Lx[a]), _tri_inv(Lz[a])
        W = _herm(_ct(Lz_inv) @ Lz_inv)  # Z^{-1}
        # once the dual residual is at rounding level (after a full dual step) it is left out of
        # the Newton system, which saves two products (it must stay far below lambda_min(Z) for
        # the final certificate)
        if np.all(dinf <= 1e-14):
            R_D = RDW = XRDW = np.zeros_like(Xa)
        else:
            RDW = R_D @ W
            XRDW = Xa @ RDW
        lin = _linearise(Xa, xa, W, za, Ba, sa, _Residuals(r_p, R_D, r_z))
        inner_xz = _inner(Xa, Za)
        mu = (inner_xz + xa * za) / nc

        # predictor (affine scaling): R_C = -X Z, r_c = -x z
        dXa, dxa, dta, dua, dZa, dza = _direction(lin, -Xa - XRDW, -xa - xa * r_z / za)
        lam_x, vec_x = _min_eig_scaled(Lx_inv, dXa, None, _KRYLOV_LEVELS_PREDICTOR, exact, True)
        lam_z, vec_z = _min_eig_scaled(Lz_inv, dZa, None, _KRYLOV_LEVELS_PREDICTOR, exact, True)
        ap = np.minimum(1.0, np.minimum(_step_from_eig(lam_x), _max_step_pos(xa, dxa)))
        ad = np.minimum(1.0, np.minimum(_step_from_eig(lam_z), _max_step_pos(za, dza)))
        # <X + ap dXa, Z + ad dZa> expanded: no temporaries
        mu_aff = (
            inner_xz + ad * _inner(Xa, dZa) + ap * _inner(dXa, Za) + ap * ad * _inner(dXa, dZa)
            + (xa + ap * dxa) * (za + ad * dza)
        ) / nc
        gamma = np.clip(mu_aff / mu, 0.0, 1.0) ** np.maximum(1.0, 3.0 * np.minimum(ap, ad) ** 2)
        tau = 0.9 + 0.09 * np.minimum(ap, ad)

        # corrector: R_C = gamma mu I - X Z - dXa dZa, r_c = gamma mu - x z - dxa dza
        gm = gamma * mu
        dZaW = dta[:, None, None] * lin.BW + dua[:, :, None] * W + RDW  # dZa W without a product
        GW = gm[:, None, None] * W - Xa - XRDW - dXa @ dZaW
        g = (gm - xa * za - dxa * dza - xa * r_z) / za
        dX, dx, dt, du, dZ, dz = _direction(lin, GW, g)
        lam_x, _ = _min_eig_scaled(Lx_inv, dX, vec_x, _KRYLOV_LEVELS, exact, False)
        lam_z, _ = _min_eig_scaled(Lz_inv, dZ, vec_z, _KRYLOV_LEVELS, exact, False)
        ap = np.minimum(1.0, tau * np.minimum(_step_from_eig(lam_x), _max_step_pos(xa, dx)))
        ad = np.minimum(1.0, tau * np.minimum(_step_from_eig(lam_z), _max_step_pos(za, dz)))

        X[a], Lx[a], ap = _advance_psd(Xa, Lx[a], dX, ap)
        Z[a], Lz[a], ad = _advance_psd(Za, Lz[a], dZ, ad)
        x[a] = xa + ap * dx
        z[a] = za + ad * dz
        t[a] = ta + ad * dt
        u[a] = ua + ad[:, None] * du
        # stall in the end game (merit max(|gap|, pinf, dinf) below sqrt(tol), where rounding
        # limits ill-conditioned slots): no drop below 0.9 x the best for _STALL_ITERATIONS
        merit = np.maximum(np.abs(rel_gap_a), np.maximum(pinf, dinf))
        improved = merit < 0.9 * best_merit[active]
        best_merit[active] = np.where(improved, merit, best_merit[active])
        end_game = best_merit[active] <= np.sqrt(tol)
        stalls[active] = np.where(improved | ~end_game, 0, stalls[active] + 1)
        stalled = stalls[active] >= _STALL_ITERATIONS
        status[active[stalled]] = "stalled"
        active = active[~stalled]
    return dict(X=X, x=x, t=t, u=u, status=status, gap=gap, iterations=iters)


def _is_pd(M: np.ndarray) -> bool:
    """True when the Hermitian matrix M (n, n) has a Cholesky factorisation."""
    try:
        np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        return False
    return True


def _as_stack(A, B, noise):
    """Validate and stack the inputs: A, B -> (N, n, n) complex Hermitian, noise -> (N,) float."""
    A = np.asarray(A, dtype=complex)
    B = np.asarray(B, dtype=complex)
    noise = np.atleast_1d(np.asarray(noise, dtype=float))
    if A.ndim == 2:
        A = A[None]
    if B.ndim == 2:
        B = B[None]
    if A.ndim != 3 or A.shape[1] != A.shape[2] or A.shape != B.shape:
        raise ConfigError(
            f"A and B must be (n, n) or (N, n, n) of equal shape, got {A.shape}, {B.shape}"
        )
    if noise.size == 1 and A.shape[0] > 1:
        noise = np.full(A.shape[0], noise[0])
    if noise.shape != (A.shape[0],):
        raise ConfigError(f"noise must be a scalar or of shape ({A.shape[0]},), got {noise.shape}")
    if not np.all(np.isfinite(noise)) or np.any(noise <= 0.0):
        raise ConfigError("noise must be finite and > 0")
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
        raise ConfigError("A and B must be finite")
    return _herm(A), _herm(B), noise


def _certificate(t: float, u: np.ndarray, A: np.ndarray, B: np.ndarray, sig: float):
    """Make (t, u) a dual-feasible point of (D2.5) for one slot: A, B (n, n), u (n,).

    Returns (t, u, repaired). When Z = t B + diag(u) - A fails the Cholesky test (rounding near
    the optimum, where Z is singular) or sigma t < sum(u), two repairs are tried and the smaller t
    kept: raising t alone (Z gains (dt) B, which covers the offending eigenvector v when
    v^H B v > 0), and shifting every u_i by -lambda_min(Z) with t raised to sum(u)/sigma.
    """
    Z = t * B + np.diag(u) - A
    if _is_pd(Z) and sig * t - u.sum() >= 0.0:
        return t, u, False
    lam, vec = np.linalg.eigh(_herm(Z))
    deficit = max(0.0, -lam[0]) * (1.0 + 1e-6) + 1e-15 * max(1.0, abs(lam[-1]))
    candidates = []
    jam = float(np.real(np.vdot(vec[:, 0], B @ vec[:, 0])))
    if jam > 0.0:
        t_up = max(t + deficit / jam, u.sum() / sig)
        for _ in range(20):
            if _is_pd(t_up * B + np.diag(u) - A):
                candidates.append((t_up, u))
                break
            t_up += 2.0 * (t_up - t) + 1e-300
    u_shift = u + deficit
    candidates.append((max(t, u_shift.sum() / sig), u_shift))
    t_best, u_best = min(candidates, key=lambda c: c[0])
    return t_best, u_best, True


def solve_p25_ipm_certified(
    A, B, noise, tol: float = 1e-9, max_iter: int = 100, step_rule: str = "ritz"
) -> tuple[list[SdrResult], list[P25Certificate]]:
    """Solve P2.5 for one or a stack of slots; return the results and their dual certificates.

    Parameters
    ----------
    A: (n, n) or (N, n, n) complex Hermitian PSD, A = conj(a) a^T (power units, e.g. W).
    B: same shape, Hermitian PSD (jamming covariance sum_t alpha_t conj(b_t) b_t^T, same units).
    noise: scalar or (N,) noise power sigma^2 > 0 (same units).
    tol: target relative duality gap (and relative infeasibilities) of the scaled problem.
    max_iter: iteration limit.
    step_rule: "ritz" (Krylov estimate of the step lengths, checked by Cholesky) or "eig" (full
        eigenvalue decompositions).

    Returns
    -------
    (results, certificates), one of each per slot. result.value is the certified dual bound t
    (linear SINR, scale-free); V (n, n) = X / x rescaled to diag(V) = 1 exactly (PSD); k = x in
    the caller's units (1/power); duality_gap = |t - p| / max(ell, |p|) with p = tr(A V) /
    (tr(B V) + sigma) the exact ratio of the returned V and ell a lower bound on the value (so it
    is the relative gap); status "optimal" when that gap is <= 10 tol, else the iteration's exit
    reason ("max_iter", "stalled") or "inaccurate"; solve_time_s is the wall time divided by N.
    """
    if step_rule not in ("ritz", "eig"):
        raise ConfigError(f"step_rule must be 'ritz' or 'eig', got {step_rule!r}")
    start = time.perf_counter()
    A, B, noise = _as_stack(A, B, noise)
    N, n, _ = A.shape
    d = np.real(np.trace(B, axis1=1, axis2=2)) + noise  # scale of B and sigma
    ell = _lower_bound(A, B, noise)
    ell = np.where(ell > 0.0, ell, 1.0)  # A = 0: any scale works
    a_scale = np.sqrt(ell * np.maximum(_upper_bound(A, B, noise), ell))  # value / a_scale ~ 1
    As = A / (d * a_scale)[:, None, None]
    Bs = B / d[:, None, None]
    sig = noise / d
    # the scaled x* = 1/(tr(B_s V*) + sig) lies in [~1, x_max]: start at the geometric middle
    x_max = 1.0 / (_jamming_floor(Bs) + sig)
    sol = _solve_scaled(As, Bs, sig, ell / a_scale, np.sqrt(x_max), tol, max_iter, step_rule == "eig")
    out = []
    for i in range(N):
        X = sol["X"][i]
        root = 1.0 / np.sqrt(np.real(np.diag(X)))
        V = _herm(X * root[:, None] * root[None, :])
        primal = _real_trace_prod(A[i][None], V[None])[0] / (
            _real_trace_prod(B[i][None], V[None])[0] + noise[i]
        )
        t_s, u_s, repaired = _certificate(sol["t"][i], sol["u"][i], As[i], Bs[i], sig[i])
        t_val = t_s * a_scale[i]
        gap = abs(t_val - primal) / max(ell[i], abs(primal))
        if gap <= 10 * tol:
            stat = "optimal"
        elif sol["status"][i] == "optimal":
            stat = "inaccurate"
        else:
            stat = str(sol["status"][i])
        cert = P25Certificate(float(t_val), u_s * d[i] * a_scale[i], float(primal), repaired)
        k = float(sol["x"][i] / d[i])
        out.append((t_val, V, k, stat, gap, int(sol["iterations"][i]), cert))
    per_slot_s = (time.perf_counter() - start) / N
    results = [
        SdrResult(float(v), V, k, s, float(g), it, per_slot_s) for v, V, k, s, g, it, _ in out
    ]
    return results, [o[-1] for o in out]


def solve_p25_ipm_batch(A, B, noise, tol: float = 1e-9, max_iter: int = 100) -> list[SdrResult]:
    """Solve P2.5 for N slots at once (stacked numpy operations); see solve_p25_ipm_certified.

    A, B: (N, n, n) complex Hermitian PSD; noise: (N,) or scalar. Returns N SdrResult; each
    solve_time_s is the batch's wall time divided by N.
    """
    A = np.asarray(A)
    if A.ndim != 3:
        raise ConfigError(f"A must be (N, n, n), got shape {A.shape}")
    return solve_p25_ipm_certified(A, B, noise, tol, max_iter)[0]


def solve_p25_ipm(A, B, noise, tol: float = 1e-9, max_iter: int = 100) -> SdrResult:
    """Solve P2.5 (Charnes-Cooper SDR of P2.3) for one slot by the structured interior-point method.

    A: (n, n) complex Hermitian PSD (conj(a) a^T, n = L + 1), B: (n, n) Hermitian PSD, noise > 0,
    all in the same power units. Returns an SdrResult: value = certified SINR upper bound (linear),
    V with unit diagonal, k in 1/power units, status, duality_gap, iterations, solve_time_s.
    """
    A = np.asarray(A)
    if A.ndim != 2:
        raise ConfigError(f"A must be (n, n), got shape {A.shape}")
    return solve_p25_ipm_certified(A, B, noise, tol, max_iter)[0][0]
