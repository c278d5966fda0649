"""One design evaluated under both IRS channel models: the far-field model of eq. (7)-(8), which the
designs use, and the exact spherical-wave model (:mod:`irs_lib.model.spherical`).

The design (q, p, theta) is fixed; only the evaluator's channel changes (``evaluation.channel_model``).
The branch and bound is derived for the far-field model only, so both models are evaluated by the
same sampled search (:func:`~irs_lib.evaluation.evaluate.sampled_evaluation`, the same candidate
positions, seed ``evaluation.seed``): the comparison is like for like, and its worst cases are found,
not certified (each is an upper bound on the true worst case under its model). The nominal and the
Monte Carlo rates involve no search. Each of the four rates (nominal, per-slot worst, static worst,
Monte Carlo mean; bit/s/Hz) is compared, with a flag where the two models differ by more than
``threshold`` relative to the far-field value: there the far-field rate of that design is not a
reliable prediction of the exact one.
"""

from __future__ import annotations

import math

from irs_lib.config.schema import EvaluationParams
from irs_lib.evaluation.evaluate import Evaluation, sampled_evaluation
from irs_lib.model.gains import CHANNEL_MODELS, FAR_FIELD
from irs_lib.model.solution import Solution
from irs_lib.model.system import System

COMPARED_RATES = ("rate_nominal_bps_hz", "rate_per_slot_worst_bps_hz", "rate_static_worst_bps_hz", "rate_mc_mean_bps_hz")
DIFFERENCE_THRESHOLD = 0.05        # relative difference that flags a rate


def evaluate_channel_models(solution: Solution, system: System, settings: EvaluationParams,
                            models: tuple[str, ...] = CHANNEL_MODELS) -> dict[str, Evaluation]:
    """The sampled search's results for one design under each channel model (the same candidate
    positions and seed ``settings.seed`` for every model)."""
    solution.validate(system)
    return {m: sampled_evaluation(solution, system, settings.model_copy(update={"channel_model": m}), settings.seed)
            for m in models}


def compare_rates(evaluations: dict[str, Evaluation], threshold: float = DIFFERENCE_THRESHOLD,
                  reference: str = FAR_FIELD) -> list[dict]:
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
