"""The T sampled jammer vectors of P2 in factored form.

For the UAV at q[n] and a sampled jammer at x_t, the jammer's link vector (see :mod:`irs_lib.model.gains`) is
    b[n, t] = c[n] * [f[t] * h_ru[n], h_mu[n, t]]      (length L+1),
with the cascade factor f[t] = conj(h_mr[t]) in the paper's convention and h_mr[t] in the physical
one (:func:`irs_lib.model.gains.cascade_factor`). Below, h_mr[t] stands for conj(f[t]) (the
jammer-IRS channel itself in the paper's convention), so every formula holds in both conventions.
so the (N, T, L+1) array never needs to be formed: the sample powers |b[n, t] @ s[n]|^2 are one
(T, L) @ (L, N) product. The weighted matrix B[n] = sum_t alpha[n, t] conj(b[n, t]) b[n, t]^T of
P2.3 is diag(conj(h_ru[n])) G[n] diag(h_ru[n]) bordered by the direct path, with the (L, L) Gram
matrix G[n] = sum_t alpha[n, t] h_mr[t] h_mr[t]^H. G is computed one of two ways:

- while the per-sample outer products h_mr[t] h_mr[t]^H (a (T, L^2) table, shared by every slot and
  every subset of slots) fit :data:`irs_lib.core.chunks.CHUNK_BUDGET_BYTES`, as the single product
  (N, T) @ (T, L^2) (``explicit_fits``; T = 10^3: L <= 128);
- otherwise per slot, (alpha[n] * h_mr)^T @ conj(h_mr), (L, T) @ (T, L), in chunks of slots: T L^2
  work per slot but no T x L^2 storage (at L = 1024 the table would take 16 GB).

Where B need not be formed at all (the coordinate ascent of :mod:`irs_lib.solvers.phases.bcd` only
reads one coordinate of B s at a time), :meth:`FactoredJamming.weighted` gives B as an operator,
:class:`WeightedJamming`, whose state is the (N, T) sample amplitudes: O(N T) memory and O(N T)
work per coordinate, against O(N L^2) and O(N T L^2) for the explicit B.

:class:`FactoredJamming` has the array interface that :mod:`irs_lib.solvers.phases.algorithm1` uses for an explicit
``b`` (``shape``, slicing by slots, ``dense()``), so either can be passed to ``design_phases``.
"""

from __future__ import annotations

import numpy as np

from irs_lib.core.chunks import CHUNK_BUDGET_BYTES, chunk_size, slot_chunks


