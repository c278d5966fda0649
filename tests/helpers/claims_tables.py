"""Synthetic sweep summaries for the claims tests (analysis and figures): tables whose verdicts are
known by construction."""

from __future__ import annotations

import pandas as pd

from irs_lib.analysis.vocabulary import METRIC, G, M, W
from irs_lib.io.results import lower_bound_column

FIG4_L = [4, 16, 36, 64, 100]
# IRS-G rising, IRS-M saturating at D_m = 0 and falling at D_m = 20, w/o IRS flat: every Fig. 4 claim holds
FIG4_SERIES = {(G, 0.0): [1, 1.5, 2, 2.5, 3], (M, 0.0): [1, 2.5, 2.9, 3.0, 3.02], (W, 0.0): [0.9],
               (G, 20.0): [1, 1.4, 1.8, 2.1, 2.4], (M, 20.0): [0.8, 0.7, 0.6, 0.5, 0.4], (W, 20.0): [0.9]}


def fig4_summary(**columns) -> pd.DataFrame:
    """A Fig. 4 summary (label, D_m, L, the per-slot worst rate) from FIG4_SERIES, plus constant columns."""
    rows = []
    for (label, radius), values in FIG4_SERIES.items():
        for n, v in zip(FIG4_L if len(values) > 1 else [0], values):
            rows.append({"label": label, "jammer_radius_m": radius, "n_elements": n, METRIC: v, "status": "ok",
                         **columns})
    return pd.DataFrame(rows)


FIG3_PMS = (-40.0, 0.0, 20.0, 40.0)


def fig3_base() -> dict:
    """(label, D_m) -> per-slot worst rates at FIG3_PMS (a fresh copy to edit): IRS-G ahead at the low
    end and IRS-M at the high end at D_m = 0, IRS-M below w/o IRS at D_m = 20."""
    return {(G, 0.0): [5.0, 4.0, 3.0, 2.0], (M, 0.0): [4.5, 3.8, 3.2, 2.6], (W, 0.0): [4.0, 3.0, 2.0, 1.0],
            (G, 20.0): [4.8, 3.5, 2.5, 1.5], (M, 20.0): [3.5, 2.5, 1.2, 0.4], (W, 20.0): [3.8, 2.8, 1.8, 0.8]}


def fig3_summary(values: dict, pms=FIG3_PMS, bound_gap=None) -> pd.DataFrame:
    """A Fig. 3 summary. values: (label, D_m) -> rates at pms; bound_gap: lower bound = rate - gap
    (None: no bound column)."""
    rows = []
    for (lbl, r), vals in values.items():
        for pm, v in zip(pms, vals):
            row = {"point": f"{lbl}_{r}_{pm}", "label": lbl, "jammer_radius_m": r, "jammer_power_dbm": pm,
                   "n_elements": 0 if lbl == W else 100, METRIC: v, "status": "ok"}
            if bound_gap is not None:
                row[lower_bound_column(METRIC)] = v - bound_gap
            rows.append(row)
    return pd.DataFrame(rows)


def summary_row(label, dep, radius, pm, rate, lb=None) -> dict:
    """One sweep-summary row of scheme ``label`` (deployment ``dep``, "" without IRS; L = 100 with an
    IRS) at D_m = radius and p_m = pm: the per-slot worst rate and its lower bound (default rate - 0.001)."""
    scheme = label.split("@")[0]
    return {"point": f"{label}_D{radius:g}_pm{pm:g}", "label": label, "scheme": scheme, "deployment": dep,
            "jammer_radius_m": radius, "jammer_power_dbm": pm, "irs_lx": 10 if dep else 0, "irs_lz": 10 if dep else 0,
            "n_elements": 100 if dep else 0, "status": "converged", METRIC: rate,
            lower_bound_column(METRIC): rate - 0.001 if lb is None else lb}
