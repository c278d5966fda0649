"""Ablations of the paper's choices, computed from the result files (docs/ablations.md).

Each design ablation is a sweep of its own (``params/ablation_*.yaml``, a figure's file with one choice
changed) compared point by point with the figure's sweep it extends (:data:`ABLATIONS`):

- ``maxmin_pm`` / ``maxmin_L``: P2 by true max-min over the jammer samples instead of the eq. (12)
  weights, on the Fig. 3 axis (p_m) and the Fig. 4 axis (L), both deployments, D_m = 20;
- ``non_robust_pm``: the non-robust designs (planned for D_m = 0) against the robust ones at D_m = 20,
  along the whole Fig. 3 axis;
- ``cascade``: the Fig. 2 points designed and evaluated under the physical cascade convention.

:func:`paired_table` joins the two sweeps on (deployment, D_m, axis value) and decides, with the
claims' bracket-aware :class:`~irs_lib.analysis.claims.Condition`, whether the ablation's rate is
above the reference's; :func:`redecided_claims` decides the paper's claims again with the ablation's
points in place of the reference's (e.g. claims 3d and 4d with max-min phases);
:func:`trajectory_shift` says how far the trajectories move (the cascade convention);
:func:`ablation_sentence` and :func:`claims_sentence` state the outcome in one computed sentence.

The model ablation re-evaluates every final design of the figure sweeps under the exact spherical-wave
channel without recomputing it (:mod:`irs_lib.pipeline.channel_model_cache` computes and caches the
rows, ``results/channel_models.csv``); here its table is summarised: :func:`channel_model_summary`
(a computed sentence), :func:`channel_model_points` (one row per design) and :func:`certified_discrepancy`
(how far the comparison's certified far-field worst case lies from the point's own certified one, where
both are on the same region). The figure is
:func:`irs_lib.figures.ablations.plot_ablations`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from irs_lib.analysis.claims import (
    CLAIM_BY_ID,
    Condition,
    Quantity,
    path_gap_m,
    trajectory_stats,
    verdict,
)
from irs_lib.analysis.claims_map import claims_map, holding_ranges, point_verdicts
from irs_lib.analysis.vocabulary import (
    DEPLOYMENT_NAMES,
    DIFFERENCE_THRESHOLD,
    HOLDS_CERTIFIED,
    L_AXIS,
    METRIC,
    PM_AXIS,
    RATE_UNIT,
    SHORT_RATE,
    is_holding,
)
from irs_lib.io.results import lower_bound_column, read_csv, read_point, read_summary

PAIR_KEYS = ["deployment", "jammer_radius_m"]
CHANNEL_MODEL_CSV = "channel_models.csv"     # under the results folder (written by the stage channel_models)


@dataclass(frozen=True)
class Ablation:
    """One design ablation: its sweep (``results/<sweep>``), the figure sweep it is compared with, the
    axis of both, the names of the two designs, and the paper's claims decided again with its points.

    ``expect``: the relation of the ablation's rate to the reference's that the comparison tests
    (">": the ablation is the better design, "<": the reference is).
    """

    name: str
    sweep: str
    reference: str
    axis: str
    title: str
    reference_name: str
    ablation_name: str
    expect: str = ">"
    claims: tuple[str, ...] = ()
    short: str = ""


ABLATIONS: tuple[Ablation, ...] = (
    Ablation("maxmin_pm", "ablation_maxmin_pm", "fig3", PM_AXIS,
             "P2 by true max-min against the eq. (12) weights (Fig. 3 axis)",
             "eq. (12) weights", "max-min", ">", ("3d", "3e"), "max-min minus eq. (12), Fig. 3 axis"),
    Ablation("maxmin_L", "ablation_maxmin_L", "fig4", L_AXIS,
             "P2 by true max-min against the eq. (12) weights (Fig. 4 axis)",
             "eq. (12) weights", "max-min", ">", ("4c", "4d"), "max-min minus eq. (12), Fig. 4 axis"),
    Ablation("non_robust_pm", "ablation_non_robust_pm", "fig3", PM_AXIS,
             "Robust (designed for D_m = 20) against non-robust (designed for D_m = 0), evaluated at D_m = 20",
             "robust", "non-robust", "<", (), "non-robust minus robust, Fig. 3 axis"),
    Ablation("cascade", "ablation_cascade", "fig2", PM_AXIS,
             "The physical cascade convention against the paper's h_gr^H Gamma h_ru (Fig. 2 points)",
             "paper's convention", "physical convention", ">", (), "physical minus paper's convention"),
)
ABLATION_BY_NAME = {a.name: a for a in ABLATIONS}


# -- design ablations: two sweeps point by point ---------------------------------------------------
def _quantity(row: pd.Series, metric: str) -> Quantity:
    lb = row.get(lower_bound_column(metric), math.nan)
    return Quantity(float(row[metric]), math.nan if pd.isna(lb) else float(lb))


def paired_table(reference: pd.DataFrame, ablated: pd.DataFrame, ablation: Ablation,
                 metric: str = METRIC) -> pd.DataFrame:
    """The ablation's points beside the reference's, one row per (deployment, D_m, axis value) both have.

    reference, ablated: sweep summaries (failed points left out). Columns: deployment, scheme (IRS-G,
    IRS-M), jammer_radius_m, the axis, point_reference / point_ablation, reference / ablation (the
    metric, bit/s/Hz) and their certified lower bounds (both cascade conventions and both channel models are
    certified), difference
    (ablation - reference) with difference_low / difference_high, the interval the true difference
    lies in by those bounds, relative_difference
    (difference / |reference|), and verdict of "ablation ``expect`` reference" in the claims'
    vocabulary (certified when the brackets cannot overlap the other way).
    """
    keys = PAIR_KEYS + [ablation.axis]
    ref = reference[reference["status"] != "failed"]
    abl = ablated[ablated["status"] != "failed"]
    ref = ref[ref["deployment"].fillna("").isin(set(abl["deployment"].fillna("")))]
    rows = []
    for _, a in abl.iterrows():
        match = ref
        for k in keys:
            match = match[np.isclose(match[k].astype(float), float(a[k]))] if k != "deployment" else \
                match[match[k].fillna("") == (a[k] if isinstance(a[k], str) else "")]
        if len(match) != 1:
            continue
        r = match.iloc[0]
        qa, qr = _quantity(a, metric), _quantity(r, metric)
        cond = Condition(f"{ablation.ablation_name} {ablation.expect} {ablation.reference_name}", qa, ablation.expect,
                         qr, RATE_UNIT)
        dep = a["deployment"] if isinstance(a["deployment"], str) else ""
        rows.append({"deployment": dep, "scheme": DEPLOYMENT_NAMES.get(dep, dep),
                     "jammer_radius_m": float(a["jammer_radius_m"]), ablation.axis: float(a[ablation.axis]),
                     "point_reference": r["point"], "point_ablation": a["point"],
                     "reference": qr.value, "reference_lower_bound": qr.lower, "ablation": qa.value,
                     "ablation_lower_bound": qa.lower, "difference": qa.value - qr.value,
                     # the true difference lies in
                     # [ablation's bound - reference found, ablation found - reference's bound]
                     "difference_low": qa.lower - qr.value, "difference_high": qa.value - qr.lower,
                     "relative_difference": (qa.value - qr.value) / abs(qr.value) if qr.value != 0 else math.nan,
                     "verdict": verdict([cond])})
    return pd.DataFrame(rows)


def paired_from_results(results_dir: str | Path, ablation: Ablation, metric: str = METRIC) -> pd.DataFrame | None:
    """:func:`paired_table` of ``results/<reference>.csv`` and ``results/<sweep>.csv`` (None if either is missing)."""
    r = Path(results_dir)
    if not (r / f"{ablation.reference}.csv").is_file() or not (r / f"{ablation.sweep}.csv").is_file():
        return None
    return paired_table(read_summary(r / f"{ablation.reference}.csv"), read_summary(r / f"{ablation.sweep}.csv"),
                        ablation, metric)


def substituted(reference: pd.DataFrame, ablated: pd.DataFrame, ablation: Ablation) -> pd.DataFrame:
    """The reference sweep with each point the ablation also ran (same deployment, D_m, axis value)
    replaced by the ablation's, under the reference's scheme label: the figure as the ablated design
    would draw it."""
    keys = PAIR_KEYS + [ablation.axis]
    abl = ablated.assign(deployment=ablated["deployment"].fillna(""))
    ref = reference.assign(deployment=reference["deployment"].fillna(""))

    def key(df):
        return list(zip(df["deployment"], *(df[k].astype(float).round(9) for k in keys[1:])))
    replaced = set(key(abl))
    kept = ref[[k not in replaced for k in key(ref)]]
    labels = dict(zip(key(ref), ref["label"]))
    moved = abl.assign(label=[labels.get(k, lbl) for k, lbl in zip(key(abl), abl["label"])])
    return pd.concat([kept, moved], ignore_index=True)


def redecided_claims(reference: pd.DataFrame, ablated: pd.DataFrame, ablation: Ablation) -> pd.DataFrame:
    """The ablation's claims (``ablation.claims``) over the axis with the reference's points, and again
    with the ablation's in their place: columns claim, design (reference / ablation name), statement
    (:func:`irs_lib.analysis.claims_map.holding_ranges`), holds_at, and the smallest and largest over
    the axis of the claim's per-point margin (its tightest condition's larger minus smaller side,
    positive where it holds, bit/s/Hz for the rate claims: how far a claim is from flipping)."""
    specs = tuple(CLAIM_BY_ID[c] for c in ablation.claims)
    if not specs:
        return pd.DataFrame(columns=["claim", "design", "statement", "holds_at", "smallest_margin", "largest_margin"])
    out = []
    for name, table in ((ablation.reference_name, reference),
                        (ablation.ablation_name, substituted(reference, ablated, ablation))):
        kw = {"fig3": table} if ablation.axis == PM_AXIS else {"fig4": table}
        cmap = claims_map(**kw, claims=specs)
        margins = point_verdicts(cmap).groupby("claim")["min_margin"]
        lo, hi = margins.min(), margins.max()
        for _, r in holding_ranges(cmap, specs).iterrows():
            out.append({"claim": r["claim"], "design": name, "statement": r["statement"], "holds_at": r["holds_at"],
                        "smallest_margin": float(lo[r["claim"]]), "largest_margin": float(hi[r["claim"]])})
    return pd.DataFrame(out)


def claims_sentence(claims: pd.DataFrame, ablation: Ablation) -> str:
    """A computed sentence from :func:`redecided_claims`: per claim, at how many points it holds with each
    design and how its margin over the axis moves (smallest and largest, bit/s/Hz for the rate claims)."""
    if claims is None or claims.empty:
        return ""
    parts = []
    for cid, g in claims.groupby("claim", sort=True):
        ref, abl = (g[g["design"] == name].iloc[0] for name in (ablation.reference_name, ablation.ablation_name))
        parts.append(f"{cid} holds at {len(ref['holds_at'])} points with the {ablation.reference_name} and at "
                     f"{len(abl['holds_at'])} with {ablation.ablation_name}; its margin runs from "
                     f"{ref['smallest_margin']:+.3f} to {ref['largest_margin']:+.3f} with the "
                     f"{ablation.reference_name} and from {abl['smallest_margin']:+.3f} to "
                     f"{abl['largest_margin']:+.3f} with {ablation.ablation_name}")
    return f"With {ablation.ablation_name} in place of the {ablation.reference_name}: " + "; ".join(parts) + "."


def trajectory_shift(results_dir: str | Path, pairs: pd.DataFrame, reference_sweep: str,
                     ablation_sweep: str) -> pd.DataFrame:
    """How far each ablated trajectory lies from the reference's, per paired point: mean and largest
    horizontal distance slot by slot (m), and each design's share of slots above the GN
    (:func:`irs_lib.analysis.claims.trajectory_stats`)."""
    rows = []
    for _, p in pairs.iterrows():
        sol_r, _, system = read_point(Path(results_dir) / reference_sweep / p["point_reference"])
        sol_a, _, _ = read_point(Path(results_dir) / ablation_sweep / p["point_ablation"])
        gap = np.linalg.norm(sol_r.q_m[:, :2] - sol_a.q_m[:, :2], axis=1)
        near = [trajectory_stats(s.q_m, system.gn_m, system.jammer_center_m)["hover_share"] for s in (sol_r, sol_a)]
        rows.append({"scheme": p["scheme"], "jammer_radius_m": p["jammer_radius_m"],
                     "mean_gap_m": path_gap_m(sol_r.q_m, sol_a.q_m),
                     "max_gap_m": float(gap.max()), "hover_share_reference": near[0], "hover_share_ablation": near[1]})
    return pd.DataFrame(rows)


def ablation_sentence(pairs: pd.DataFrame, ablation: Ablation) -> str:
    """One computed sentence per ablation: per scheme, the range of the difference over the points
    (named by the axis value, or by D_m where the axis holds one value) and how many points the
    comparison holds at (certified or within the bracket)."""
    if pairs is None or pairs.empty:
        return f"{ablation.title}: no paired points."
    by = ablation.axis if pairs[ablation.axis].nunique() > 1 else "jammer_radius_m"
    sym, unit = ("p_m", " dBm") if by == PM_AXIS else ("L", "") if by == L_AXIS else ("D_m", " m")
    parts = []
    for scheme, g in pairs.groupby("scheme", sort=True):
        lo, hi = g.loc[g["difference"].idxmin()], g.loc[g["difference"].idxmax()]
        n_cert = int((g["verdict"] == HOLDS_CERTIFIED).sum())
        n_hold = int(sum(is_holding(v) for v in g["verdict"]))
        word = "above" if ablation.expect == ">" else "below"
        parts.append(f"{scheme}: {ablation.ablation_name} minus {ablation.reference_name} runs from "
                     f"{lo['difference']:+.3f} ({sym} = {lo[by]:g}{unit}) to {hi['difference']:+.3f} bit/s/Hz ({sym} = "
                     f"{hi[by]:g}{unit}); {ablation.ablation_name} is {word} at {n_hold} of {len(g)} points ({n_cert} "
                     "certified)")
    return f"{ablation.title}: " + "; ".join(parts) + "."


# -- the model ablation: every final design under the spherical-wave channel ------------------------
def channel_model_summary(table: pd.DataFrame) -> str:
    """A computed sentence: how many designs differ by more than the threshold, and the largest difference."""
    if table is None or table.empty:
        return "No design was evaluated under the spherical-wave channel."
    by_point = table.groupby(["sweep", "point"])
    flagged = by_point["exact_differs"].any()
    worst = table.loc[table["exact_relative_difference"].abs().idxmax()]
    excess, relative = certified_discrepancy(table)
    radii = ", ".join(f"{r:.2f}" for r in sorted(table["exclusion_radius_m"].unique()))
    n_same = int(by_point["region_as_designed"].all().sum())
    per_scheme = []
    for label, g in table.groupby("label", sort=True):
        f = g.groupby(["sweep", "point"])["exact_differs"].any()
        per_scheme.append(f"{label}: {int(f.sum())} of {len(f)}")
    return (f"{int(flagged.sum())} of {len(flagged)} final designs have at least one of the four rates more than "
            f"{DIFFERENCE_THRESHOLD:.0%} apart under the spherical-wave channel ({'; '.join(per_scheme)}). The largest "
            f"difference is {worst['exact_relative_difference']:+.1%} ({worst['rate']}, {worst['far_field']:.3f} "
            f"-> {worst['exact']:.3f} bit/s/Hz) at {worst['sweep']}/{worst['point']}. Both models are certified "
            "(branch and bound under each model's own bound, the same tolerance) on one admissible region, which keeps "
            f"every jammer position at least r_min from every element (exclusion radius {radii} m about the reference "
            f"element; the designs' own region for {n_same} of {len(flagged)} designs); on those designs the "
            f"comparison's far-field worst cases lie within {excess:.4f} bit/s/Hz ({relative:.1%} of the value) of "
            "the points' own certified ones, at most the two brackets.")


def channel_model_points(table: pd.DataFrame) -> pd.DataFrame:
    """One row per design of :func:`irs_lib.pipeline.channel_model_cache.channel_model_sweep`'s table: the
    per-slot worst rate under both models (certified) and its relative difference, the largest
    |relative difference| of the four rates, and the rates that differ by more than the threshold."""
    if table is None or table.empty:
        return pd.DataFrame()
    out = []
    for (sweep, point), g in table.groupby(["sweep", "point"], sort=False):
        w = g[g["rate"] == METRIC].iloc[0]
        out.append({"sweep": sweep, "point": point, "jammer_radius_m": w["jammer_radius_m"],
                    "jammer_power_dbm": w["jammer_power_dbm"], "n_elements": w["n_elements"],
                    "worst_far_field": w["far_field"], "worst_exact": w["exact"],
                    "worst_relative_difference": w["exact_relative_difference"],
                    "largest_relative_difference": float(g["exact_relative_difference"].abs().max()),
                    "differs": ", ".join(SHORT_RATE.get(x, x)
                                         for x in g.loc[g["exact_differs"].astype(bool), "rate"])})
    return pd.DataFrame(out)


def certified_discrepancy(table: pd.DataFrame) -> tuple[float, float]:
    """(bit/s/Hz, relative) largest |difference| between the comparison's certified far-field worst case (per
    slot or static) and the point's own certified one, absolute and relative to the latter, over the designs
    whose comparison region is their own (the others have no own value for it). Two certified evaluations of
    one design on one region: at most the sum of their brackets, 2 x ``evaluation.certify_tolerance_bps_hz``."""
    worst = table[table["rate"].isin(["rate_per_slot_worst_bps_hz", "rate_static_worst_bps_hz"])]
    worst = worst[worst["far_field_certified"].notna()]
    if worst.empty:
        return math.nan, math.nan
    gap = (worst["far_field"] - worst["far_field_certified"]).abs()
    return float(gap.max()), float((gap / worst["far_field_certified"].abs()).max())


# -- everything at once: the notebook's and the report's input --------------------------------------
@dataclass
class AblationResults:
    """Every ablation table from one results folder: ``pairs`` and ``claims`` by ablation name (None
    where a sweep is missing), the cascade trajectories' ``shift``, and the spherical-wave ``channel_models``."""

    pairs: dict[str, pd.DataFrame | None]
    claims: dict[str, pd.DataFrame]
    shift: pd.DataFrame | None
    channel_models: pd.DataFrame | None


def ablations_from_results(results_dir: str | Path) -> AblationResults:
    """:class:`AblationResults` of ``results_dir`` (its figure and ablation sweeps, channel_models.csv)."""
    r = Path(results_dir)
    pairs, claims = {}, {}
    for a in ABLATIONS:
        pairs[a.name] = paired_from_results(r, a)
        if pairs[a.name] is not None and a.claims:
            claims[a.name] = redecided_claims(read_summary(r / f"{a.reference}.csv"),
                                              read_summary(r / f"{a.sweep}.csv"), a)
    cascade = ABLATION_BY_NAME["cascade"]
    shift = None
    if pairs["cascade"] is not None and len(pairs["cascade"]):
        shift = trajectory_shift(r, pairs["cascade"], cascade.reference, cascade.sweep)
    cm = read_csv(r / CHANNEL_MODEL_CSV) if (r / CHANNEL_MODEL_CSV).is_file() else None
    return AblationResults(pairs, claims, shift, cm)