class FactoredJamming:
    """b[n, t] = scale[n] [f_mr[t] * h_ru[n], h_mu[n, t]].

    f_mr: (T, L) cascade factors of the samples (conj(h_mr) in the paper's convention, h_mr in the
    physical one; stored as h_mr = conj(f_mr)); h_ru: (N, L) IRS-UAV channels of the slots;
    h_mu: (N, T) direct jammer-UAV channels; scale: (N,) real (e.g. sqrt(p_m / noise)).
    groups: None (the samples of one jammer) or the sample counts of K jammers, in order (the samples of
    several jammers, :func:`union_of_jammers`): eq. (12)'s weights are then normalised per jammer.
    """

    groups: tuple | None = None

    def __init__(self, f_mr: np.ndarray, h_ru: np.ndarray, h_mu: np.ndarray, scale, _outer=None):
        self.h_mr = np.conj(np.asarray(f_mr, dtype=complex))
        n = np.shape(h_ru)[0]
        sc = np.broadcast_to(np.asarray(scale, dtype=float), (n,))
        # fold the per-slot scale into the slot factors
        self.h_ru = np.asarray(h_ru, dtype=complex) * sc[:, None]
        self.h_mu = np.asarray(h_mu, dtype=complex) * sc[:, None]
        self._outer = [] if _outer is None else _outer          # shared by every subset and scaled copy

    @classmethod
    def _raw(cls, h_mr, h_ru, h_mu, outer, groups=None):
        obj = cls.__new__(cls)
        obj.h_mr, obj.h_ru, obj.h_mu, obj._outer = h_mr, h_ru, h_mu, outer
        obj.groups = groups
        return obj

    @property
    def f_mr(self) -> np.ndarray:
        """(T, L) the samples' cascade factors."""
        return np.conj(self.h_mr)

    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.h_ru.shape[0], self.h_mr.shape[0], self.h_mr.shape[1] + 1)

    @property
    def ndim(self) -> int:
        return 3

    def __getitem__(self, idx) -> "FactoredJamming":
        """The same samples for a subset of slots (idx: slice, int array or bool mask)."""
        return FactoredJamming._raw(self.h_mr, self.h_ru[idx], self.h_mu[idx], self._outer, self.groups)

    def scaled(self, factor) -> "FactoredJamming":
        """b multiplied by a per-slot factor (N,)."""
        f = np.asarray(factor, dtype=float).reshape(-1, 1)
        return FactoredJamming._raw(self.h_mr, self.h_ru * f, self.h_mu * f, self._outer, self.groups)

    def is_finite(self) -> bool:
        return bool(np.all(np.isfinite(self.h_mr)) and np.all(np.isfinite(self.h_ru))
                    and np.all(np.isfinite(self.h_mu)))

    def amplitudes(self, s: np.ndarray) -> np.ndarray:
        """b[n, t] @ s[n] for s (N, L+1): (N, T)."""
        c = self.h_ru * s[:, :-1]                               # (N, L)
        return (np.conj(self.h_mr) @ c.T).T + self.h_mu * s[:, -1:]

    def powers(self, s: np.ndarray) -> np.ndarray:
        amp = self.amplitudes(s)
        return amp.real**2 + amp.imag**2

    @property
    def explicit_fits(self) -> bool:
        """Whether the (T, L^2) table of sample outer products fits CHUNK_BUDGET_BYTES (see the module docstring)."""
        t, L = self.h_mr.shape
        return 16.0 * t * L * L <= CHUNK_BUDGET_BYTES

    def _outer_products(self) -> np.ndarray:
        """(T, 2 L^2) real view of h_mr[t, l] conj(h_mr[t, k]), computed once."""
        if not self._outer:
            t, L = self.h_mr.shape
            outer = self.h_mr[:, :, None] * np.conj(self.h_mr)[:, None, :]
            self._outer.append(np.ascontiguousarray(outer.reshape(t, L * L)).view(np.float64))
        return self._outer[0]

    def _gram(self, alpha: np.ndarray) -> np.ndarray:
        """G[n] = sum_t alpha[n, t] h_mr[t] h_mr[t]^H, (N, L, L): one product with the outer-product
        table when it fits, else per slot in chunks (module docstring)."""
        n, t, m = self.shape
        L = m - 1
        if self.explicit_fits:
            return (alpha @ self._outer_products()).view(complex).reshape(n, L, L)
        G = np.empty((n, L, L), dtype=complex)
        conj_h = np.conj(self.h_mr)
        for sl in slot_chunks(n, chunk_size(16 * t * L)):                # (n, L, T) weighted samples per chunk
            G[sl] = np.matmul(np.swapaxes(alpha[sl, :, None] * self.h_mr[None], 1, 2), conj_h)
        return G

    def weighted_matrix(self, alpha: np.ndarray) -> np.ndarray:
        """B[n] = sum_t alpha[n, t] conj(b[n, t]) b[n, t]^T, (N, L+1, L+1) Hermitian."""
        n, t, m = self.shape
        L = m - 1
        alpha = np.asarray(alpha, dtype=float)
        C = self._gram(alpha)                                                    # sum_t alpha h_mr h_mr^H
        B = np.empty((n, m, m), dtype=complex)
        B[:, :L, :L] = np.conj(self.h_ru)[:, :, None] * C * self.h_ru[:, None, :]
        cross = np.conj(self.h_ru) * ((alpha * self.h_mu) @ self.h_mr)           # (N, L)
        B[:, :L, L] = cross
        B[:, L, :L] = np.conj(cross)
        B[:, L, L] = np.sum(alpha * (self.h_mu.real**2 + self.h_mu.imag**2), axis=1)
        return B

    def weighted(self, alpha: np.ndarray) -> "WeightedJamming":
        """The same B as :meth:`weighted_matrix`, as an operator that never forms it."""
        return WeightedJamming(self, alpha)

    def dense(self) -> np.ndarray:
        """The explicit (N, T, L+1) array (for methods that need every vector)."""
        refl = np.conj(self.h_mr)[None, :, :] * self.h_ru[:, None, :]
        return np.concatenate([refl, self.h_mu[:, :, None]], axis=-1)


