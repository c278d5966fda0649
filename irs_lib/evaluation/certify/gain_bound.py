"""What the searches need of a channel model: its jamming gain g_n(x) at points and certified bounds
on it over boxes (:class:`GainBound`), and the bounds' common result type (:class:`BoxBounds`).

A channel model adds one module that implements :class:`GainBound` (the far-field one is
:mod:`irs_lib.evaluation.certify.far_field`); the per-slot and static searches, the static lower
bound and the branch and bound read nothing else of it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from irs_lib.core.errors import CertificationError
from irs_lib.evaluation.certify.boxes import admissible_points
from irs_lib.model.jammer import JammerRegion
from irs_lib.model.system import System

ROUNDING_ALLOWANCE = 1e-11       # relative slack added to every bound for floating-point rounding (phases ~1e3 rad)
CASCADE_SIGN = {"paper": 1.0, "physical": -1.0}     # sigma: the sign of each element's jammer-IRS phase


def cascade_sign(system: System) -> float:
    """sigma of the system's cascade convention (irs_lib.model.gains.cascade_factor): +1 for ``paper``
    (conj(h_mr,l): the jammer-element phase enters with +), -1 for ``physical`` (h_mr,l)."""
    try:
        return CASCADE_SIGN[system.cascade_convention]
    except KeyError:
        raise CertificationError(f"scenario.cascade_convention = {system.cascade_convention!r}: the certified "
                                 f"evaluator has no bound for it (certified: {', '.join(CASCADE_SIGN)})") from None


@dataclass
class BoxBounds:
    """Per (slot, box) pair, (P,) arrays unless noted.

    ub = min(ub_envelope, ub_taylor) plus the rounding allowance: certified upper bound on g over the
    box's admissible points (ub_taylor holds over the whole box, inf where the box touches the UAV or
    the IRS); g_centre, grad_g (P, 3) and hess_g: g at the centre, its gradient there and a bound on
    |d^2 g / dt^2| over the whole box; g_point at point_m (P, 3): the gain at an admissible point of
    the box (-inf where none was found)."""

    ub: np.ndarray
    ub_envelope: np.ndarray
    ub_taylor: np.ndarray
    g_centre: np.ndarray
    grad_g: np.ndarray
    hess_g: np.ndarray
    g_point: np.ndarray
    point_m: np.ndarray


class GainBound(Protocol):
    """A channel model's jamming gain for a fixed design (q, theta) of N slots, and its box bounds.

    region: the admissible region; n_elements: L (sizes the chunks). gain(slot (P,), x_m (P, 3)) -> (P,)
    linear gains g_slot[p](x_m[p]); box_bounds(slot (P,), lo_m (P, 3), hi_m (P, 3), slots_tiled) ->
    :class:`BoxBounds`. slots_tiled: the pairs are box-major blocks holding every slot once
    (slot = tile(arange(N), B)), which a model may exploit. for_slots(idx) -> the same design restricted to
    the slots idx (the static search bounds a subset of slots first). Optional: box_bounds_shared(lo_m, hi_m
    (B, 3), active (B, N) bool) -> (BoxBounds of the active pairs, box (P,), slot (P,)), each box's own terms
    formed once; the per-slot search then shares its boxes between slots (branch_and_bound_shared).
    """

    region: JammerRegion

    @property
    def n_elements(self) -> int: ...

    def gain(self, slot: np.ndarray, x_m: np.ndarray) -> np.ndarray: ...

    def box_bounds(self, slot: np.ndarray, lo_m: np.ndarray, hi_m: np.ndarray,
                   slots_tiled: bool = False) -> BoxBounds: ...

    def for_slots(self, idx: np.ndarray) -> "GainBound": ...


def gains_at(model: GainBound, slot: np.ndarray, x_m: np.ndarray, chunk: int) -> np.ndarray:
    """g_slot[p](x_m[p]) for P pairs, chunk pairs at a time; -inf where x is not admissible. (P,)."""
    g = np.full(len(slot), -np.inf)
    ok = admissible_points(model.region, x_m)
    idx = np.nonzero(ok)[0]
    for s in range(0, len(idx), chunk):
        sel = idx[s: s + chunk]
        g[sel] = model.gain(slot[sel], x_m[sel])
    return g
