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


# b-bit phases: per (label, D_m) the per-slot worst rate at b = 1, 2, 3 and continuous (None); the design for
# the alphabet above the rounded continuous design (by 0.005 at least), 3 bits within 0.05 of continuous:
# Ba and Bb hold, certified with the default bound gap
PHASE_BITS = (1, 2, 3, None)
PHASE_BITS_SERIES = {("proposed@irs_g", 0.0): [3.0, 3.3, 3.38, 3.4], ("quantised@irs_g", 0.0): [2.9, 3.25, 3.37],
                     ("proposed@irs_m", 0.0): [2.5, 2.7, 2.76, 2.8], ("quantised@irs_m", 0.0): [2.45, 2.65, 2.75],
                     ("proposed@irs_g", 20.0): [2.0, 2.2, 2.27, 2.3], ("quantised@irs_g", 20.0): [1.9, 2.15, 2.26],
                     ("proposed@irs_m", 20.0): [1.0, 1.1, 1.15, 1.17], ("quantised@irs_m", 20.0): [0.9, 1.05, 1.145],
                     ("no_irs", 0.0): [2.0], ("no_irs", 20.0): [1.2]}


def phase_bits_summary(series=None, bound_gap: float = 0.001) -> pd.DataFrame:
    """A b-bit phases' summary from PHASE_BITS_SERIES (or ``series``, the same shape): point names like the
    sweep's, column phase_bits (empty for continuous phases and without IRS), the rate and its lower bound
    (rate - bound_gap)."""
    rows = []
    for (label, radius), values in (PHASE_BITS_SERIES if series is None else series).items():
        scheme, _, dep = label.partition("@")
        for bits, v in zip(PHASE_BITS if dep else (None,), values):
            suffix = "" if not dep else ("_bc" if bits is None else f"_b{bits}")
            rows.append({"point": f"{scheme}-{dep}_D{radius:g}{suffix}" if dep else f"{scheme}_D{radius:g}",
                         "label": label, "scheme": scheme, "deployment": dep, "jammer_radius_m": radius,
                         "jammer_power_dbm": 15.0, "n_elements": 100 if dep else 0, "status": "ok",
                         "phase_bits": float("nan") if bits is None else float(bits), METRIC: v,
                         lower_bound_column(METRIC): v - bound_gap})
    return pd.DataFrame(rows)


# K jammers: per (label, D_m) the per-slot worst rate at K = 1, 2, 3; every rate falls with each added jammer
# (by 0.1 at least) and IRS-G stays above w/o IRS (by 0.02 at K = 3); IRS-M below w/o IRS as in the paper's
# claim 4d: Ja and Jb hold, certified with the default bound gap
JAMMER_COUNTS = (1, 2, 3)
JAMMERS_SERIES = {("proposed@irs_g", 20.0): [1.22, 0.83, 0.71], ("proposed@irs_m", 20.0): [1.17, 0.80, 0.68],
                  ("no_irs", 20.0): [1.18, 0.80, 0.69]}


def jammers_summary(series=None, bound_gap: float = 0.001) -> pd.DataFrame:
    """A K jammers' summary from JAMMERS_SERIES (or ``series``, the same shape): point names like the sweep's,
    column n_jammers, the rate and its lower bound (rate - bound_gap)."""
    rows = []
    for (label, radius), values in (JAMMERS_SERIES if series is None else series).items():
        scheme, _, dep = label.partition("@")
        for k, v in zip(JAMMER_COUNTS, values):
            rows.append({"point": f"{scheme}-{dep}_D{radius:g}_K{k}" if dep else f"{scheme}_D{radius:g}_K{k}",
                         "label": label, "scheme": scheme, "deployment": dep, "jammer_radius_m": radius,
                         "jammer_power_dbm": 30.0, "n_elements": 100 if dep else 0, "status": "ok", "n_jammers": k,
                         METRIC: v, lower_bound_column(METRIC): v - bound_gap})
    return pd.DataFrame(rows)
