"""Lower bounds on the average rate (1/N) sum_n r_n(x) over a box, for the static search
(docs/certified_worst_case.md, section 6): the envelope bound (1/N) sum_n r_n(UB_n(box)) and the
second-order Taylor bound on the average itself. They read only a channel model's
:class:`~irs_lib.evaluation.certify.gain_bound.BoxBounds`, so they serve every channel model."""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from irs_lib.evaluation.certify.gain_bound import BoxBounds, GainBound
from irs_lib.evaluation.certify.rates import SlotRates


def static_box_bounds(model: GainBound, rates: SlotRates, lo_m: np.ndarray, hi_m: np.ndarray,
                      gain_cap: np.ndarray | None = None):
    """Lower bounds on the average rate (1/N) sum_n r_n(x) over each box's admissible points, and an incumbent.

    lo_m, hi_m (B, 3). Returns (lb (B,), lb_envelope (B,), lb_taylor (B,), value (B,), point_m (B, 3)):
    lb = max(lb_envelope, lb_taylor) with lb_envelope = (1/N) sum_n r_n(UB_n(box)) and lb_taylor the
    second-order bound on the average itself (-inf where a Hessian bound is infinite); value is the
    average rate at the admissible point point_m (inf where none was found). gain_cap (N,): optional certified
    upper bounds on each slot's gain over the whole region (the per-slot certificate's), which cap UB_n.
    """
    n = len(rates.signal_w)
    slot = np.tile(np.arange(n), len(lo_m))
    bb = model.box_bounds(slot, np.repeat(lo_m, n, axis=0), np.repeat(hi_m, n, axis=0), slots_tiled=True)
    return bounds_of_pairs(bb, rates, lo_m, hi_m, gain_cap)


def bounds_of_pairs(bb: BoxBounds, rates: SlotRates, lo_m: np.ndarray, hi_m: np.ndarray,
                    gain_cap: np.ndarray | None = None):
    """:func:`static_box_bounds` from the boxes' bounds bb (box-major pairs, every slot of each box)."""
    n = len(rates.signal_w)
    b = len(lo_m)
    slot = np.tile(np.arange(n), b)
    ub = bb.ub if gain_cap is None else np.minimum(bb.ub, np.tile(gain_cap, b))
    lb_env = rates.rate(slot, ub).reshape(b, n).mean(axis=1)
    lb_taylor = static_taylor_lower_bound(rates, slot, bb, 0.5 * (hi_m - lo_m))
    has_point = np.isfinite(bb.g_point[::n])
    value = rates.rate(slot, np.where(np.isfinite(bb.g_point), bb.g_point, 0.0)).reshape(b, n).mean(axis=1)
    return np.maximum(lb_env, lb_taylor), lb_env, lb_taylor, np.where(has_point, value, np.inf), bb.point_m[::n]


def merge_slots(first: BoxBounds, second: BoxBounds, idx_first: np.ndarray, idx_second: np.ndarray) -> BoxBounds:
    """The bounds of every slot of B boxes from those of two complementary slot sets (box-major pairs of
    idx_first, then of idx_second, each for the same B boxes), in box-major order of slots 0..N-1."""
    n1, n2 = len(idx_first), len(idx_second)
    b = len(first.ub) // n1 if n1 else len(second.ub) // n2
    where = np.empty(n1 + n2, dtype=np.int64)
    where[idx_first] = np.arange(n1)
    where[idx_second] = n1 + np.arange(n2)

    def merged(x1, x2):
        both = np.concatenate([x1.reshape((b, n1) + x1.shape[1:]), x2.reshape((b, n2) + x2.shape[1:])], axis=1)
        return both[:, where].reshape((b * (n1 + n2),) + x1.shape[1:])

    return BoxBounds(*(merged(getattr(first, f.name), getattr(second, f.name)) for f in fields(BoxBounds)))


def static_taylor_lower_bound(rates: SlotRates, slot: np.ndarray, bb: BoxBounds, half_m: np.ndarray) -> np.ndarray:
    """Second-order lower bound on (1/N) sum_n r_n(x) over each box, (B,); bb holds box-major pairs (B * N),
    half_m (B, 3) the half-widths. -inf where a slot's Hessian bound is infinite."""
    n = len(slot) // len(half_m)
    r2 = np.repeat(np.einsum("bk,bk->b", half_m, half_m), n)
    lin = np.einsum("pk,pk->p", np.abs(bb.grad_g), np.repeat(half_m, n, axis=0))
    with np.errstate(invalid="ignore"):
        g_low = np.maximum(bb.g_centre - lin - 0.5 * bb.hess_g * r2, 0.0)
        grad_sup = np.linalg.norm(bb.grad_g, axis=-1) + bb.hess_g * np.sqrt(r2)
        d1_low, d2_low = rates.derivatives(slot, g_low)
        hess_r = np.abs(d1_low) * bb.hess_g + d2_low * grad_sup**2
        d1, _ = rates.derivatives(slot, bb.g_centre)
        grad_r = (d1[:, None] * bb.grad_g).reshape(-1, n, 3).mean(axis=1)             # (B, 3)
        mean_r = rates.rate(slot, bb.g_centre).reshape(-1, n).mean(axis=1)
        curv = hess_r.reshape(-1, n).mean(axis=1)
        lb = mean_r - np.einsum("bk,bk->b", np.abs(grad_r), half_m) - 0.5 * curv * r2[::n]
    return np.where(np.isfinite(lb), lb, -np.inf)
