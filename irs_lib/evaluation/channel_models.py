"""One design evaluated under both IRS channel models: the far-field model of eq. (7)-(8), which the
designs use, and the exact spherical-wave model (:mod:`irs_lib.model.exact`).

The design (q, p, theta) and its cascade convention are fixed; only the evaluator's channel changes (the
system's ``channel_model``). Both models are evaluated by the certified evaluator
(:func:`~irs_lib.evaluation.evaluate.evaluate`: branch and bound under each model's own bound, the same
tolerance; the same Monte Carlo positions, seed ``evaluation.seed``): every worst case on either side is
a bracket of at most ``evaluation.certify_tolerance_bps_hz``. Both are evaluated on one admissible region,
:func:`comparison_system`'s: the far-field model's region keeps the jammer ``r_min`` from the
reference element only, and the far elements of the array (up to 2.53 m away for 10 x 10) would be
admissible jammer positions, where the exact gain has no bound; the comparison's exclusion ball
about the reference element has radius ``r_min`` plus the largest element offset, so every
admissible position is at least ``r_min`` from every element (docs/ablations.md). Each of the four
rates (nominal, per-slot worst, static worst, Monte Carlo mean; bit/s/Hz) is compared, with a flag
where the two models differ by more than ``threshold`` relative to the far-field value: there the
far-field rate of that design is not a reliable prediction of the exact one.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from irs_lib.config.schema import EvaluationParams
from irs_lib.core.geometry import distance_m
from irs_lib.evaluation.evaluate import Evaluation, evaluate
from irs_lib.model.channel_model import CHANNEL_MODEL_NAMES, FarField
from irs_lib.model.exact import element_positions
from irs_lib.model.solution import Solution
from irs_lib.model.system import System

COMPARED_RATES = ("rate_nominal_bps_hz", "rate_per_slot_worst_bps_hz", "rate_static_worst_bps_hz",
                  "rate_mc_mean_bps_hz")
DIFFERENCE_THRESHOLD = 0.05        # relative difference that flags a rate


def comparison_system(system: System) -> System:
    """The system both channel models are evaluated on: the exclusion radius about the reference element
    enlarged from r_min to r_min + max_l |p_l - q_r| (metres), so that no admissible jammer position
    lies within r_min of any element (the triangle inequality through q_r). Unchanged without an IRS."""
    if system.irs_m is None:
        return system
    offset = float(np.max(distance_m(element_positions(system), np.asarray(system.irs_m, dtype=float))))
    return replace(system, jammer_irs_min_distance_m=system.jammer_irs_min_distance_m + offset)


def evaluate_channel_models(solution: Solution, system: System, settings: EvaluationParams,
                            models: tuple[str, ...] = CHANNEL_MODEL_NAMES) -> dict[str, Evaluation]:
    """The certified evaluation of one design under each channel model (its own cascade convention), on
    :func:`comparison_system`'s admissible region (the same Monte Carlo positions, seed ``settings.seed``,
    for every model)."""
    solution.validate(system)
    compared = comparison_system(system)
    return {m: evaluate(solution, replace(compared, channel_model=m), settings) for m in models}


def compare_rates(evaluations: dict[str, Evaluation], threshold: float = DIFFERENCE_THRESHOLD,
                  reference: str = FarField.name) -> list[dict]:
    """One row per compared rate: ``rate``, the value under each model (bit/s/Hz), and for every other
    model ``<model>_relative_difference`` = (value - reference) / |reference| and
    ``<model>_differs`` (|relative difference| > threshold)."""
    rows = []
    for name in COMPARED_RATES:
        row = {"rate": name, **{m: float(getattr(ev, name)) for m, ev in evaluations.items()}}
        ref = row[reference]
        for m in evaluations:
            if m == reference:
                continue
            rel = (row[m] - ref) / abs(ref) if ref != 0.0 else (0.0 if row[m] == ref else math.inf)
            row[f"{m}_relative_difference"] = rel
            row[f"{m}_differs"] = bool(abs(rel) > threshold)
        rows.append(row)
    return rows
