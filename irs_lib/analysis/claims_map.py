"""The claims map: every claim of the paper decided at every sweep point where it is defined.

The paper states each claim for its own figure: 2a-2f at one jammer power (Fig. 2, p_m = 30 dBm),
3a-3e along p_m (Fig. 3), 4a-4d along L (Fig. 4). The map decides the same conditions
(:data:`irs_lib.analysis.claims.CLAIMS`, one definition) point by point:

- the trajectory claims 2a-2f at every p_m of the Fig. 3 sweep (its points hold trajectories) and at
  every D_m of it (2e compares D_m = 0 with 20, so it has one row per p_m);
- 3a-3e at each p_m of the Fig. 3 sweep (each comparison at one p_m), at the paper's D_m;
- 4a-4d at each L of the Fig. 4 sweep (steps and rises in L compare a point with the smaller L's).

:func:`claims_map` returns the tidy table (one row per claim, regime point and condition, with the
numbers and the verdict of the claim at that point, in the vocabulary of
:mod:`irs_lib.analysis.claims`, certified bracket included); :func:`point_verdicts` collapses it to
one row per claim and point; :func:`holding_ranges` states, for each claim, the sub-ranges of the
axis where it holds, computed from the points. :func:`claims_maps_by_model` builds the map of each IRS
channel model (the far-field sweeps and the exact channel's, :data:`irs_lib.analysis.claims.MODEL_SWEEPS`) in one
table with a ``channel_model`` column, :func:`holding_ranges_by_model` their statements side by side. The
figure (claims x regime coloured by verdict) is
:func:`irs_lib.figures.claims_map.plot_claims_map`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from irs_lib.analysis.claims import (
    AT_TOP,
    CLAIMS,
    CROSSOVER,
    FAR_FIELD,
    MODEL_NAMES,
    MODEL_SWEEPS,
    ClaimSpec,
    SweepTable,
    certified,
    conditions_at,
    fig2_stats,
    model_sweep,
    verdict,
)
from irs_lib.analysis.vocabulary import AXIS_SYMBOL, FAILS, L_AXIS, PARTLY, PM_AXIS, is_holding
from irs_lib.io.results import read_summary

MAP_COLUMNS = ["claim", "figure", "regime_axis", "regime_value", "jammer_radius_m", "verdict", "certified", "condition",
               "lhs", "relation", "rhs", "lhs_lower_bound", "rhs_lower_bound", "unit", "margin", "holds", "decided",
               "numbers"]
POINT_COLUMNS = ["claim", "figure", "regime_axis", "regime_value", "jammer_radius_m", "verdict", "certified",
                 "n_conditions", "n_holding", "min_margin", "evidence"]
HOLDS_WORD, PARTLY_WORD, FAILS_WORD, NO_DATA_WORD = "holds", "holds partly", "does not hold", "no data"


def _radii(spec: ClaimSpec, table: SweepTable, every_radius: bool) -> list[float | None]:
    """The D_m values a claim is decided at: both D_m for the trajectory claims (and for every claim
    with ``every_radius``), the paper's D_m otherwise; [None] for a claim comparing the two D_m."""
    if spec.radius_m is None:
        return [None]
    return table.radii() if spec.trajectory or every_radius else [spec.radius_m]


