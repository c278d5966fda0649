"""Boxes of the admissible region: the initial partition, the octant split, the nearest and farthest
points of a box, the region test, and the projection of points onto the region.

Boxes are axis-aligned, [lo, hi] with lo_m, hi_m (B, 3) metres; they all lie in the hemisphere's
bounding box [c - (D_m, D_m, 0), c + (D_m, D_m, D_m)] (docs/certified_worst_case.md, section 7).
"""

from __future__ import annotations

import numpy as np

from irs_lib.model.jammer import ADMISSIBLE_TOL_M, JammerRegion

INITIAL_BOXES_PER_RADIUS = 4     # the first partition: cubes of side D_m / 4
EXACT_STEPS = 10                 # inward steps of a projected point (the last one 2^9 units in the last place)
NEAREST_BALLS = 4                # element balls tested per point or box (the nearest centres)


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


def admissible_floor_m(region: JammerRegion, points_m: np.ndarray) -> np.ndarray:
    """A lower bound on |x - p| over the admissible positions x, for each point p (K, 3) -> (K,) metres: the
    larger of p's distance to the hemisphere and max_k (rho_0 - |p - c_k|) over the exclusion balls' centres
    c_k (triangle inequality); 0 where p itself may be admissible."""
    floor = region.closest_distance_m(points_m)
    if region.excludes:
        rel = points_m[:, None, :] - region.centers_m[None, :, :]
        near = np.min(np.sqrt(np.einsum("pkc,pkc->pk", rel, rel)), axis=1)
        floor = np.maximum(floor, region.min_irs_distance_m - near)
    return np.maximum(floor, 0.0)


def _reach_m(region: JammerRegion) -> float:
    """max_k |c_k - r|: how far the exclusion balls' centres lie from the reference element, metres."""
    rel = region.centers_m - region.irs_m
    return float(np.sqrt(np.max(np.einsum("kc,kc->k", rel, rel))))


def meets_region(region: JammerRegion, lo_m: np.ndarray, hi_m: np.ndarray) -> np.ndarray:
    """False only for boxes that certainly miss the admissible region (boxes lie in z >= c_z): beyond the
    radius, or inside one exclusion ball (far(c_k, B) < rho_0). (B,)."""
    ok = box_nearest_m(region.center_m, lo_m, hi_m) <= region.radius_m
    if not region.excludes:
        return ok
    if not region.every_element:
        return ok & (box_farthest_m(region.irs_m, lo_m, hi_m) >= region.min_irs_distance_m)
    # only boxes within rho_0 + reach of r can lie inside a ball; each is tested against the balls of the
    # NEAREST_BALLS centres nearest to its centre (a box inside another ball is kept: it is only bounded)
    cand = np.nonzero(ok & (box_farthest_m(region.irs_m, lo_m, hi_m) < region.min_irs_distance_m + _reach_m(region)))[0]
    if len(cand):
        c = region.centers_m[_nearest_centres(region, 0.5 * (lo_m[cand] + hi_m[cand]))]        # (P', k, 3)
        far = np.maximum(np.abs(c - lo_m[cand, None, :]), np.abs(c - hi_m[cand, None, :]))
        inside = np.any(np.einsum("pkc,pkc->pk", far, far) < region.min_irs_distance_m**2, axis=1)
        ok[cand[inside]] = False
    return ok


def _nearest_centres(region: JammerRegion, y_m: np.ndarray) -> np.ndarray:
    """Indices (P, k) of the NEAREST_BALLS exclusion centres nearest to each point (P, 3), from the squared
    distances |y - r|^2 - 2 (y - r).(c_k - r) + |c_k - r|^2 (one matrix product; rounding far below the
    centres' spacing, so the nearest centre is always among them)."""
    rel = y_m - region.irs_m
    off = region.centers_m - region.irs_m
    d2 = np.einsum("pk,pk->p", rel, rel)[:, None] - 2.0 * rel @ off.T + np.einsum("kc,kc->k", off, off)[None, :]
    k = min(NEAREST_BALLS, d2.shape[1])
    return np.argpartition(d2, k - 1, axis=1)[:, :k] if k < d2.shape[1] else np.broadcast_to(np.arange(k), d2.shape)


def exclusion_distance_m(region: JammerRegion, y_m: np.ndarray) -> np.ndarray:
    """:meth:`JammerRegion.exclusion_distance_m` of the points (P, 3) near the element balls
    (``every_element``): the distance to the nearest centre, computed as the region computes it
    (sqrt of the summed squared differences) for the NEAREST_BALLS candidates only."""
    c = region.centers_m[_nearest_centres(region, y_m)]                                    # (P, k, 3)
    diff = y_m[:, None, :] - c
    return np.min(np.sqrt(np.einsum("pkc,pkc->pk", diff, diff)), axis=1)


def _near_balls(region: JammerRegion, y_m: np.ndarray) -> np.ndarray:
    """Indices of the points (P, 3) that may lie within rho_0 (plus a millimetre) of an exclusion centre: those
    within rho_0 + reach + 1e-3 m of r (triangle inequality); the others are outside every ball."""
    return np.nonzero(unit_and_distance(y_m, region.irs_m)[1] < region.min_irs_distance_m + _reach_m(region) + 1e-3)[0]


