"""Synthetic sweep summaries for the claims tests: tables whose verdicts are known by construction."""

from __future__ import annotations

import pandas as pd

from irs_lib.pipeline.claims import METRIC, G, M, W

FIG4_L = [4, 16, 36, 64, 100]
# IRS-G rising, IRS-M saturating at D_m = 0 and falling at D_m = 20, w/o IRS flat: every Fig. 4 claim holds
FIG4_SERIES = {(G, 0.0): [1, 1.5, 2, 2.5, 3], (M, 0.0): [1, 2.5, 2.9, 3.0, 3.02], (W, 0.0): [0.9],
               (G, 20.0): [1, 1.4, 1.8, 2.1, 2.4], (M, 20.0): [0.8, 0.7, 0.6, 0.5, 0.4], (W, 20.0): [0.9]}


def fig4_summary(**columns) -> pd.DataFrame:
    """A Fig. 4 summary (label, D_m, L, the per-slot worst rate) from FIG4_SERIES, plus constant columns."""
    rows = []
    for (label, radius), values in FIG4_SERIES.items():
        for n, v in zip(FIG4_L if len(values) > 1 else [0], values):
            rows.append({"label": label, "jammer_radius_m": radius, "n_elements": n, METRIC: v, "status": "ok", **columns})
    return pd.DataFrame(rows)
