"""The T sampled jammer vectors of P2 in factored form.

For the UAV at q[n] and a sampled jammer at x_t, the jammer's link vector (see :mod:`irs_lib.model.gains`) is
    b[n, t] = c[n] * [f[t] * h_ru[n], h_mu[n, t]]      (length L+1),
with f[t] = conj(h_mr[t]) in the paper's cascade convention and h_mr[t] in the physical one
(:func:`irs_lib.model.gains.cascade_factor`),
so the (N, T, L+1) array never needs to be formed: the sample powers |b[n, t] @ s[n]|^2 are one
(T, L) @ (L, N) product, and the weighted matrix B[n] = sum_t alpha[n, t] conj(b[n, t]) b[n, t]^T of
P2.3 is a single (N, T) @ (T, L^2) product with the per-sample outer products conj(f[t]) f[t]^T,
which do not depend on the slot (computed once and shared by every subset of slots).

:class:`FactoredJamming` has the array interface that :mod:`irs_lib.solvers.phases.algorithm1` uses for an explicit
``b`` (``shape``, slicing by slots, ``dense()``), so either can be passed to ``design_phases``.
"""

from __future__ import annotations

import numpy as np


class FactoredJamming:
    """b[n, t] = scale[n] [f_mr[t] * h_ru[n], h_mu[n, t]].

    f_mr: (T, L) transmitter-IRS factors of the samples' cascades (conj(h_mr) in the paper's
    convention, h_mr in the physical one); h_ru: (N, L) IRS-UAV channels of the slots;
    h_mu: (N, T) direct jammer-UAV channels; scale: (N,) real (e.g. sqrt(p_m / noise)).
    """

    def __init__(self, f_mr: np.ndarray, h_ru: np.ndarray, h_mu: np.ndarray, scale, _outer=None):
        self.f_mr = np.asarray(f_mr, dtype=complex)
        n = np.shape(h_ru)[0]
        sc = np.broadcast_to(np.asarray(scale, dtype=float), (n,))
        # fold the per-slot scale into the slot factors
        self.h_ru = np.asarray(h_ru, dtype=complex) * sc[:, None]
        self.h_mu = np.asarray(h_mu, dtype=complex) * sc[:, None]
        self._outer = [] if _outer is None else _outer          # shared by every subset and scaled copy

    @classmethod
    def _raw(cls, f_mr, h_ru, h_mu, outer):
        obj = cls.__new__(cls)
        obj.f_mr, obj.h_ru, obj.h_mu, obj._outer = f_mr, h_ru, h_mu, outer
        return obj

    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.h_ru.shape[0], self.f_mr.shape[0], self.f_mr.shape[1] + 1)

    @property
    def ndim(self) -> int:
        return 3

    def __getitem__(self, idx) -> "FactoredJamming":
        """The same samples for a subset of slots (idx: slice, int array or bool mask)."""
        return FactoredJamming._raw(self.f_mr, self.h_ru[idx], self.h_mu[idx], self._outer)

    def scaled(self, factor) -> "FactoredJamming":
        """b multiplied by a per-slot factor (N,)."""
        f = np.asarray(factor, dtype=float).reshape(-1, 1)
        return FactoredJamming._raw(self.f_mr, self.h_ru * f, self.h_mu * f, self._outer)

    def is_finite(self) -> bool:
        return bool(np.all(np.isfinite(self.f_mr)) and np.all(np.isfinite(self.h_ru)) and np.all(np.isfinite(self.h_mu)))

    def amplitudes(self, s: np.ndarray) -> np.ndarray:
        """b[n, t] @ s[n] for s (N, L+1): (N, T)."""
        c = self.h_ru * s[:, :-1]                               # (N, L)
        return (self.f_mr @ c.T).T + self.h_mu * s[:, -1:]

    def powers(self, s: np.ndarray) -> np.ndarray:
        amp = self.amplitudes(s)
        return amp.real**2 + amp.imag**2

    def _outer_products(self) -> np.ndarray:
        """(T, 2 L^2) real view of conj(f_mr[t, l]) f_mr[t, k], computed once."""
        if not self._outer:
            t, L = self.f_mr.shape
            outer = np.conj(self.f_mr)[:, :, None] * self.f_mr[:, None, :]
            self._outer.append(np.ascontiguousarray(outer.reshape(t, L * L)).view(np.float64))
        return self._outer[0]

    def weighted_matrix(self, alpha: np.ndarray) -> np.ndarray:
        """B[n] = sum_t alpha[n, t] conj(b[n, t]) b[n, t]^T, (N, L+1, L+1) Hermitian."""
        n, t, m = self.shape
        L = m - 1
        alpha = np.asarray(alpha, dtype=float)
        C = (alpha @ self._outer_products()).view(complex).reshape(n, L, L)      # sum_t alpha conj(f) f^T
        B = np.empty((n, m, m), dtype=complex)
        B[:, :L, :L] = np.conj(self.h_ru)[:, :, None] * C * self.h_ru[:, None, :]
        cross = np.conj(self.h_ru) * ((alpha * self.h_mu) @ np.conj(self.f_mr))  # (N, L)
        B[:, :L, L] = cross
        B[:, L, :L] = np.conj(cross)
        B[:, L, L] = np.sum(alpha * (self.h_mu.real**2 + self.h_mu.imag**2), axis=1)
        return B

    def dense(self) -> np.ndarray:
        """The explicit (N, T, L+1) array (for methods that need every vector)."""
        refl = self.f_mr[None, :, :] * self.h_ru[:, None, :]
        return np.concatenate([refl, self.h_mu[:, :, None]], axis=-1)
