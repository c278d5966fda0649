"""The exact element-wise coordinate ascent for (P2.3).

For one slot, with s = [e^{j theta_1}, ..., e^{j theta_L}, 1] (length M = L + 1; the last entry is
the direct path, fixed to 1), Hermitian PSD matrices A (signal, A = conj(a) a^T so that
s^H A s = |a @ s|^2) and B (alpha-weighted jamming, B = sum_t alpha_t conj(b_t) b_t^T) and the
noise power sigma^2, (P2.3) of the paper is

    max_s  f(s) = s^H A s / (s^H B s + sigma^2)   s.t. |s_l| = 1, l = 1..L,  s_{L+1} = 1.

`bcd_maximise_ratio` is block-coordinate (element-wise) ascent on this ratio. With all elements but
l fixed, s^H Q s = c + Re(z e^{j theta_l}) for Q in {A, B}, so f is a ratio of two sinusoids in
theta_l whose maximiser has a closed form (`best_phase_of_ratio`): every update is exact, f never
decreases, and each step costs O(M) per slot. The loops run over elements; every operation is
vectorised over the slot axis, so N slots are solved at once. Only the first L entries are
optimised; the direct-path entry stays exactly 1 (no rotation needed afterwards).

All functions take batched arrays: s (N, M), A and B (N, M, M), noise (N,) or a scalar, in any
consistent power units (the ratio is scale-free); callers normalise by the noise power first so
that the numbers are near 1. The unit-modulus helpers and the quadratic forms are in
:mod:`irs_lib.solvers.phases.unit_modulus`.

Derivations: docs/p2_phases.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irs_lib.core.errors import ConfigError
from irs_lib.solvers.phases.unit_modulus import aligned_unit_modulus, project_unit_modulus, quadratic_form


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
    changes by delta (N,) (the element index is passed by position). Here conj(B s) is kept and
    updated with one row of B per move: O(N M).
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

    def coordinate(self, element: int) -> np.ndarray:
        return self.g[:, element]

    def move(self, element: int, delta: np.ndarray) -> None:
        self.g += self.B[:, element, :] * np.conj(delta)[:, None]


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
    jamming = _jamming_operator(B)
    s = np.array(s0, dtype=complex)
    if a.ndim != 2 or tuple(jamming.shape) != a.shape + a.shape[-1:] or s.shape != a.shape:
        raise ConfigError(f"need a (N, M), B (N, M, M), s0 (N, M); got {a.shape}, {tuple(jamming.shape)}, {s.shape}")
    n_slots = a.shape[0]
    state = _SweepState(s, np.zeros(n_slots, dtype=int), np.zeros(n_slots, dtype=bool))
    return _sweep(a, jamming, noise, state, tol, max_sweeps, True)


def bcd_continue(a, B, noise, previous: BcdResult, n_sweeps: int, tol: float = 1e-9) -> BcdResult:
    """Exactly ``n_sweeps`` more sweeps of :func:`bcd_maximise_ratio` from its result ``previous``
    (same a, B, noise, tol): the slots end where one call that ran that many more sweeps leaves
    them. Lets a batch solved in chunks of slots give the numbers of one solve of all slots."""
    a = np.asarray(a, dtype=complex)
    state = _SweepState(np.array(previous.s, dtype=complex), previous.sweeps.copy(), previous.converged.copy())
    return _sweep(a, _jamming_operator(B), noise, state, tol, n_sweeps, False)


@dataclass
class _SweepState:
    """What the sweeps of one batch carry, updated in place: s (N, M) the current point (unit modulus,
    last entry 1), sweeps (N,) the sweeps each slot has counted, converged (N,) bool."""

    s: np.ndarray
    sweeps: np.ndarray
    converged: np.ndarray


def _sweep(a, jamming, noise, state: _SweepState, tol: float, max_sweeps: int, stop_when_converged: bool) -> BcdResult:
    """Up to max_sweeps sweeps of :func:`bcd_maximise_ratio` from state.s, counting into state.sweeps and
    state.converged (all slots sweep until every one has converged when stop_when_converged, else exactly
    max_sweeps). jamming: B as the operator interface of :class:`ExplicitJamming`."""
    s, sweeps, converged = state.s, state.sweeps, state.converged
    n_slots, m = a.shape
    noise = np.broadcast_to(np.asarray(noise, dtype=float), (n_slots,))
    value = _ratio_rank_one(s, a, jamming, noise)
    if m == 1:
        converged[:] = True
        return BcdResult(s, value, sweeps, converged)
    for _ in range(max_sweeps):
        start = value
        coordinate_sweep(a, jamming, noise, s, _best_unit_phase)
        s[:, :-1] /= np.abs(s[:, :-1])                     # remove rounding drift of the moduli
        value = _ratio_rank_one(s, a, jamming, noise)
        sweeps += ~converged
        gain = (value - start) / np.maximum(np.abs(start), np.finfo(float).tiny)
        converged |= gain < tol
        if stop_when_converged and np.all(converged):
            break
    return BcdResult(s, value, sweeps, converged)


def coordinate_sweep(a, jamming, noise, s, choose) -> None:
    """One sweep l = 1..L of element-wise updates of s (N, M) in place (the last entry is never touched).

    a: (N, M) signal vectors; jamming: B as the operator interface of :class:`ExplicitJamming` (its
    ``start`` is called here); noise: (N,) > 0. For element l the ratio with the others fixed is
    f(theta) = (c1 + 2 Re(z1 e^{j theta})) / (c2 + 2 Re(z2 e^{j theta})) with c1 = |u'|^2 + |a_l|^2,
    z1 = conj(u') a_l, c2 = s^H B s + noise - 2 Re(z2 s_l), z2 = conj(g'), u' = a @ s - a_l s_l,
    g' = (B s)_l - B_ll s_l (docs/p2_phases.md; z1, z2 are half those of the docs). ``choose(element,
    c1, z1, c2, z2, s_l)`` returns the element's new value e (N,) of unit modulus; the signal amplitude,
    the denominator and the operator follow it (O(N M) per element for an explicit B).
    """
    a_t = np.ascontiguousarray(a.T)                        # a_t[l] = a[:, l]
    a_abs2_t = np.abs(a_t) ** 2
    b_diag_t = np.ascontiguousarray(jamming.diagonal().T)
    u = np.sum(a * s, axis=1)                               # a @ s
    den = jamming.start(s) + noise                          # s^H B s + noise
    for element in range(a.shape[1] - 1):                   # l of the docstring
        s_l = s[:, element]
        a_l = a_t[element]
        u_rest = u - a_l * s_l
        z1 = np.conj(u_rest) * a_l                          # half of z1 of the docs
        z2 = jamming.coordinate(element) - b_diag_t[element] * np.conj(s_l)   # conj(g'), half of z2
        c1 = u_rest.real ** 2 + u_rest.imag ** 2 + a_abs2_t[element]
        c2 = den - 2.0 * np.real(z2 * s_l)
        e = choose(element, c1, z1, c2, z2, s_l)
        u = u_rest + a_l * e
        den = c2 + 2.0 * np.real(z2 * e)
        jamming.move(element, e - s_l)
        s[:, element] = e


def _best_unit_phase(element, c1, z1, c2, z2, s_l):
    """The exact maximiser over the unit circle of an element's ratio (`best_phase_of_ratio`), for
    :func:`coordinate_sweep`; s_l where the ratio is constant."""
    return _argmax_unit_phase(c2 * z1 - c1 * z2, 2.0 * np.imag(z1 * np.conj(z2)), s_l)


def _ratio_rank_one(s, a, jamming, noise):
    """|a @ s|^2 / (s^H B s + noise) for s, a (N, M) and B as the operator ``jamming``."""
    signal = np.abs(np.sum(a * s, axis=-1)) ** 2
    return signal / (jamming.quadratic_form(s) + noise)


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
    jamming = _jamming_operator(B)
    candidates = [aligned_unit_modulus(a)]
    if isinstance(jamming, ExplicitJamming):
        candidates.append(generalised_eigen_start(a, jamming.B, noise))
    if s_warm is not None:
        candidates.append(np.asarray(s_warm, dtype=complex))
    values = np.stack([_ratio_rank_one(c, a, jamming, noise) for c in candidates])
    best = np.argmax(values, axis=0)
    s0 = np.stack(candidates)[best, np.arange(a.shape[0])]
    return bcd_maximise_ratio(a, jamming, noise, s0, tol=tol, max_sweeps=max_sweeps)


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