def claims_map(fig3: pd.DataFrame | None = None, fig4: pd.DataFrame | None = None,
               trajectories: pd.DataFrame | None = None, every_radius: bool = False,
               claims: tuple[ClaimSpec, ...] = CLAIMS) -> pd.DataFrame:
    """Every claim at every point where it is defined: one row per (claim, regime point, condition).

    fig3: the Fig. 3 sweep summary (axis jammer_power_dbm); fig4: the Fig. 4 summary (axis n_elements);
    trajectories: :func:`irs_lib.analysis.claims.fig2_stats` of the Fig. 3 sweep (its points'
    trajectory descriptors, for 2a-2f). A missing table leaves its claims out. Columns
    :data:`MAP_COLUMNS`: regime_axis / regime_value (dBm or L), jammer_radius_m (NaN for a claim
    comparing D_m = 0 with 20), verdict and certified of the claim at that point (the same on each of
    its condition rows), then the condition's sides (lhs, rhs, their certified lower bounds, NaN where
    there are none, in ``unit``), margin (positive when it holds), holds, decided and the numbers as
    text. A point whose schemes are missing (e.g. a failed run) has one row with verdict "no data".
    """
    tables = {"trajectory": None if trajectories is None else SweepTable(trajectories, PM_AXIS),
              PM_AXIS: None if fig3 is None else SweepTable(fig3, PM_AXIS),
              L_AXIS: None if fig4 is None else SweepTable(fig4, L_AXIS)}
    rows = []
    for spec in claims:
        table = tables["trajectory" if spec.trajectory else spec.axis]
        if table is None:
            continue
        for r in _radii(spec, table, every_radius):
            for x in table.axis_values(spec.labels, r):
                conds = conditions_at(spec, table, x, r)
                if conds is None:
                    continue
                head = {"claim": spec.claim_id, "figure": spec.figure, "regime_axis": spec.axis, "regime_value": x,
                        "jammer_radius_m": math.nan if r is None else r, "verdict": verdict(conds),
                        "certified": certified(conds)}
                if not conds:
                    rows.append({**head, "condition": "", "numbers": "no point with the schemes this claim compares"})
                for c in conds:
                    rows.append({**head, "condition": c.name, "lhs": c.lhs.value, "relation": c.relation,
                                 "rhs": c.rhs.value,
                                 "lhs_lower_bound": math.nan if c.lhs.exact else c.lhs.lower,
                                 "rhs_lower_bound": math.nan if c.rhs.exact else c.rhs.lower, "unit": c.unit,
                                 "margin": c.margin, "holds": c.holds, "decided": c.decided, "numbers": c.describe()})
    return pd.DataFrame(rows, columns=MAP_COLUMNS)


def claims_map_from_results(results_dir: str | Path, every_radius: bool = False,
                            channel_model: str = FAR_FIELD) -> pd.DataFrame:
    """:func:`claims_map` of the result files of one channel model (:data:`irs_lib.analysis.claims.MODEL_SWEEPS`):
    for the far field results/fig3.csv with its points (results/fig3/<point>) and results/fig4.csv, for the
    exact channel exact_fig3 and exact_fig4; those that exist."""
    r = Path(results_dir)
    s3, s4 = model_sweep(channel_model, "3"), model_sweep(channel_model, "4")
    fig3 = read_summary(r / f"{s3}.csv") if (r / f"{s3}.csv").is_file() else None
    fig4 = read_summary(r / f"{s4}.csv") if (r / f"{s4}.csv").is_file() else None
    traj = fig2_stats(fig3, r / s3) if fig3 is not None else None
    return claims_map(fig3, fig4, traj, every_radius)


MODEL_COLUMN = "channel_model"


def claims_maps_by_model(results_dir: str | Path, every_radius: bool = False) -> pd.DataFrame:
    """The claims map of every channel model whose sweeps exist, one table: :func:`claims_map_from_results` per
    model (far field first), with a first column ``channel_model`` (far_field | exact). Split it by that column
    before :func:`point_verdicts` or :func:`holding_ranges` (:func:`holding_ranges_by_model`)."""
    maps = []
    for model in MODEL_SWEEPS:
        cmap = claims_map_from_results(results_dir, every_radius, model)
        if len(cmap):
            maps.append(cmap.assign(**{MODEL_COLUMN: model}))
    if not maps:
        return pd.DataFrame(columns=[MODEL_COLUMN, *MAP_COLUMNS])
    out = pd.concat(maps, ignore_index=True)
    return out[[MODEL_COLUMN, *MAP_COLUMNS]]


