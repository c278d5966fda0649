"""Constraint checker of a solution: endpoints, speed, height, power (eq. 3-5) and finite phases."""

from __future__ import annotations

import numpy as np

from irs_lib.core.geometry import step_lengths_m
from irs_lib.model.solution import Solution
from irs_lib.model.system import System

POSITION_TOL_M = 1e-6
POWER_RTOL = 1e-9


def constraint_violations(solution: Solution, system: System) -> list[str]:
    """Every violated constraint as a message naming it (empty when the solution is feasible)."""
    out: list[str] = []
    q, p, theta = solution.q_m, solution.p_w, solution.theta
    n, L = system.n_slots, system.n_elements
    if q.shape != (n + 1, 3) or p.shape != (n,) or theta.shape != (n, L):
        return [f"shapes: q {q.shape} (want {(n + 1, 3)}), p {p.shape} (want {(n,)}), "
                f"theta {theta.shape} (want {(n, L)})"]
    if not np.all(np.isfinite(q)):
        out.append("trajectory: non-finite positions")
        return out
    for name, got, want in (("start q[0]", q[0], system.q_start_m), ("end q[N]", q[-1], system.q_end_m)):
        err = float(np.linalg.norm(got - want))
        if err > POSITION_TOL_M:
            out.append(f"endpoint: {name} = {got.tolist()} differs from {want.tolist()} by {err:.3g} m (eq. 3)")
    steps = step_lengths_m(q)
    bad = np.flatnonzero(steps > system.d_max_m + POSITION_TOL_M)
    if bad.size:
        out.append(
            f"speed: |q[n] - q[n-1]| > V_max * dt = {system.d_max_m:g} m in {bad.size} slot(s), first n = {bad[0] + 1} "
            f"({steps[bad[0]]:.4f} m) (eq. 4)"
        )
    dz = np.abs(q[:, 2] - system.uav_height_m)
    if np.any(dz > POSITION_TOL_M):
        k = int(np.argmax(dz))
        out.append(f"height: q[{k}] has z = {q[k, 2]:.6g} m, not H_u = {system.uav_height_m:g} m")
    if not np.all(np.isfinite(p)):
        out.append("power: non-finite values")
    else:
        if np.any(p < -POWER_RTOL * system.p_max_w):
            out.append(f"power: p[n] < 0 in {int(np.sum(p < 0))} slot(s), min {p.min():.4g} W (eq. 5)")
        if np.any(p > system.p_max_w * (1 + POWER_RTOL)):
            out.append(f"power: p[n] > p_max = {system.p_max_w:.6g} W in "
                       f"{int(np.sum(p > system.p_max_w * (1 + POWER_RTOL)))} slot(s), max {p.max():.6g} W (eq. 5)")
        if p.mean() > system.p_avg_w * (1 + POWER_RTOL):
            out.append(f"power: mean p = {p.mean():.6g} W exceeds p_avg = {system.p_avg_w:.6g} W (eq. 5)")
    if not np.all(np.isfinite(theta)):
        out.append(f"phases: {int(np.sum(~np.isfinite(theta)))} non-finite value(s)")
    return out
