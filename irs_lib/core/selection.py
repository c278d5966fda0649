"""The k largest entries of each row, in linear time per row."""

from __future__ import annotations

import numpy as np


def top_k_stable(values: np.ndarray, k: int) -> np.ndarray:
    """Column indices of the k largest entries of each row of ``values`` (n, m), largest first, ties to the lower
    index: exactly ``np.argsort(-values, axis=1, kind="stable")[:, :k]``, (n, min(k, m)) ints.

    A partition (``np.argpartition``, linear in m) finds each row's k-th largest value; where exactly k entries
    reach it, they are the answer, ordered among themselves by a stable sort of k values. Rows with ties at the
    k-th value or NaNs take the full stable sort, so the result never depends on which tied entry the partition
    happened to pick."""
    values = np.asarray(values)
    if values.ndim != 2:
        raise ValueError(f"values: expected a 2-D array (rows, columns), got shape {values.shape}")
    if k < 1:
        raise ValueError(f"k: the number of entries kept per row must be >= 1, got {k}")
    n, m = values.shape
    neg = -values
    if k >= m or n == 0:
        return np.argsort(neg, axis=1, kind="stable")[:, :k]
    part = np.argpartition(neg, k - 1, axis=1)[:, :k]
    kth = np.take_along_axis(neg, part, axis=1).max(axis=1)              # the k-th smallest of -values
    reach = neg <= kth[:, None]
    exact = reach.sum(axis=1) == k                                       # False on ties at the k-th value and NaNs
    out = np.empty((n, k), dtype=np.intp)
    if exact.any():
        idx = np.nonzero(reach[exact])[1].reshape(-1, k)                 # ascending column order
        order = np.argsort(np.take_along_axis(neg[exact], idx, axis=1), axis=1, kind="stable")
        out[exact] = np.take_along_axis(idx, order, axis=1)
    if not exact.all():
        out[~exact] = np.argsort(neg[~exact], axis=1, kind="stable")[:, :k]
    return out
