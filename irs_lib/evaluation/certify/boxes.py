"""Boxes of the admissible region: the initial partition, the octant split, the nearest and farthest
points of a box, the region test, and the projection of points onto the region.

Boxes are axis-aligned, [lo, hi] with lo_m, hi_m (B, 3) metres; they all lie in the hemisphere's
bounding box [c - (D_m, D_m, 0), c + (D_m, D_m, D_m)] (docs/certified_worst_case.md, section 7).
"""

from __future__ import annotations

import numpy as np

from irs_lib.model.jammer import JammerRegion

INITIAL_BOXES_PER_RADIUS = 4     # the first partition: cubes of side D_m / 4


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


def project_admissible(region: JammerRegion, x_m: np.ndarray):
    """A nearby admissible point for each x (P, 3): the hemisphere projection, pushed out of the
    exclusion ball radially. Returns (points (P, 3), ok (P,)); ok is False where the result is not admissible."""
    y = region.project_to_hemisphere(x_m)
    if region.excludes:
        u, d = unit_and_distance(y, region.irs_m)
        inside = d < region.min_irs_distance_m
        y = np.where(inside[:, None], region.irs_m + region.min_irs_distance_m * u, y)
    return y, region.admissible(y)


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
