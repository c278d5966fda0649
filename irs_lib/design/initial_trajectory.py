"""Feasible trajectories used as references and as Algorithm 2's starting point Q^(0)."""

from __future__ import annotations

import numpy as np

from irs_lib.core.errors import ConfigError
from irs_lib.model.system import System


def straight_line(system: System) -> np.ndarray:
    """q0 -> qN at constant speed |qN - q0| / (N dt): (N+1, 3) metres."""
    t = np.linspace(0.0, 1.0, system.n_slots + 1)[:, None]
    return system.q_start_m + t * (system.q_end_m - system.q_start_m)


def _walk(a: np.ndarray, b: np.ndarray, step: float) -> np.ndarray:
    """Points from a towards b at spacing <= step, excluding a, including b."""
    dist = float(np.linalg.norm(b - a))
    k = max(int(np.ceil(dist / step - 1e-12)), 1) if dist > 0 else 0
    if k == 0:
        return np.zeros((0, 3))
    t = np.arange(1, k + 1)[:, None] / k
    return a + t * (b - a)


def via_point(system: System, waypoint_m: np.ndarray) -> np.ndarray:
    """Fly straight at (at most) V_max to the waypoint (at the UAV height), hover, fly to qN arriving at slot N.

    Falls back to the straight line when the detour is longer than the flight allows. (N+1, 3).
    """
    n, step = system.n_slots, system.d_max_m
    w = np.array([waypoint_m[0], waypoint_m[1], system.uav_height_m], dtype=float)
    leg1 = _walk(system.q_start_m, w, step)
    leg2 = _walk(w, system.q_end_m, step)
    if len(leg1) + len(leg2) > n:
        return straight_line(system)
    hover = np.repeat(w[None, :], n - len(leg1) - len(leg2), axis=0)
    q = np.concatenate([system.q_start_m[None, :], leg1, hover, leg2])
    q[-1] = system.q_end_m
    return q


def initial_trajectory(system: System, kind: str) -> np.ndarray:
    """Q^(0) by name: 'straight_line' or 'via_gn' (hover above the GN)."""
    if kind == "straight_line":
        return straight_line(system)
    if kind == "via_gn":
        return via_point(system, system.gn_m)
    raise ConfigError(f"unknown initial trajectory {kind!r}")
