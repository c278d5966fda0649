"""The SCA loop of P3: repeated P3.4 steps from an expansion point, monotone in the frozen-phase rate."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from irs_lib.core.errors import ConfigError
from irs_lib.model.system import System
from irs_lib.solvers.trajectory.bounds import expand, surrogate_bps_hz
from irs_lib.solvers.trajectory.frozen import (
    FrozenModel,
    _check_trajectory,
    frozen_rate_bps_hz,
)
from irs_lib.solvers.trajectory.p34 import p3_problem

# ----------------------------------------------------------------------------------------------
# The SCA loop


@dataclass(frozen=True)
class P3Result:
    """Outcome of :func:`solve_p3`.

    q: (N+1, 3) trajectory, metres. surrogate_bps_hz: the (P3.4) objective (:func:`surrogate_bps_hz`)
    at each step's solution, one entry per SCA step, non-decreasing. frozen_rate_bps_hz: R_frozen at q.
    status: the last solver status. solve_time_s: wall time of all steps (building the problem
    included when this call built it). iterations: SCA steps taken. solver_objective_bps_hz: the
    solver's own objective value at each step (agrees with surrogate_bps_hz to solver tolerance).
    expansion_rates_bps_hz: R_frozen at each step's expansion point, so that
    expansion_rates[k] <= surrogate[k] (to solver tolerance) <= expansion_rates[k+1] (exactly).
    """

    q: np.ndarray
    surrogate_bps_hz: list
    frozen_rate_bps_hz: float
    status: str
    solve_time_s: float
    iterations: int
    solver_objective_bps_hz: list
    expansion_rates_bps_hz: list


def solve_p3(system: System, q0, p_w, model: FrozenModel, *, trust_region_m: float | None = None,
             max_sca_iterations: int = 3, sprocedure: str = "lmi", tol_bps_hz: float = 1e-6) -> P3Result:
    """Sub-problem (P3) by SCA: solve (P3.4) at q0, re-expand at its solution, repeat.

    Parameters
    ----------
    q0: (N+1, 3) feasible starting trajectory (metres), the first expansion point.
    p_w: (N,) powers (W), fixed. model: the :class:`FrozenModel` (phases frozen, e.g. at q0).
    trust_region_m: optional ||q[n] - q_exp[n]|| <= trust_region_m per step (None: the paper's form).
    max_sca_iterations: at most this many SCA steps; stops earlier when the surrogate gains
        less than tol_bps_hz over the previous step's R_frozen.
    sprocedure: 'lmi' (eq. 16) or 'soc' (its Schur complement, same feasible set).

    Each step's surrogate at its solution is >= R_frozen at its expansion point (up to the solver's
    tolerance) and <= R_frozen at the solution. Raises SolverError("P3", status) on any status other
    than optimal.
    """
    if max_sca_iterations < 1:
        raise ConfigError(f"max_sca_iterations must be >= 1, got {max_sca_iterations}")
    if trust_region_m is not None and not (np.isfinite(trust_region_m) and trust_region_m > 0):
        raise ConfigError(f"trust_region_m must be None or > 0, got {trust_region_m}")
    q = _check_trajectory(system, q0, model.n_slots)
    start = time.perf_counter()
    several = (model.jammer_robust,) if model.jammer_robust else ()      # one jammer: the same cache key as before
    problem = p3_problem(model.n_slots, model.robust, model.has_irs, trust_region_m is not None, sprocedure, *several)
    surrogates, objectives, expansion_rates = [], [], []
    rate = frozen_rate_bps_hz(system, model, q, p_w)
    status = "not_run"
    for _ in range(max_sca_iterations):
        exp = expand(system, model, q, p_w)
        q, objective = problem.solve(system, exp, trust_region_m)
        status = str(problem.problem.status)
        expansion_rates.append(rate)
        surrogates.append(surrogate_bps_hz(exp, q))
        objectives.append(objective)
        rate = frozen_rate_bps_hz(system, model, q, p_w)
        if surrogates[-1] - expansion_rates[-1] <= tol_bps_hz:
            break
    return P3Result(q=q, surrogate_bps_hz=surrogates, frozen_rate_bps_hz=rate, status=status,
                    solve_time_s=time.perf_counter() - start, iterations=len(surrogates),
                    solver_objective_bps_hz=objectives, expansion_rates_bps_hz=expansion_rates)
