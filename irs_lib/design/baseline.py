"""The reference solution: straight line at constant speed, p = p_avg, phases aligned to the GN path."""

from __future__ import annotations

import numpy as np

from irs_lib.design.initial_trajectory import straight_line
from irs_lib.model.gains import aligned_phases, link_vectors
from irs_lib.model.solution import Solution
from irs_lib.model.system import System


def baseline_solution(system: System) -> Solution:
    """Straight line q0 -> qN, constant power p_avg, theta co-phasing the reflected GN paths (closed form)."""
    q = straight_line(system)
    p = np.full(system.n_slots, system.p_avg_w)
    w = link_vectors(system, q[1:], system.gn_m)            # (N, L+1)
    theta = aligned_phases(w) if system.n_elements else np.zeros((system.n_slots, 0))
    return Solution(q_m=q, p_w=p, theta=np.ascontiguousarray(theta, dtype=np.float64))
