"""The design schemes compared in the paper and beyond it.

- ``proposed``: Algorithm 2 with the IRS (IRS-G at (201, 100, 5) or IRS-M at (251, 50, 5), from params);
- ``no_irs``: Algorithm 2 without an IRS (trajectory and power only; the paper's "w/o IRS");
- ``non_robust``: designed as if the jammer's position were known (D_m = 0), evaluated at the true
  D_m: what robustness buys;
- ``straight_line``: power and phases only, on the straight line q0 -> qN;
- ``random_phases``: trajectory and power with fixed random IRS phases (seeded);
- ``quantised``: the continuous ``proposed`` design with its final phases rounded to the b-bit alphabet
  of ``design.phase_bits`` (required), nothing re-optimised: the baseline of the discrete design (``proposed``
  with ``design.phase_bits``, which solves P2 over the alphabet in every iteration).
Every scheme's reported rates come from the evaluator on the true system. A new scheme is one
:func:`register_scheme` call (docs/extending.md).

``design.warm_start: far_field`` (with ``scenario.channel_model: exact``) runs the scheme twice: first on
the far-field model (its own region), then Algorithm 2 on the exact model from that design
(:func:`irs_lib.design.ao.run_design`'s ``start``). Monotone acceptance keeps the exact design no worse
than the far-field one on the exact design-side objective (the seeded sampled search); nothing is chosen
on the certified evaluation, which only reports: the run's rates and, for comparison, the far-field
design's on the same true system (``warm_start`` in metrics.json; docs/p3_trajectory.md, "P3 on the
exact channel").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from irs_lib.config.resolve import resolve
from irs_lib.config.schema import SCHEMES, Params, accept_scheme
from irs_lib.core.errors import ConfigError
from irs_lib.design.ao import OBJECTIVE, Designer, DesignResult, IterationHook, run_design
from irs_lib.design.initial_trajectory import straight_line
from irs_lib.evaluation.evaluate import Evaluation, evaluate
from irs_lib.model.channel_model import with_channel_model
from irs_lib.model.solution import Solution
from irs_lib.model.system import System
from irs_lib.model.validity import far_field_validity


@dataclass(frozen=True)
class FarFieldDesign:
    """A far-field design to start from: its solution and the number of Algorithm-2 iterations it took."""

    solution: Solution
    ao_iterations: int


@dataclass(frozen=True)
class WarmStart:
    """The far-field design a warm-started run began from (:class:`FarFieldDesign`, designed on the far-field
    model) and its certified evaluation on the true (exact) system, reported beside the run's (never selected on)."""

    far_field: FarFieldDesign
    far_field_evaluation: Evaluation

    def metrics(self) -> dict:
        ev = self.far_field_evaluation
        return {"from": "far_field",
                "far_field_design_rate_per_slot_worst_bps_hz": ev.rate_per_slot_worst_bps_hz,
                "far_field_design_rate_per_slot_worst_lower_bound_bps_hz": ev.rate_per_slot_worst_lower_bound_bps_hz,
                "far_field_design_rate_static_worst_bps_hz": ev.rate_static_worst_bps_hz,
                "far_field_design_rate_static_worst_lower_bound_bps_hz": ev.rate_static_worst_lower_bound_bps_hz,
                "far_field_design_rate_nominal_bps_hz": ev.rate_nominal_bps_hz,
                "far_field_design_ao_iterations": self.far_field.ao_iterations}


@dataclass
class SchemeRun:
    """One scheme's run: its parameters, the true and the design system, the design and its evaluation;
    ``warm_start`` when the run began from a far-field design (``design.warm_start``)."""

    params: Params
    system: System
    design_system: System
    result: DesignResult
    evaluation: Evaluation
    warm_start: WarmStart | None = None

    def metrics(self) -> dict:
        """metrics.json: the evaluator's rates on the true system plus the run's outcome (no timings), the
        far-field validity indicators of the design's links (:func:`irs_lib.model.validity.far_field_validity`)
        and, for a warm-started run, its far-field design's reported rates (:class:`WarmStart`). With
        ``design.phase_bits``: ``phase_bits`` and ``discrete_gap_to_continuous_db``, the final discrete phases'
        largest gap (dB of SINR) to the continuous relaxation's SDR bound on the checked slots (null when none
        is checked; ``sdr_gap_db_max`` is then the continuous design's); continuous runs have neither key.
        For ``quantised`` the design objective is the rounded design's (``continuous_design_objective_bps_hz``
        the one before rounding)."""
        history = self.result.history
        gap = self.result.sdr_gap_db
        warm = {} if self.warm_start is None else {"warm_start": self.warm_start.metrics()}
        design_objective = float(history[-1]["best_objective_bps_hz"])
        discrete = {}
        if self.params.design.phase_bits is not None:
            discrete_gap = self.result.discrete_gap_db
            discrete = {"phase_bits": self.params.design.phase_bits,
                        "discrete_gap_to_continuous_db": discrete_gap if discrete_gap == discrete_gap else None}
        if self.params.design.scheme == "quantised" and self.system.n_elements > 0:
            discrete["continuous_design_objective_bps_hz"] = design_objective
            design_objective = float(getattr(self.result.evaluation, OBJECTIVE))
        return {
            "scheme": self.params.design.scheme,
            "p2_method": self.params.design.p2_method,
            "status": self.result.status,
            "events": list(self.result.events),
            "ao_iterations": len(history) - 1,
            "ao_accepted_iterations": int(sum(row["accepted"] for row in history[1:])),
            # the design-side value Algorithm 2 selected on (sampled search, its own seed, on the design's own
            # system) beside the certified one; their difference shows how optimistic the in-sample figure was
            "design_objective_bps_hz": design_objective,
            "design_minus_certified_bps_hz": design_objective - self.evaluation.rate_per_slot_worst_bps_hz,
            "design_jammer_radius_m": self.design_system.jammer_radius_m,
            "sdr_gap_db_max": gap if gap == gap else None,
            **discrete,
            **self.evaluation.metrics(),
            "far_field_validity": far_field_validity(self.system, self.result.solution.uav_m),
            **warm,
        }