def union_of_jammers(parts: list[FactoredJamming], relative_amplitudes, outer_cache=None) -> FactoredJamming:
    """The samples of K jammers as one FactoredJamming with ``groups`` set: parts[k] holds jammer k's samples,
    all built with the same slot scale (e.g. sqrt(p_0)); jammer k's rows are multiplied by the real
    relative_amplitudes[k] (sqrt(p_k / p_0)), so that every sample's power is its own jammer's."""
    rel = [float(r) for r in relative_amplitudes]
    h_mr = np.concatenate([p.h_mr * r for p, r in zip(parts, rel)])
    h_mu = np.concatenate([p.h_mu * r for p, r in zip(parts, rel)], axis=1)
    return FactoredJamming._raw(h_mr, parts[0].h_ru, h_mu, [] if outer_cache is None else outer_cache,
                                tuple(int(p.h_mr.shape[0]) for p in parts))


def group_slices(groups) -> list[slice]:
    """The sample columns of each jammer, for the counts ``groups``."""
    edges = np.concatenate([[0], np.cumsum(groups)]).astype(int)
    return [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])]


class WeightedJamming:
    """B[n] = sum_t alpha[n, t] conj(b[n, t]) b[n, t]^T of a :class:`FactoredJamming` b, as an operator.

    The interface of :mod:`irs_lib.solvers.phases.bcd` (``shape``, ``diagonal``,
    ``quadratic_form``, and the incremental ``start`` / ``coordinate`` / ``move``) in O(N T) memory.
    With w[n, t] = b[n, t] @ s[n] (the sample amplitudes at the current s) and v = alpha * w,
    (B s)_l = conj(h_ru[n, l]) sum_t h_mr[t, l] v[n, t] for l < L: one (N, T) @ (T,) product per
    coordinate, and moving s_l by delta adds alpha * conj(h_mr[:, l]) h_ru[n, l] delta to v.
    """

    def __init__(self, b: FactoredJamming, alpha: np.ndarray):
        self.b = b
        self.alpha = np.asarray(alpha, dtype=float)                              # (N, T)
        self.h_mr_t = np.ascontiguousarray(b.h_mr.T)                             # (L, T)
        self.h_mr_conj_t = np.conj(self.h_mr_t)
        self.v = None
        self._step = np.empty(self.alpha.shape, dtype=complex)

    @property
    def f_mr(self) -> np.ndarray:
        """(T, L) the samples' cascade factors."""
        return np.conj(self.h_mr)

    @property
    def shape(self) -> tuple[int, int, int]:
        n, _, m = self.b.shape
        return (n, m, m)

    def diagonal(self) -> np.ndarray:
        """Re(B[n]_ll), (N, L+1)."""
        b = self.b
        mr2 = b.h_mr.real**2 + b.h_mr.imag**2                                    # (T, L)
        ru2 = b.h_ru.real**2 + b.h_ru.imag**2                                    # (N, L)
        direct = np.sum(self.alpha * (b.h_mu.real**2 + b.h_mu.imag**2), axis=1)
        return np.concatenate([ru2 * (self.alpha @ mr2), direct[:, None]], axis=1)

    def quadratic_form(self, s: np.ndarray) -> np.ndarray:
        """s^H B s = sum_t alpha |b_t @ s|^2, (N,)."""
        return np.sum(self.alpha * self.b.powers(s), axis=1)

    def start(self, s: np.ndarray) -> np.ndarray:
        """Take s (N, L+1) as the current point; returns s^H B s (N,)."""
        w = self.b.amplitudes(s)
        self.v = self.alpha * w
        return np.real(np.sum(np.conj(w) * self.v, axis=1))

    def coordinate(self, element: int) -> np.ndarray:
        """conj((B s)_l) at the current point, (N,), for the element l = ``element`` < L."""
        return self.b.h_ru[:, element] * np.conj(self.v @ self.h_mr_t[element])

    def move(self, element: int, delta: np.ndarray) -> None:
        """The current point's element l = ``element`` (< L) changes by delta (N,)."""
        step = np.multiply(self.alpha, self.h_mr_conj_t[element], out=self._step)  # (N, T), no new allocation
        step *= (self.b.h_ru[:, element] * delta)[:, None]
        self.v += step
