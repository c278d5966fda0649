"""b-bit (discrete) IRS phases: (P2.3) over the alphabet {2 pi k / 2^b : k = 0..2^b - 1}.

With b bits (``design.phase_bits``, 1..8) each element's phase theta_l is one of K = 2^b points, and
(P2.3) becomes

    max_s  f(s) = |a @ s|^2 / (s^H B s + sigma^2)   s.t. s_l = e^{j 2 pi k_l / K}, k_l in {0..K-1},
                                                        l = 1..L,  s_{L+1} = 1,

a finite problem of K^L points. Shapes as in :mod:`irs_lib.solvers.phases.bcd`: a (N, M) signal
vectors, B (N, M, M) alpha-weighted jamming (or an operator of it,
:class:`~irs_lib.solvers.phases.bcd.ExplicitJamming`), noise (N,) or a scalar (the ratio is
scale-free; callers normalise by the noise power), M = L + 1; phases in radians, alphabet indices int (N, L).

- :func:`discrete_coordinate_ascent`: exact coordinate ascent over the alphabet. With the other
  elements fixed, s^H Q s = c + Re(z e^{j theta_l}) for Q in {A, B} (the same one-dimensional ratio
  as the continuous ascent, :func:`irs_lib.solvers.phases.bcd.coordinate_sweep`), so the ratio is
  evaluated at all K alphabet points and the element moves to the best one when it beats the current
  one: f never decreases, and the ascent stops after a sweep that moves no element (a fixed point:
  every element is optimal over the alphabet given the others). O(N M K) per sweep for the ratios
  plus the continuous ascent's O(N M^2) (explicit B) per sweep.
- :func:`solve_p23_discrete`: that ascent from the quantised continuous solution (each phase rounded
  to the nearest alphabet point, :func:`quantise_phases_rad`), so it is never below plain rounding.
- :func:`enumerate_p23`: the exact optimum of one slot by enumerating all K^L phase vectors
  (refused above :data:`MAX_ENUMERATION_VECTORS`: L <= 8 at b = 2, L <= 16 at b = 1), to measure
  the ascent's gap.

The continuous relaxation (P2.5, the SDR) bounds the discrete optimum from above: the alphabet lies
on the unit circle. Derivations and the measured gaps: docs/p2_phases.md, "Discrete phases".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irs_lib.core.errors import ConfigError
from irs_lib.model.gains import unit_modulus_vector
from irs_lib.solvers.phases.bcd import _jamming_operator, _ratio_rank_one, coordinate_sweep
from irs_lib.solvers.phases.methods import MAX_PHASE_BITS, MIN_PHASE_BITS
from irs_lib.solvers.phases.unit_modulus import TWO_PI, phases_of, quadratic_form

#: :func:`enumerate_p23` refuses problems with more phase vectors than this (K^L).
MAX_ENUMERATION_VECTORS = 2 ** 16

#: An element moves only when its best alphabet point beats the current one by more than this,
#: relatively: the ratios of one element are computed to a few ulps, so a smaller "gain" may be
#: rounding, and the margin keeps the ascent from cycling between equal points.
MOVE_REL = 1e-12


def check_phase_bits(bits, where: str = "phase_bits") -> int:
    """bits as an int in [MIN_PHASE_BITS, MAX_PHASE_BITS], or a ConfigError naming ``where`` and the range."""
    integral = isinstance(bits, (int, np.integer)) and not isinstance(bits, bool)
    if not integral or not MIN_PHASE_BITS <= bits <= MAX_PHASE_BITS:
        raise ConfigError(f"{where} must be null (continuous phases) or an integer "
                          f"{MIN_PHASE_BITS}..{MAX_PHASE_BITS}, got {bits!r}")
    return int(bits)


def phase_alphabet_rad(bits: int) -> np.ndarray:
    """The K = 2^bits phases 2 pi k / K, k = 0..K-1, radians: (K,)."""
    n_levels = 2 ** check_phase_bits(bits)
    return TWO_PI * np.arange(n_levels) / n_levels


def alphabet_indices(theta_rad: np.ndarray, bits: int) -> np.ndarray:
    """Index k of the alphabet point nearest to each phase (on the circle): (...,) radians -> (...,) int in [0, K)."""
    n_levels = 2 ** check_phase_bits(bits)
    return np.mod(np.rint(np.asarray(theta_rad, dtype=float) * (n_levels / TWO_PI)), n_levels).astype(int)


def quantise_phases_rad(theta_rad: np.ndarray, bits: int) -> np.ndarray:
    """Each phase rounded to the nearest alphabet point, in [0, 2 pi): (...,) -> (...,) radians, exactly
    the values of :func:`phase_alphabet_rad` (an error of at most pi / 2^bits per element)."""
    return phase_alphabet_rad(bits)[alphabet_indices(theta_rad, bits)]


def alphabet_vectors(k: np.ndarray, bits: int) -> np.ndarray:
    """s = [e^{j 2 pi k_1 / K}, ..., e^{j 2 pi k_L / K}, 1] from indices k (..., L): (..., L+1) complex."""
    return unit_modulus_vector(phase_alphabet_rad(bits)[np.asarray(k, dtype=int)])


@dataclass(frozen=True)
class DiscreteResult:
    """Result of the discrete coordinate ascent on N slots.

    k: (N, L) alphabet indices; theta_rad: (N, L) the phases 2 pi k / 2^bits (exactly on the alphabet);
    s: (N, L+1) the vectors (last entry 1); value: (N,) the ratio f(s) (linear SINR);
    sweeps: (N,) sweeps in which the slot moved an element, plus its final sweep that moved none;
    converged: (N,) bool, the last sweep moved no element of the slot (False at the sweep cap).
    """

    k: np.ndarray
    theta_rad: np.ndarray
    s: np.ndarray
    value: np.ndarray
    sweeps: np.ndarray
    converged: np.ndarray


def discrete_coordinate_ascent(a, B, noise, k0, bits: int, max_sweeps: int = 1000) -> DiscreteResult:
    """Exact element-wise coordinate ascent for (P2.3) over the b-bit alphabet, batched over slots.

    a: (N, M) signal vectors; B: (N, M, M) Hermitian PSD or an operator of it
    (:class:`~irs_lib.solvers.phases.bcd.ExplicitJamming`); noise: (N,) or scalar > 0; k0: (N, L)
    start indices; bits: 1..8. Each sweep visits l = 1..L: with the others fixed the element's ratio
    is (c1 + 2 Re(z1 e)) / (c2 + 2 Re(z2 e)) for e on the unit circle
    (:func:`irs_lib.solvers.phases.bcd.coordinate_sweep`); it is evaluated at the K alphabet points,
    (N, K), and the element takes the best point where that beats the current one by more than
    :data:`MOVE_REL` (relative). f never decreases (up to rounding); a slot is converged after a sweep
    that moves none of its elements (no sweep from that point can move one). Stops when every slot is
    converged, or at max_sweeps. O(N M K) per sweep for the ratios, plus the operator's moves.
    """
    bits = check_phase_bits(bits)
    a = np.asarray(a, dtype=complex)
    jamming = _jamming_operator(B)
    n_slots, m = a.shape
    k = np.array(k0, dtype=int)
    if tuple(jamming.shape) != (n_slots, m, m) or k.shape != (n_slots, m - 1):
        raise ConfigError(f"need a (N, M), B (N, M, M), k0 (N, M-1); got {a.shape}, {tuple(jamming.shape)}, {k.shape}")
    noise = np.broadcast_to(np.asarray(noise, dtype=float), (n_slots,))
    table = np.exp(1j * phase_alphabet_rad(bits))           # (K,)
    s = alphabet_vectors(k, bits)
    rows = np.arange(n_slots)
    sweeps = np.zeros(n_slots, dtype=int)
    converged = np.zeros(n_slots, dtype=bool)
    moved = np.zeros(n_slots, dtype=bool)

    def choose(element, c1, z1, c2, z2, s_l):
        num = c1[:, None] + 2.0 * np.real(z1[:, None] * table[None, :])       # (N, K)
        den = c2[:, None] + 2.0 * np.real(z2[:, None] * table[None, :])
        values = num / den
        best = np.argmax(values, axis=1)
        current = k[:, element]
        move = values[rows, best] - values[rows, current] > MOVE_REL * np.abs(values[rows, current])
        new = np.where(move, best, current)
        k[:, element] = new
        moved[:] |= move
        return np.where(move, table[new], s_l)

    if m > 1:
        for _ in range(max_sweeps):
            moved[:] = False
            coordinate_sweep(a, jamming, noise, s, choose)
            sweeps += ~converged
            converged |= ~moved
            if np.all(converged):
                break
    else:
        converged[:] = True
    s = alphabet_vectors(k, bits)                            # exactly the table's values
    return DiscreteResult(k=k, theta_rad=phase_alphabet_rad(bits)[k], s=s,
                          value=_ratio_rank_one(s, a, jamming, noise), sweeps=sweeps,
                          converged=converged)


def solve_p23_discrete(a, B, noise, s_continuous, bits: int, max_sweeps: int = 1000) -> DiscreteResult:
    """(P2.3) over the b-bit alphabet for N slots: the continuous solution s_continuous (N, M) (unit
    modulus, last entry 1; its phases relative to the last entry) rounded to the nearest alphabet
    point, then :func:`discrete_coordinate_ascent` (so the value is never below the rounded one)."""
    k0 = alphabet_indices(phases_of(np.asarray(s_continuous, dtype=complex)), bits)
    return discrete_coordinate_ascent(a, B, noise, k0, bits, max_sweeps=max_sweeps)


def enumerate_p23(a, B, noise, bits: int) -> tuple[np.ndarray, float]:
    """The exact optimum of (P2.3) over the b-bit alphabet for one slot, by enumerating all K^L vectors.

    a: (M,) signal vector, B: (M, M) Hermitian PSD, noise > 0 (scalar). Refused (ConfigError) when
    K^L > :data:`MAX_ENUMERATION_VECTORS`. Returns (k (L,) the best indices, the best ratio f, linear).
    O(K^L M^2) time, in blocks of 4096 vectors.
    """
    bits = check_phase_bits(bits)
    a = np.asarray(a, dtype=complex)
    B = np.asarray(B, dtype=complex)
    n_elements = a.shape[0] - 1
    n_levels = 2 ** bits
    n_vectors = n_levels ** n_elements
    if n_vectors > MAX_ENUMERATION_VECTORS:
        raise ConfigError(f"enumerate_p23: K^L = {n_levels}^{n_elements} = {n_vectors} phase vectors exceeds "
                          f"{MAX_ENUMERATION_VECTORS} (L <= 8 at b = 2, L <= 16 at b = 1)")
    best_k, best_value = np.zeros(n_elements, dtype=int), -np.inf
    for first in range(0, n_vectors, 4096):
        codes = np.arange(first, min(first + 4096, n_vectors))
        k = (codes[:, None] // n_levels ** np.arange(n_elements)[None, :]) % n_levels      # (V, L)
        s = alphabet_vectors(k, bits)
        values = np.abs(s @ a) ** 2 / (quadratic_form(s, B[None]) + noise)
        i = int(np.argmax(values))
        if values[i] > best_value:
            best_k, best_value = k[i], float(values[i])
    return best_k, best_value