def by_model(cmap: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """A claims map split by channel model (one entry, far_field, for a map without the column)."""
    if MODEL_COLUMN not in cmap or cmap.empty:
        return {FAR_FIELD: cmap.drop(columns=MODEL_COLUMN, errors="ignore")}
    return {m: g.drop(columns=MODEL_COLUMN).reset_index(drop=True)
            for m, g in cmap.groupby(MODEL_COLUMN, sort=False)}


_KEYS = ["claim", "jammer_radius_m", "regime_value"]


def point_verdicts(cmap: pd.DataFrame) -> pd.DataFrame:
    """One row per (claim, D_m, regime point) of a claims map: columns :data:`POINT_COLUMNS`
    (n_conditions, n_holding, the smallest margin, and the numbers of every condition as evidence)."""
    if cmap.empty:
        return pd.DataFrame(columns=POINT_COLUMNS)
    keyed = cmap.assign(_r=cmap["jammer_radius_m"].fillna(-1.0))
    out = []
    for _, g in keyed.groupby(["claim", "_r", "regime_value"], sort=False):
        first = g.iloc[0]
        has = g[g["condition"] != ""]
        out.append({**{k: first[k] for k in ("claim", "figure", "regime_axis", "regime_value", "jammer_radius_m",
                                             "verdict", "certified")},
                    "n_conditions": len(has), "n_holding": int(has["holds"].astype(bool).sum()),
                    "min_margin": float(has["margin"].min()) if len(has) else math.nan,
                    "evidence": "; ".join(f"{c}: {n}" + (f" {u}" if isinstance(u, str) and u else "")
                                          for c, n, u in zip(has["condition"], has["numbers"], has["unit"]))
                    or str(first["numbers"])})
    return pd.DataFrame(out, columns=POINT_COLUMNS)


def _status(v: str) -> str:
    if is_holding(v):
        return HOLDS_WORD
    return {PARTLY: PARTLY_WORD, FAILS: FAILS_WORD}.get(v, NO_DATA_WORD)


def status_runs(values, verdicts) -> list[tuple[str, list[float]]]:
    """Maximal runs of consecutive points (sorted by value) with the same status (holds, holds
    partly, does not hold, no data): [(status, [values])]."""
    order = np.argsort(np.asarray(values, dtype=float), kind="stable")
    runs: list[tuple[str, list[float]]] = []
    for i in order:
        s, x = _status(verdicts[i]), float(values[i])
        if runs and runs[-1][0] == s:
            runs[-1][1].append(x)
        else:
            runs.append((s, [x]))
    return runs


def _span(xs: list[float], all_xs: list[float], sym: str, unit: str) -> str:
    u = f" {unit}" if unit else ""
    lo, hi = xs[0], xs[-1]
    if lo == all_xs[0] and hi == all_xs[-1]:
        return f"at every {sym} ({lo:g} to {hi:g}{u})" if len(all_xs) > 1 else f"at {sym} = {lo:g}{u}"
    if lo == hi:
        return f"at {sym} = {lo:g}{u}"
    if lo == all_xs[0]:
        return f"for {sym} <= {hi:g}{u}"
    if hi == all_xs[-1]:
        return f"for {sym} >= {lo:g}{u}"
    return f"for {sym} in [{lo:g}, {hi:g}]{u}"


def describe_runs(values, verdicts, axis: str) -> str:
    """Where a claim holds, from its per-point verdicts along one axis, as a sentence.

    One status everywhere: "holds at every p_m (-60 to 40 dBm)". One change: "holds for p_m <= 20 dBm,
    does not hold for p_m >= 30 dBm (the change lies between 20 and 30 dBm)". Otherwise every
    sub-range is listed by status: "holds for p_m <= -20 dBm and at p_m = 40 dBm; does not hold for
    p_m in [0, 30] dBm" (a non-monotone pattern is stated as it is).
    """
    sym, unit = AXIS_SYMBOL[axis]
    u = f" {unit}" if unit else ""
    runs = status_runs(values, verdicts)
    if not runs:
        return "no point"
    all_xs = [x for _, xs in runs for x in xs]
    if len(runs) == 1:
        span = _span(runs[0][1], all_xs, sym, unit)
        return f"{runs[0][0]} {span.replace('at every', 'at any') if runs[0][0] == FAILS_WORD else span}"
    if len(runs) == 2:
        (s1, a), (s2, b) = runs
        return (f"{s1} {_span(a, all_xs, sym, unit)}, {s2} {_span(b, all_xs, sym, unit)} (the change lies between "
                f"{a[-1]:g} and {b[0]:g}{u})")
    by_status: dict[str, list[str]] = {}
    for s, xs in runs:
        by_status.setdefault(s, []).append(_span(xs, all_xs, sym, unit))
    return "; ".join(f"{s} " + " and ".join(spans) for s, spans in by_status.items())


def _as_paper(spec: ClaimSpec, statuses: list[str]) -> bool | None:
    """Whether the per-point pattern is the one the paper states (None for the trajectory claims,
    which the paper states at one p_m only)."""
    if spec.trajectory or not statuses:
        return None
    if spec.pattern == CROSSOVER:
        collapsed = [s for i, s in enumerate(statuses) if i == 0 or s != statuses[i - 1]]
        return collapsed == [HOLDS_WORD, FAILS_WORD]
    if spec.pattern == AT_TOP:
        return statuses[-1] == HOLDS_WORD
    return all(s == HOLDS_WORD for s in statuses)


_PATTERN_WORDS = {CROSSOVER: "holds at the low end of the axis and not at the high end, with one change",
                  AT_TOP: "holds at the high end of the axis"}


def holding_ranges(cmap: pd.DataFrame, claims: tuple[ClaimSpec, ...] = CLAIMS) -> pd.DataFrame:
    """For each claim (and D_m) of a claims map, a computed statement of where it holds.

    Columns: claim, jammer_radius_m, regime_axis, statement (e.g. "2a at D_m = 0 m: holds for
    p_m <= 20 dBm, does not hold for p_m >= 30 dBm (...)", with the number of certified points), holds_at (the
    regime values where it holds), as_paper (whether the pattern is the one the paper states: at
    every point, or the crossover of 3b, or the top end for 4a; None for the trajectory claims the
    paper states at one p_m only).
    """
    pts = point_verdicts(cmap)
    specs = {s.claim_id: s for s in claims}
    rows = []
    if pts.empty:
        return pd.DataFrame(columns=["claim", "jammer_radius_m", "regime_axis", "statement", "holds_at", "as_paper"])
    for (cid, _r), g in pts.assign(_r=pts["jammer_radius_m"].fillna(-1.0)).groupby(["claim", "_r"], sort=False):
        spec = specs[cid]
        g = g.sort_values("regime_value")
        values, verdicts = list(g["regime_value"]), list(g["verdict"])
        radius = g["jammer_radius_m"].iloc[0]
        where = f" at D_m = {radius:g} m" if not pd.isna(radius) else " (D_m = 0 against 20 m)"
        what = f" ({spec.at_point})" if spec.at_point else ""
        text = f"{cid}{what}{where}: {describe_runs(values, verdicts, spec.axis)}"
        holding = g[[is_holding(v) for v in verdicts]]
        n_cert = int((holding["certified"] == True).sum())         # noqa: E712 - None/NaN are not True
        if holding["certified"].notna().any():
            text += f" (certified by the bracket at {n_cert} of the {len(holding)} points where it holds)"
        statuses = [_status(v) for v in verdicts]
        ok = _as_paper(spec, statuses)
        if ok is not None:
            text += "; as the paper says." if ok else \
                f"; the paper says it {_PATTERN_WORDS.get(spec.pattern, 'holds at every point')}."
        else:
            text += "."
        rows.append({"claim": cid, "jammer_radius_m": radius, "regime_axis": spec.axis, "statement": text,
                     "holds_at": [float(v) for v in holding["regime_value"]], "as_paper": ok})
    return pd.DataFrame(rows)


def holding_ranges_by_model(cmap: pd.DataFrame, claims: tuple[ClaimSpec, ...] = CLAIMS) -> pd.DataFrame:
    """:func:`holding_ranges` of each channel model of a map (:func:`claims_maps_by_model`), side by side: one row
    per claim and D_m, a statement column per model (``far field``, ``exact``; a dash where a model has no row)."""
    out = None
    for model, part in by_model(cmap).items():
        ranges = holding_ranges(part, claims)
        if ranges.empty:
            continue
        col = MODEL_NAMES.get(model, model)
        ranges = ranges[["claim", "jammer_radius_m", "regime_axis", "statement"]].rename(columns={"statement": col})
        ranges = ranges.assign(_r=ranges["jammer_radius_m"].fillna(-1.0))
        out = ranges if out is None else out.merge(ranges.drop(columns=["jammer_radius_m", "regime_axis"]),
                                                   on=["claim", "_r"], how="outer")
    if out is None:
        return pd.DataFrame(columns=["claim", "jammer_radius_m", "regime_axis"])
    return out.drop(columns="_r").reset_index(drop=True)
