"""Unit-modulus phase vectors and the quadratic forms of P2, shared by every P2 solver.

For one slot, the IRS phases theta in R^L enter through s = [e^{j theta_1}, ..., e^{j theta_L}, 1]
(length M = L + 1; the last entry is the direct path, fixed to 1;
:func:`irs_lib.model.gains.unit_modulus_vector` builds it). With Hermitian PSD matrices A (signal,
A = conj(a) a^T so that s^H A s = |a @ s|^2) and B (alpha-weighted jamming,
B = sum_t alpha_t conj(b_t) b_t^T) and the noise power sigma^2, the ratio of (P2.3) is
f(s) = s^H A s / (s^H B s + sigma^2).

Every function takes batched arrays (a leading slot axis, or none): s (..., M), A and B
(..., M, M), in any consistent power units (the ratio is scale-free).

Derivations: docs/p2_phases.md.
"""

from __future__ import annotations

import numpy as np

from irs_lib.model.gains import aligned_phases, unit_modulus_vector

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


def signal_matrix(a: np.ndarray) -> np.ndarray:
    """A = conj(a) a^T, so that s^H A s = |a @ s|^2: a (..., M) -> (..., M, M)."""
    a = np.asarray(a, dtype=complex)
    return np.conj(a)[..., :, None] * a[..., None, :]
