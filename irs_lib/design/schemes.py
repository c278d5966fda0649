"""The design schemes compared in the paper and beyond it.

- ``proposed``: Algorithm 2 with the IRS (IRS-G at (201, 100, 5) or IRS-M at (251, 50, 5), from params);
- ``no_irs``: Algorithm 2 without an IRS (trajectory and power only; the paper's "w/o IRS");
- ``non_robust``: designed as if the jammer's position were known (D_m = 0), evaluated at the true
  D_m: what robustness buys;
- ``straight_line``: power and phases only, on the straight line q0 -> qN;
- ``random_phases``: trajectory and power with fixed random IRS phases (seeded).
Every scheme's reported rates come from the evaluator on the true system.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irs_lib.config.resolve import resolve
from irs_lib.config.schema import Params
from irs_lib.design.ao import Designer, DesignResult, run_design
from irs_lib.design.initial_trajectory import straight_line
from irs_lib.evaluation.evaluate import Evaluation, evaluate
from irs_lib.model.system import System


@dataclass
class SchemeRun:
    params: Params
    system: System
    design_system: System
    result: DesignResult
    evaluation: Evaluation

    def metrics(self) -> dict:
        """metrics.json: the evaluator's rates on the true system plus the run's outcome (no timings)."""
        h = self.result.history
        gap = self.result.sdr_gap_db
        return {
            "scheme": self.params.design.scheme,
            "p2_method": self.params.design.p2_method,
            "status": self.result.status,
            "events": list(self.result.events),
            "ao_iterations": len(h) - 1,
            "ao_accepted_iterations": int(sum(r["accepted"] for r in h[1:])),
            "design_objective_bps_hz": float(self.result.history[-1]["best_objective_bps_hz"]),
            "design_jammer_radius_m": self.design_system.jammer_radius_m,
            "sdr_gap_db_max": gap if gap == gap else None,
            **self.evaluation.metrics(),
        }


def designer_for(params: Params, system: System, faults=None) -> tuple[Designer, System]:
    """The Designer of a scheme and the system it designs for."""
    scheme = params.design.scheme
    design_system = system.with_jammer(jammer_radius_m=0.0) if scheme == "non_robust" else system
    kwargs = {}
    if scheme == "straight_line":
        kwargs["fixed_trajectory"] = straight_line(system)
    if scheme == "random_phases":
        rng = np.random.default_rng([params.design.seed, 3])
        kwargs["fixed_theta"] = rng.uniform(0.0, 2.0 * np.pi, size=(system.n_slots, system.n_elements))
    return Designer(params, design_system, faults=faults, **kwargs), design_system


def run_scheme(params: Params, *, progress: bool = False, faults=None) -> SchemeRun:
    """Design with the scheme of ``params`` and evaluate the result on the true system."""
    system = resolve(params)
    designer, design_system = designer_for(params, system, faults)
    result = run_design(params, design_system, designer=designer, progress=progress)
    ev = result.evaluation if design_system is system else evaluate(result.solution, system, params.evaluation)
    return SchemeRun(params=params, system=system, design_system=design_system, result=result, evaluation=ev)
