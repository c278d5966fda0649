"""Fig. 3: the evaluated rate of every scheme versus the jammer power p_m, one panel per D_m."""

from __future__ import annotations

import pandas as pd

from irs_lib.analysis.vocabulary import METRIC, PM_AXIS
from irs_lib.figures.style import rate_panels


def rate_vs_pm(summary: pd.DataFrame, metric: str = METRIC, exact: pd.DataFrame | None = None):
    """Fig. 3 from the sweep summary: ``metric`` (a rate column, bit/s/Hz; by default the per-slot
    worst case) versus p_m (dBm). ``exact``: the same sweep on the exact spherical-wave
    channel (``results/exact_fig3.csv``), dashed beside the far-field curves. Returns the matplotlib Figure."""
    return rate_panels(summary, PM_AXIS, metric, "jammer power p_m (dBm)", exact=exact)
