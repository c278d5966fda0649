"""Model ablations of saved designs, read from their point directories.

:func:`channel_model_table` re-evaluates one design (a point directory: solution.npz and
config.json) under the far-field and the spherical IRS channel and tabulates the four rates
(:func:`irs_lib.evaluation.channel_models.compare_rates`). The design is not recomputed.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from irs_lib.evaluation.channel_models import (
    DIFFERENCE_THRESHOLD,
    compare_rates,
    evaluate_channel_models,
)
from irs_lib.pipeline.results import read_point


def channel_model_table(point_dir: str | Path, threshold: float = DIFFERENCE_THRESHOLD) -> pd.DataFrame:
    """The four rates of a saved design under each channel model, one row per rate.

    Columns: point, rate, far_field, spherical (bit/s/Hz), spherical_relative_difference
    ((spherical - far_field) / |far_field|) and spherical_differs (more than ``threshold``, 5 %).
    """
    solution, params, system = read_point(point_dir)
    rows = compare_rates(evaluate_channel_models(solution, system, params.evaluation), threshold)
    return pd.DataFrame([{"point": Path(point_dir).name, **r} for r in rows])


def channel_model_tables(point_dirs, threshold: float = DIFFERENCE_THRESHOLD) -> pd.DataFrame:
    """:func:`channel_model_table` of several point directories, stacked."""
    return pd.concat([channel_model_table(d, threshold) for d in point_dirs], ignore_index=True)