def admissible_points(region: JammerRegion, y_m: np.ndarray) -> np.ndarray:
    """:meth:`JammerRegion.admissible` of the points (P, 3), (P,) bool, with the test against the element
    balls (``every_element``) made only for the points near them (:func:`_near_balls`): the same answer,
    without the (P, L) distances of the far points."""
    if not (region.excludes and region.every_element):
        return region.admissible(y_m)
    ok = region.in_hemisphere(y_m)
    near = _near_balls(region, y_m)
    if len(near):
        ok[near] &= exclusion_distance_m(region, y_m[near]) >= region.min_irs_distance_m - ADMISSIBLE_TOL_M
    return ok


def _push_out_of_balls(region: JammerRegion, y_m: np.ndarray) -> np.ndarray:
    """Points (P, 3) moved out of the union of the exclusion balls (``every_element``): a point inside one is
    moved along the ray from its nearest centre to where the ray leaves the last ball it crosses,
    t* = max_k (-w_k.v + sqrt((w_k.v)^2 - |w_k|^2 + rho_0^2)), w_k = y - c_k, so that it ends on the boundary
    of the union; points outside every ball are kept."""
    y = y_m.copy()
    r_min = region.min_irs_distance_m
    near = _near_balls(region, y)
    if len(near) == 0:
        return y
    w = y[near, None, :] - region.centers_m[None, :, :]                                  # (P', K, 3)
    d2 = np.einsum("pkc,pkc->pk", w, w)
    k = np.argmin(d2, axis=1)
    rows = np.arange(len(near))
    inside = d2[rows, k] < r_min**2
    near, w, d2, k, rows = near[inside], w[inside], d2[inside], k[inside], rows[:np.count_nonzero(inside)]
    if len(near) == 0:
        return y
    v = w[rows, k] / np.maximum(np.sqrt(d2[rows, k]), 1e-300)[:, None]                   # away from the nearest
    wv = np.einsum("pkc,pc->pk", w, v)
    disc = wv * wv - d2 + r_min**2
    with np.errstate(invalid="ignore"):
        t_exit = np.where(disc >= 0.0, -wv + np.sqrt(disc), 0.0)
    y[near] = y[near] + np.max(t_exit, axis=1)[:, None] * v
    return y


def _outside_exactly(region: JammerRegion, y_m: np.ndarray):
    """Where the points (P, 3) violate the cap or the exclusion ball with no tolerance, in the arithmetic of
    :meth:`JammerRegion.admissible`: (beyond the cap (P,), inside the ball (P,))."""
    rel = y_m - region.center_m
    beyond = np.sqrt(np.einsum("pk,pk->p", rel, rel)) > region.radius_m
    if not region.excludes:
        return beyond, np.zeros(len(y_m), dtype=bool)
    if region.every_element:
        inside = np.zeros(len(y_m), dtype=bool)
        near = _near_balls(region, y_m)
        if len(near):
            inside[near] = exclusion_distance_m(region, y_m[near]) < region.min_irs_distance_m
        return beyond, inside
    return beyond, unit_and_distance(y_m, region.irs_m)[1] < region.min_irs_distance_m


def _nearest_centre_m(region: JammerRegion, y_m: np.ndarray) -> np.ndarray:
    """The nearest exclusion centre of each point (P, 3) -> (P, 3)."""
    if not region.every_element:
        return np.broadcast_to(region.irs_m, y_m.shape)
    idx = _nearest_centres(region, y_m)
    diff = y_m[:, None, :] - region.centers_m[idx]
    return region.centers_m[idx[np.arange(len(y_m)), np.argmin(np.einsum("pkc,pkc->pk", diff, diff), axis=1)]]


def project_admissible(region: JammerRegion, x_m: np.ndarray):
    """A nearby admissible point for each x (P, 3): the hemisphere projection, pushed out of the
    exclusion ball radially (out of the union of the element balls along the ray from the nearest centre,
    :func:`_push_out_of_balls`, for ``every_element``); a point that already satisfies the region's
    constraints exactly is kept as it is. Returns (points (P, 3), ok (P,)); ok is False where the result is
    not admissible.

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
    if region.excludes and region.every_element:
        y = _push_out_of_balls(region, y)
    elif region.excludes:
        u, d = unit_and_distance(y, region.irs_m)
        inside = d < region.min_irs_distance_m
        y = np.where(inside[:, None], region.irs_m + region.min_irs_distance_m * u, y)
    ok = admissible_points(region, y)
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
            centre = _nearest_centre_m(region, y[inside])
            u_r, d_r = unit_and_distance(y[inside], centre)
            y[inside] = centre + u_r * (d_r + shift[inside])[:, None]
    return y, admissible_points(region, y)


def onto_region(region: JammerRegion, x_m: np.ndarray):
    """Candidate positions (P, 3) made exactly admissible: those admissible within the region's tolerance
    are projected onto it (:func:`project_admissible`, the identity on points already inside), the others
    are returned unchanged. Returns (points (P, 3), admissible (P,))."""
    ok = admissible_points(region, x_m)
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
