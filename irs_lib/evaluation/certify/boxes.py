"""Boxes of the admissible region: the initial partition, the octant split, the nearest and farthest
points of a box, the region test, and the projection of points onto the region.

Boxes are axis-aligned, [lo, hi] with lo_m, hi_m (B, 3) metres; they all lie in the hemisphere's
bounding box [c - (D_m, D_m, 0), c + (D_m, D_m, D_m)] (docs/certified_worst_case.md, section 7).
"""

from __future__ import annotations

import numpy as np

from irs_lib.model.jammer import JammerRegion

INITIAL_BOXES_PER_RADIUS = 4     # the first partition: cubes of side D_m / 4
EXACT_STEPS = 10                 # inward steps of a projected point (the last one 2^9 units in the last place)


def unit_and_distance(points_m: np.ndarray, origin_m: np.ndarray):
    """Unit vectors from origin to each point (P, 3) and the distances (P,), metres."""
    rel = points_m - origin_m
    d = np.sqrt(np.einsum("pk,pk->p", rel, rel))
    return rel / np.maximum(d, 1e-300)[:, None], d


def box_nearest_m(p_m, lo_m, hi_m) -> np.ndarray:
    """Distance from p to the closest point of each box [lo, hi]; (P, 3) arrays (or p (3,)) -> (P,)."""
    gap = np.maximum(np.maximum(lo_m - p_m, p_m - hi_m), 0.0)
    return np.sqrt(np.einsum("pk,pk->p", gap, gap))


def box_farthest_m(p_m, lo_m, hi_m) -> np.ndarray:
    """Distance from p to the farthest corner of each box; -> (P,)."""
    far = np.maximum(np.abs(p_m - lo_m), np.abs(p_m - hi_m))
    return np.sqrt(np.einsum("pk,pk->p", far, far))


def meets_region(region: JammerRegion, lo_m: np.ndarray, hi_m: np.ndarray) -> np.ndarray:
    """False only for boxes that certainly miss the admissible region (boxes lie in z >= c_z): (B,)."""
    ok = box_nearest_m(region.center_m, lo_m, hi_m) <= region.radius_m
    if region.excludes:
        ok &= box_farthest_m(region.irs_m, lo_m, hi_m) >= region.min_irs_distance_m
    return ok


def _outside_exactly(region: JammerRegion, y_m: np.ndarray):
    """Where the points (P, 3) violate the cap or the exclusion ball with no tolerance, in the arithmetic of
    :meth:`JammerRegion.admissible`: (beyond the cap (P,), inside the ball (P,))."""
    rel = y_m - region.center_m
    beyond = np.sqrt(np.einsum("pk,pk->p", rel, rel)) > region.radius_m
    if not region.excludes:
        return beyond, np.zeros(len(y_m), dtype=bool)
    return beyond, unit_and_distance(y_m, region.irs_m)[1] < region.min_irs_distance_m


def project_admissible(region: JammerRegion, x_m: np.ndarray):
    """A nearby admissible point for each x (P, 3): the hemisphere projection, pushed out of the
    exclusion ball radially; a point that already satisfies the region's constraints exactly is kept
    as it is. Returns (points (P, 3), ok (P,)); ok is False where the result is not admissible.

    The projection rounds, so a projected point can land a few units in the last place beyond the cap or
    inside the ball; such points are stepped inwards by 1, 2, 4, ... units in the last place of their
    coordinates (at most EXACT_STEPS steps, far below ADMISSIBLE_TOL_M) until they satisfy the
    constraints exactly, so that an admissible result lies in the region itself, not only within the
    tolerance of :meth:`JammerRegion.admissible`.
    """
    rel = x_m - region.center_m
    r = np.sqrt(np.einsum("pk,pk->p", rel, rel))
    in_hemisphere = (r <= region.radius_m) & (rel[:, 2] >= 0.0)
    y = np.where(in_hemisphere[:, None], x_m, region.project_to_hemisphere(x_m))
    if region.excludes:
        u, d = unit_and_distance(y, region.irs_m)
        inside = d < region.min_irs_distance_m
        y = np.where(inside[:, None], region.irs_m + region.min_irs_distance_m * u, y)
    ok = region.admissible(y)
    ulp = np.spacing(np.max(np.abs(y), axis=1))
    for step in range(EXACT_STEPS):
        beyond, inside = _outside_exactly(region, y)
        beyond, inside = beyond & ok, inside & ok
        if not np.any(beyond | inside):
            break
        shift = 2.0**step * ulp
        u_c, d_c = unit_and_distance(y[beyond], region.center_m)
        y[beyond] = region.center_m + u_c * (d_c - shift[beyond])[:, None]
        if np.any(inside):
            u_r, d_r = unit_and_distance(y[inside], region.irs_m)
            y[inside] = region.irs_m + u_r * (d_r + shift[inside])[:, None]
    return y, region.admissible(y)


def onto_region(region: JammerRegion, x_m: np.ndarray):
    """Candidate positions (P, 3) made exactly admissible: those admissible within the region's tolerance
    are projected onto it (:func:`project_admissible`, the identity on points already inside), the others
    are returned unchanged. Returns (points (P, 3), admissible (P,))."""
    ok = region.admissible(x_m)
    y, _ = project_admissible(region, x_m)
    return np.where(ok[:, None], y, x_m), ok


def initial_boxes(region: JammerRegion):
    """A grid of cubes of side D_m / 4 over the hemisphere's bounding box: (lo (B, 3), hi (B, 3)).

    Every edge is computed once from its grid index, base + side * i (the outer ones are the bounding
    box's own faces c - (D_m, D_m, 0) and c + D_m), so neighbouring boxes share their faces exactly
    and the boxes tile the bounding box with no floating-point gap.
    """
    m = INITIAL_BOXES_PER_RADIUS
    radius = region.radius_m
    side = radius / m
    base = region.center_m - np.array([radius, radius, 0.0])
    top = region.center_m + radius
    counts = np.array([2 * m, 2 * m, m])
    ix, iy, iz = np.meshgrid(np.arange(2 * m), np.arange(2 * m), np.arange(m), indexing="ij")
    idx = np.stack([ix.ravel(), iy.ravel(), iz.ravel()], axis=-1)
    lo = base + side * idx
    hi = np.where(idx + 1 == counts, top, base + side * (idx + 1))
    return lo, hi


def split_octants(lo_m: np.ndarray, hi_m: np.ndarray):
    """The 8 children of each box, child-major within each parent: (8P, 3) twice, parent index (8P,)."""
    mid = 0.5 * (lo_m + hi_m)
    bits = ((np.arange(8)[:, None] >> np.arange(3)) & 1).astype(bool)          # (8, 3)
    lo_c = np.where(bits[None], mid[:, None, :], lo_m[:, None, :]).reshape(-1, 3)
    hi_c = np.where(bits[None], hi_m[:, None, :], mid[:, None, :]).reshape(-1, 3)
    return lo_c, hi_c, np.repeat(np.arange(len(lo_m)), 8)
