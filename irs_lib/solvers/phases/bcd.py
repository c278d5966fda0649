"""Unit-modulus phase vectors, quadratic ratios and the exact coordinate ascent for (P2.3).

For one slot, the IRS phases theta in R^L enter through s = [e^{j theta_1}, ..., e^{j theta_L}, 1]
(length M = L + 1; the last entry is the direct path, fixed to 1). With Hermitian PSD matrices A
(signal, A = conj(a) a^T so that s^H A s = |a @ s|^2) and B (alpha-weighted jamming,
B = sum_t alpha_t conj(b_t) b_t^T) and the noise power sigma^2, (P2.3) of the paper is

    max_s  f(s) = s^H A s / (s^H B s + sigma^2)   s.t. |s_l| = 1, l = 1..L,  s_{L+1} = 1.

`bcd_maximise_ratio` is block-coordinate (element-wise) ascent on this ratio. With all elements but
l fixed, s^H Q s = c + Re(z e^{j theta_l}) for Q in {A, B}, so f is a ratio of two sinusoids in
theta_l whose maximiser has a closed form (`best_phase_of_ratio`): every update is exact, f never
decreases, and each step costs O(M) per slot. The loops run over elements; every operation is
vectorised over the slot axis, so N slots are solved at once. Only the first L entries are
optimised; the direct-path entry stays exactly 1 (no rotation needed afterwards).

All functions take batched arrays: s (N, M), A and B (N, M, M), noise (N,) or a scalar, in any
consistent power units (the ratio is scale-free); callers normalise by the noise power first so
that the numbers are near 1.

Derivations: docs/p2_phases.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irs_lib.core.errors import ConfigError
from irs_lib.model.gains import aligned_phases, unit_modulus_vector  # noqa: F401 (re-exported)

TWO_PI = 2.0 * np.pi


def phases_of(s: np.ndarray) -> np.ndarray:
    """Phases theta_i = angle(s_i / s_{L+1}) in [0, 2 pi), i = 1..L: (..., L+1) -> (..., L).

    Dividing by the last entry removes a free global rotation (the paper's v_i / v_{L+1}).
    """
    s = np.asarray(s)
    theta = np.angle(s[..., :-1] * np.conj(s[..., -1:]))
    return np.mod(theta, TWO_PI)


def project_unit_modulus(x: np.ndarray) -> np.ndarray:
    """Nearest unit-modulus vector with last entry 1: e^{j(angle(x_i) - angle(x_{L+1}))}.

    x (..., M) complex -> (..., M). Zero entries get phase 0 relative to the last entry.
    """
    x = np.asarray(x, dtype=complex)
    rotated = x * np.conj(x[..., -1:])
    return unit_modulus_vector(np.angle(rotated[..., :-1]))


def aligned_unit_modulus(a: np.ndarray) -> np.ndarray:
    """Signal-aligned s (:func:`irs_lib.model.gains.aligned_phases`): every reflected path co-phased with the
    direct one, which maximises |a @ s|^2 exactly. a (..., M) -> s (..., M)."""
    return unit_modulus_vector(aligned_phases(np.asarray(a, dtype=complex)))


def quadratic_form(s: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Re(s^H Q s) for s (..., M), Q (..., M, M) Hermitian -> (...,)."""
    s = np.asarray(s, dtype=complex)
    Qs = np.matmul(Q, s[..., None])[..., 0]
    return np.real(np.sum(np.conj(s) * Qs, axis=-1))


def ratio(s: np.ndarray, A: np.ndarray, B: np.ndarray, noise) -> np.ndarray:
    """The (P2.3) objective s^H A s / (s^H B s + noise), (...,)."""
    return quadratic_form(s, A) / (quadratic_form(s, B) + noise)


def best_phase_of_ratio(c1, z1, c2, z2):
    """Exact maximiser over theta of f(theta) = (c1 + Re(z1 e^{j theta})) / (c2 + Re(z2 e^{j theta})).

    c1, c2 real, z1, z2 complex (broadcast arrays); requires c2 > |z2| (positive denominator).
    With n, d the numerator and denominator, n'd - nd' = |zeta| cos(theta + arg(j zeta)) - kappa,
    zeta = c2 z1 - c1 z2, kappa = Im(z1 conj(z2)) (the cross terms of n'd - nd' cancel to the
    constant -kappa). The derivative is positive exactly on the arc |theta + arg(j zeta)| < delta,
    delta = arccos(kappa / |zeta|), so the maximiser is its upper end theta = -arg(j zeta) + delta
    and the minimiser its lower end. When zeta = 0, f is constant (kappa = 0 then) and e = 1 is
    returned.

    Returns (e, value): e = e^{j theta*} (unit modulus) and f(theta*).
    """
    c1 = np.asarray(c1, dtype=float)
    c2 = np.asarray(c2, dtype=float)
    z1 = np.asarray(z1, dtype=complex)
    z2 = np.asarray(z2, dtype=complex)
    e = _argmax_unit_phase(c2 * z1 - c1 * z2, np.imag(z1 * np.conj(z2)))
    return e, (c1 + np.real(z1 * e)) / (c2 + np.real(z2 * e))


def _argmax_unit_phase(zeta, kappa, fallback=1.0 + 0.0j):
    """e^{j theta*} with theta* = -arg(j zeta) + arccos(kappa / |zeta|) (see `best_phase_of_ratio`);
    `fallback` where zeta = 0 (constant ratio, e.g. no signal)."""
    mag = np.abs(zeta)
    degenerate = mag <= 1e-300
    safe = np.where(degenerate, 1.0, mag)
    cos_d = np.clip(kappa / safe, -1.0, 1.0)
    # e^{-j arg(j zeta)} = -j conj(zeta) / |zeta|;  times e^{j delta} = cos_d + j sin_d
    e = (-1j / safe) * np.conj(zeta) * (cos_d + 1j * np.sqrt(1.0 - cos_d * cos_d))
    return np.where(degenerate, fallback, e)


@dataclass(frozen=True)
class BcdResult:
    """Result of the coordinate ascent on N slots.

    s: (N, M) unit-modulus vectors, last entry 1. value: (N,) ratio f(s) (linear SINR).
    sweeps: (N,) sweeps over the L elements each slot needed (a converged slot stops counting).
    converged: (N,) bool, relative improvement of the last counted sweep < tol.
    """

    s: np.ndarray
    value: np.ndarray
    sweeps: np.ndarray
    converged: np.ndarray


class ExplicitJamming:
    """An explicit B (N, M, M) behind the operator interface the coordinate ascent reads.

    The interface (also :class:`irs_lib.model.jamming_samples.WeightedJamming`, which never forms
    B): ``shape``; ``diagonal()`` Re(B_ll) (N, M); ``quadratic_form(s)`` s^H B s (N,);
    ``start(s)`` takes s (N, M) as the current point and returns s^H B s; ``coordinate(l)``
    conj((B s)_l) (N,) at the current point; ``move(l, delta)`` the current point's element l
    changes by delta (N,). Here conj(B s) is kept and updated with one row of B per move: O(N M).
    """

    def __init__(self, B: np.ndarray):
        self.B = np.asarray(B, dtype=complex)
        self.g = None

    @property
    def shape(self) -> tuple[int, ...]:
        return self.B.shape

    def diagonal(self) -> np.ndarray:
        return np.real(np.diagonal(self.B, axis1=1, axis2=2))

    def quadratic_form(self, s: np.ndarray) -> np.ndarray:
        return quadratic_form(s, self.B)

    def start(self, s: np.ndarray) -> np.ndarray:
        self.g = np.conj(np.matmul(self.B, s[:, :, None])[:, :, 0])     # conj(B s)
        return np.real(np.sum(s * self.g, axis=1))

    def coordinate(self, l: int) -> np.ndarray:
        return self.g[:, l]

    def move(self, l: int, delta: np.ndarray) -> None:
        self.g += self.B[:, l, :] * np.conj(delta)[:, None]


def _jamming_operator(B):
    """B as the operator interface: an (N, M, M) array is wrapped in :class:`ExplicitJamming`."""
    return B if hasattr(B, "coordinate") else ExplicitJamming(B)


def bcd_maximise_ratio(a, B, noise, s0, tol: float = 1e-9, max_sweeps: int = 1000) -> BcdResult:
    """Element-wise exact coordinate ascent for (P2.3), batched over slots.

    Maximises f(s) = s^H A s / (s^H B s + noise) with the rank-one signal matrix A = conj(a) a^T
    (s^H A s = |a @ s|^2, the form of P2.3), over |s_l| = 1, l = 1..L, s_{L+1} = 1.

    a: (N, M) signal vectors; B: (N, M, M) Hermitian PSD, or an operator with the interface of
    :class:`ExplicitJamming` (e.g. :class:`irs_lib.model.jamming_samples.WeightedJamming`);
    noise: (N,) or scalar > 0; s0: (N, M) start (unit modulus, last entry 1). Sweeps l = 1..L
    (the last entry is never touched) until every slot's relative improvement over one sweep is
    below tol, or max_sweeps. A slot's result depends on how many sweeps the batch ran (slots keep
    moving after they converge while others have not): :func:`bcd_continue` adds sweeps.

    For element l, with u' = a @ s - a_l s_l and g' = (B s)_l - B_ll s_l:
    |a @ s|^2 = (|u'|^2 + |a_l|^2) + Re(2 conj(u') a_l e^{j theta_l}) and
    s^H B s + noise = c2 + Re(2 conj(g') e^{j theta_l}); the element moves to the exact maximiser
    (`best_phase_of_ratio`), so f never decreases. Each element costs one ``coordinate`` and one
    ``move`` of the operator: O(N M) for an explicit B (O(N M^2) per sweep), O(N T) for the
    factored one.
    """
    a = np.asarray(a, dtype=complex)
    op = _jamming_operator(B)
    s = np.array(s0, dtype=complex)
    if a.ndim != 2 or tuple(op.shape) != a.shape + a.shape[-1:] or s.shape != a.shape:
        raise ConfigError(f"need a (N, M), B (N, M, M), s0 (N, M); got {a.shape}, {tuple(op.shape)}, {s.shape}")
    n_slots = a.shape[0]
    return _sweep(a, op, noise, s, np.zeros(n_slots, dtype=int), np.zeros(n_slots, dtype=bool), tol, max_sweeps, True)


def bcd_continue(a, B, noise, previous: BcdResult, n_sweeps: int, tol: float = 1e-9) -> BcdResult:
    """Exactly ``n_sweeps`` more sweeps of :func:`bcd_maximise_ratio` from its result ``previous``
    (same a, B, noise, tol): the slots end where one call that ran that many more sweeps leaves
    them. Lets a batch solved in chunks of slots give the numbers of one solve of all slots."""
    a = np.asarray(a, dtype=complex)
    return _sweep(a, _jamming_operator(B), noise, np.array(previous.s, dtype=complex), previous.sweeps.copy(),
                  previous.converged.copy(), tol, n_sweeps, False)


def _sweep(a, op, noise, s, sweeps, converged, tol, max_sweeps, stop_when_converged) -> BcdResult:
    """The sweeps of :func:`bcd_maximise_ratio` from s, counting into sweeps and converged."""
    n_slots, m = a.shape
    noise = np.broadcast_to(np.asarray(noise, dtype=float), (n_slots,))
    a_t = np.ascontiguousarray(a.T)                        # a_t[l] = a[:, l]
    a_abs2_t = np.abs(a_t) ** 2
    b_diag_t = np.ascontiguousarray(op.diagonal().T)
    value = _ratio_rank_one(s, a, op, noise)
    if m == 1:
        converged[:] = True
        return BcdResult(s, value, sweeps, converged)
    for _ in range(max_sweeps):
        start = value
        u = np.sum(a * s, axis=1)                           # a @ s
        den = op.start(s) + noise                           # s^H B s + noise
        for l in range(m - 1):
            s_l = s[:, l]
            a_l = a_t[l]
            u_rest = u - a_l * s_l
            z1 = np.conj(u_rest) * a_l                      # half of z1 of the docstring
            z2 = op.coordinate(l) - b_diag_t[l] * np.conj(s_l)   # conj(g'), half of z2
            c1 = u_rest.real ** 2 + u_rest.imag ** 2 + a_abs2_t[l]
            c2 = den - 2.0 * np.real(z2 * s_l)
            e = _argmax_unit_phase(c2 * z1 - c1 * z2, 2.0 * np.imag(z1 * np.conj(z2)), s_l)
            u = u_rest + a_l * e
            den = c2 + 2.0 * np.real(z2 * e)
            op.move(l, e - s_l)
            s[:, l] = e
        s[:, :-1] /= np.abs(s[:, :-1])                     # remove rounding drift of the moduli
        value = _ratio_rank_one(s, a, op, noise)
        sweeps += ~converged
        gain = (value - start) / np.maximum(np.abs(start), np.finfo(float).tiny)
        converged |= gain < tol
        if stop_when_converged and np.all(converged):
            break
    return BcdResult(s, value, sweeps, converged)


def _ratio_rank_one(s, a, op, noise):
    """|a @ s|^2 / (s^H B s + noise) for s, a (N, M) and the operator of B."""
    signal = np.abs(np.sum(a * s, axis=-1)) ** 2
    return signal / (op.quadratic_form(s) + noise)


def generalised_eigen_start(a: np.ndarray, B: np.ndarray, noise) -> np.ndarray:
    """Unit-modulus projection of the leading generalised eigenvector of (A, B + (noise / M) I).

    On the torus ||s||^2 = M, so s^H B s + noise = s^H (B + (noise / M) I) s and f is a generalised
    Rayleigh quotient; with A = conj(a) a^T rank one its maximiser over C^M is
    x = (B + (noise / M) I)^{-1} conj(a). a (N, M), B (N, M, M), noise (N,) -> s (N, M).
    O(M^3) per slot: used only with an explicit B (:func:`solve_p23_bcd`).
    """
    a = np.asarray(a, dtype=complex)
    B = np.asarray(B, dtype=complex)
    m = a.shape[-1]
    noise = np.broadcast_to(np.asarray(noise, dtype=float), a.shape[:-1])
    C = np.array(B, dtype=complex)
    idx = np.arange(m)
    C[..., idx, idx] += (noise / m)[..., None]
    x = np.linalg.solve(C, np.conj(a)[..., None])[..., 0]
    return project_unit_modulus(x)


def signal_matrix(a: np.ndarray) -> np.ndarray:
    """A = conj(a) a^T, so that s^H A s = |a @ s|^2: a (..., M) -> (..., M, M)."""
    a = np.asarray(a, dtype=complex)
    return np.conj(a)[..., :, None] * a[..., None, :]


def solve_p23_bcd(a: np.ndarray, B, noise, s_warm: np.ndarray | None = None,
                  tol: float = 1e-9, max_sweeps: int = 1000) -> BcdResult:
    """(P2.3) for N slots: the best start among the signal-aligned phases, the projected generalised
    eigenvector (for an explicit B only: it costs O(M^3) per slot) and s_warm when given, then
    `bcd_maximise_ratio`.

    a: (N, M) signal vectors (|a @ s|^2 is the signal power); B: (N, M, M) weighted jamming or an
    operator of it (:class:`ExplicitJamming`); noise: (N,) or scalar; s_warm: optional (N, M)
    previous solution.
    """
    a = np.asarray(a, dtype=complex)
    noise = np.broadcast_to(np.asarray(noise, dtype=float), a.shape[:1])
    op = _jamming_operator(B)
    candidates = [aligned_unit_modulus(a)]
    if isinstance(op, ExplicitJamming):
        candidates.append(generalised_eigen_start(a, op.B, noise))
    if s_warm is not None:
        candidates.append(np.asarray(s_warm, dtype=complex))
    values = np.stack([_ratio_rank_one(c, a, op, noise) for c in candidates])
    best = np.argmax(values, axis=0)
    s0 = np.stack(candidates)[best, np.arange(a.shape[0])]
    return bcd_maximise_ratio(a, op, noise, s0, tol=tol, max_sweeps=max_sweeps)


def solve_p23_bcd_chunked(a: np.ndarray, weighted, noise, s_warm: np.ndarray | None, chunks: list,
                          tol: float = 1e-9, max_sweeps: int = 1000) -> BcdResult:
    """:func:`solve_p23_bcd` on the slots in chunks, with the same result as on all slots at once.

    weighted(sl) gives the explicit B (n, M, M) of the slots sl, so at most one chunk's B is held.
    Each chunk runs until its own slots converge; a chunk that stopped before the slowest chunk then
    gets the missing sweeps (:func:`bcd_continue`, its B formed again), as in one batch every slot
    sweeps until the last one converges. With one chunk this is :func:`solve_p23_bcd`.
    """
    a = np.asarray(a, dtype=complex)
    noise = np.broadcast_to(np.asarray(noise, dtype=float), a.shape[:1])
    warm = (lambda sl: None) if s_warm is None else (lambda sl: s_warm[sl])
    results = [solve_p23_bcd(a[sl], weighted(sl), noise[sl], warm(sl), tol, max_sweeps) for sl in chunks]
    ran = [int(r.sweeps.max(initial=0)) for r in results]    # sweeps a chunk ran = those of its slowest slot
    for k, sl in enumerate(chunks):
        if ran[k] < max(ran):
            results[k] = bcd_continue(a[sl], weighted(sl), noise[sl], results[k], max(ran) - ran[k], tol)
    return BcdResult(*(np.concatenate([getattr(r, f) for r in results]) for f in ("s", "value", "sweeps", "converged")))