DesignerBuilder = Callable[[Params, System, object], tuple[Designer, System]]
"""A scheme: (params, true system, faults) -> (the Designer to run Algorithm 2 with, the system it designs for)."""


def _proposed(params: Params, system: System, faults) -> tuple[Designer, System]:
    return Designer(params, system, faults=faults), system


def _non_robust(params: Params, system: System, faults) -> tuple[Designer, System]:
    design_system = system.with_jammer(jammer_radius_m=0.0)
    return Designer(params, design_system, faults=faults), design_system


def _straight_line(params: Params, system: System, faults) -> tuple[Designer, System]:
    return Designer(params, system, faults=faults, fixed_trajectory=straight_line(system)), system


def _quantised(params: Params, system: System, faults) -> tuple[Designer, System]:
    continuous = params.model_copy(update={"design": params.design.model_copy(update={"phase_bits": None})})
    return Designer(continuous, system, faults=faults, round_final_bits=params.design.phase_bits), system


def _random_phases(params: Params, system: System, faults) -> tuple[Designer, System]:
    rng = np.random.default_rng([params.design.seed, 3])
    theta = rng.uniform(0.0, 2.0 * np.pi, size=(system.n_slots, system.n_elements))
    return Designer(params, system, faults=faults, fixed_theta=theta), system


SCHEME_BUILDERS: dict[str, DesignerBuilder] = {
    "proposed": _proposed,
    "no_irs": _proposed,            # the same Algorithm 2; the schema makes scenario.irs null
    "non_robust": _non_robust,
    "straight_line": _straight_line,
    "random_phases": _random_phases,
    "quantised": _quantised,
}
if tuple(SCHEME_BUILDERS) != SCHEMES:   # the schema's list and this registry are one list
    raise ImportError(f"scheme registry {tuple(SCHEME_BUILDERS)} differs from irs_lib.config.schema.SCHEMES {SCHEMES}")


def register_scheme(name: str, builder: DesignerBuilder) -> None:
    """Add a scheme: ``design.scheme = name`` then runs Algorithm 2 with the Designer that ``builder``
    returns, and its rates come from the evaluator on the true system like every scheme's.
    See docs/extending.md for a worked example."""
    if name in SCHEME_BUILDERS:
        raise ConfigError(f"scheme {name!r} is already registered")
    SCHEME_BUILDERS[name] = builder
    accept_scheme(name)


def designer_for(params: Params, system: System, faults=None) -> tuple[Designer, System]:
    """The Designer of the scheme named by ``params.design.scheme`` and the system it designs for."""
    return SCHEME_BUILDERS[params.design.scheme](params, system, faults)


def run_scheme(params: Params, *, progress: bool = False, faults=None,
               on_iteration: IterationHook | None = None, far_field: FarFieldDesign | None = None) -> SchemeRun:
    """Design with the scheme of ``params`` and evaluate the result on the true system; ``on_iteration`` is
    passed to :func:`irs_lib.design.ao.run_design` (called as each Algorithm-2 iteration finishes).

    far_field: with ``design.warm_start: far_field``, the far-field design of the same parameters when it is
    already at hand (a sweep finds it in the far-field sweep's point, :func:`irs_lib.pipeline.sweeps.far_field_twin`):
    it is the one Algorithm 2 would compute first (deterministic, seeded by the parameters), so it is not
    designed again. Ignored without a warm start."""
    system = resolve(params)
    designer, design_system = designer_for(params, system, faults)
    if params.design.warm_start == "far_field":
        return _warm_started(params, system, designer, design_system, progress, faults, on_iteration, far_field)
    result = run_design(params, design_system, designer=designer, progress=progress, on_iteration=on_iteration)
    evaluation = evaluate(result.solution, system, params.evaluation)   # certified, on the true system: reported
    return SchemeRun(params=params, system=system, design_system=design_system, result=result, evaluation=evaluation)


def _warm_started(params: Params, system: System, designer: Designer, design_system: System, progress: bool, faults,
                  on_iteration: IterationHook | None, far_field: FarFieldDesign | None) -> SchemeRun:
    """``design.warm_start: far_field``: the scheme on the far-field model (its own region), unless ``far_field``
    gives that design, then Algorithm 2 on the system's model from it (the module docstring); both designs
    certified on the true system, the far-field one only for comparison."""
    if far_field is None:
        ff_designer, ff_design_system = designer_for(params, with_channel_model(system, "far_field"), faults)
        ff_result = run_design(params, ff_design_system, designer=ff_designer, progress=progress)
        far_field = FarFieldDesign(ff_result.solution, len(ff_result.history) - 1)
    result = run_design(params, design_system, designer=designer, progress=progress, on_iteration=on_iteration,
                        start=far_field.solution)
    evaluation = evaluate(result.solution, system, params.evaluation)   # reported, on the true system
    # a run that kept the warm start as it was ends on the far-field design itself: the same certificate
    same = result.solution.same_as(far_field.solution)
    ff_evaluation = evaluation if same else evaluate(far_field.solution, system, params.evaluation)
    return SchemeRun(params=params, system=system, design_system=design_system, result=result,
                     evaluation=evaluation, warm_start=WarmStart(far_field, ff_evaluation))
