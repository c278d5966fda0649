"""Positions and distances (section II). All positions are (..., 3) arrays in metres."""

from __future__ import annotations

import numpy as np


def distance_m(a, b) -> np.ndarray:
    """Euclidean distance along the last axis, broadcasting a (..., 3) against b (..., 3)."""
    diff = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    return np.sqrt(np.einsum("...k,...k->...", diff, diff))


def step_lengths_m(q_m: np.ndarray) -> np.ndarray:
    """|q[n] - q[n-1]| for n = 1..N (eq. 4); q_m has shape (N+1, 3); returns (N,)."""
    q = np.asarray(q_m, dtype=float)
    return distance_m(q[1:], q[:-1])


def hemisphere_closest_distance_m(points_m, center_m, radius_m: float) -> np.ndarray:
    """Distance from each point to the closest point of the hemisphere {c + D: |D| <= R, D_z >= 0}.

    points_m: (..., 3). Returns (...,), zero for points inside. Exact (projection onto a convex set):
    above the base plane the closest point is on the ball; below it, on the base disc.
    """
    p = np.asarray(points_m, dtype=float)
    c = np.asarray(center_m, dtype=float)
    rel = p - c
    above = rel[..., 2] >= 0.0
    r_ball = np.sqrt(np.einsum("...k,...k->...", rel, rel))
    d_above = np.maximum(r_ball - radius_m, 0.0)
    rho_h = np.hypot(rel[..., 0], rel[..., 1])
    d_below = np.hypot(np.maximum(rho_h - radius_m, 0.0), rel[..., 2])
    return np.where(above, d_above, d_below)


def hemisphere_farthest_distance_m(points_m, center_m, radius_m: float) -> np.ndarray:
    """Distance from each point to the farthest point of the hemisphere (same set as above).

    Above the base plane the farthest point lies on the rim (the base circle, on the side away from
    the point); on or below it, it is the antipode c - R (p - c)/|p - c| on the spherical cap.
    """
    p = np.asarray(points_m, dtype=float)
    c = np.asarray(center_m, dtype=float)
    rel = p - c
    rho_h = np.hypot(rel[..., 0], rel[..., 1])
    r_ball = np.sqrt(np.einsum("...k,...k->...", rel, rel))
    rim = np.hypot(rho_h + radius_m, rel[..., 2])
    return np.where(rel[..., 2] > 0.0, rim, r_ball + radius_m)
