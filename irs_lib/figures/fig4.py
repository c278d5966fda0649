"""Fig. 4: the evaluated rate of every scheme versus the number of IRS elements L, one panel per D_m
(w/o IRS, which does not depend on L, as a horizontal line)."""

from __future__ import annotations

import pandas as pd

from irs_lib.analysis.vocabulary import L_AXIS, METRIC
from irs_lib.figures.style import rate_panels


def rate_vs_L(summary: pd.DataFrame, metric: str = METRIC, exact: pd.DataFrame | None = None):
    """Fig. 4 from the sweep summary: ``metric`` (a rate column, bit/s/Hz; by default the per-slot
    worst case) versus L. ``exact``: the same sweep on the exact spherical-wave
    channel (``results/exact_fig4.csv``), dashed beside the far-field curves. Returns the matplotlib Figure."""
    return rate_panels(summary, L_AXIS, metric, "number of IRS elements L", exact=exact)
