"""Ablations of the paper's choices, computed from the result files (docs/ablations.md).

Each design ablation is a sweep of its own (``params/ablation_*.yaml``, a figure's file with one choice
changed) compared point by point with the figure's sweep it extends (:data:`ABLATIONS`):

- ``maxmin_pm`` / ``maxmin_L``: P2 by true max-min over the jammer samples instead of the eq. (12)
  weights, on the Fig. 3 axis (p_m) and the Fig. 4 axis (L), both deployments, D_m = 20;
- ``non_robust_pm``: the non-robust designs (planned for D_m = 0) against the robust ones at D_m = 20,
  along the whole Fig. 3 axis;
- ``cascade``: the Fig. 2 points designed and evaluated under the physical cascade convention.

:func:`paired_table` joins the two sweeps on (deployment, D_m, axis value) and decides, with the
claims' bracket-aware :class:`~irs_lib.pipeline.claims.Condition`, whether the ablation's rate is
above the reference's; :func:`redecided_claims` decides the paper's claims again with the ablation's
points in place of the reference's (e.g. claims 3d and 4d with max-min phases);
:func:`trajectory_shift` says how far the trajectories move (the cascade convention).

The model ablation re-evaluates every final design of the figure sweeps under the exact spherical-wave
channel without recomputing it (:func:`channel_model_sweep`, per-point reuse like the sweeps):
:func:`channel_model_point` compares the four rates of one design under both channel models by the
same sampled search (:mod:`irs_lib.evaluation.channel_models`), beside the point's certified far-field
rates, and flags differences above 5 %.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from irs_lib.evaluation.channel_models import (
    DIFFERENCE_THRESHOLD,
    compare_rates,
    comparison_system,
    evaluate_channel_models,
)
from irs_lib.io import atomic
from irs_lib.io.solution import METRICS_FILE
from irs_lib.model.jammer import same_admissible_region
from irs_lib.pipeline.claims import (
    CLAIM_BY_ID,
    L_AXIS,
    METRIC,
    PM_AXIS,
    RATE_UNIT,
    HOLDS_CERTIFIED,
    Condition,
    Quantity,
    is_holding,
    lower_bound_column,
    path_gap_m,
    trajectory_stats,
    verdict,
)
from irs_lib.pipeline.claims_map import claims_map, holding_ranges, point_verdicts
from irs_lib.pipeline.plotting import SHORT_RATE, draw_scene, label_axis, style
from irs_lib.pipeline.results import read_csv, read_json, read_point, read_summary
from irs_lib.pipeline.sweeps import KEY_FILE, close_executor, code_fingerprint, make_executor

DEPLOYMENT_NAMES = {"irs_g": "IRS-G", "irs_m": "IRS-M", "": "w/o IRS"}
PAIR_KEYS = ["deployment", "jammer_radius_m"]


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
    Ablation("maxmin_pm", "ablation_maxmin_pm", "fig3", PM_AXIS, "P2 by true max-min against the eq. (12) weights (Fig. 3 axis)",
             "eq. (12) weights", "max-min", ">", ("3d", "3e"), "max-min minus eq. (12), Fig. 3 axis"),
    Ablation("maxmin_L", "ablation_maxmin_L", "fig4", L_AXIS, "P2 by true max-min against the eq. (12) weights (Fig. 4 axis)",
             "eq. (12) weights", "max-min", ">", ("4c", "4d"), "max-min minus eq. (12), Fig. 4 axis"),
    Ablation("non_robust_pm", "ablation_non_robust_pm", "fig3", PM_AXIS,
             "Robust (designed for D_m = 20) against non-robust (designed for D_m = 0), evaluated at D_m = 20",
             "robust", "non-robust", "<", (), "non-robust minus robust, Fig. 3 axis"),
    Ablation("cascade", "ablation_cascade", "fig2", PM_AXIS,
             "The physical cascade convention against the paper's h_gr^H Gamma h_ru (Fig. 2 points)",
             "paper's convention", "physical convention", ">", (), "physical minus paper's convention"),
)
ABLATION_BY_NAME = {a.name: a for a in ABLATIONS}
CHANNEL_MODEL_SWEEPS = ("fig2", "fig3", "fig4")      # every final design of the figures
CHANNEL_MODEL_DIR, CHANNEL_MODEL_CSV = "channel_models", "channel_models.csv"   # under the results folder
CHANNEL_MODEL_COLUMNS = ["sweep", "point", "label", "scheme", "deployment", "jammer_radius_m", "jammer_power_dbm", "n_elements",
                         "rate", "far_field", "spherical", "spherical_relative_difference", "spherical_differs",
                         "exclusion_radius_m", "region_as_designed", "far_field_certified", "far_field_certified_lower_bound"]


# -- design ablations: two sweeps point by point ---------------------------------------------------
def _quantity(row: pd.Series, metric: str) -> Quantity:
    lb = row.get(lower_bound_column(metric), math.nan)
    return Quantity(float(row[metric]), math.nan if pd.isna(lb) else float(lb))


def paired_table(reference: pd.DataFrame, ablated: pd.DataFrame, ablation: Ablation, metric: str = METRIC) -> pd.DataFrame:
    """The ablation's points beside the reference's, one row per (deployment, D_m, axis value) both have.

    reference, ablated: sweep summaries (failed points left out). Columns: deployment, scheme (IRS-G,
    IRS-M), jammer_radius_m, the axis, point_reference / point_ablation, reference / ablation (the
    metric, bit/s/Hz) and their lower bounds (certified; for a design the branch and bound cannot
    certify, e.g. under the physical convention, the sampled evaluator's coarse bound), difference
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
        cond = Condition(f"{ablation.ablation_name} {ablation.expect} {ablation.reference_name}", qa, ablation.expect, qr, RATE_UNIT)
        dep = a["deployment"] if isinstance(a["deployment"], str) else ""
        rows.append({"deployment": dep, "scheme": DEPLOYMENT_NAMES.get(dep, dep), "jammer_radius_m": float(a["jammer_radius_m"]),
                     ablation.axis: float(a[ablation.axis]), "point_reference": r["point"], "point_ablation": a["point"],
                     "reference": qr.value, "reference_lower_bound": qr.lower, "ablation": qa.value, "ablation_lower_bound": qa.lower,
                     "difference": qa.value - qr.value,
                     # the true difference lies in [ablation's bound - reference found, ablation found - reference's bound]
                     "difference_low": qa.lower - qr.value, "difference_high": qa.value - qr.lower,
                     "relative_difference": (qa.value - qr.value) / abs(qr.value) if qr.value != 0 else math.nan,
                     "verdict": verdict([cond])})
    return pd.DataFrame(rows)


def paired_from_results(results_dir: str | Path, ablation: Ablation, metric: str = METRIC) -> pd.DataFrame | None:
    """:func:`paired_table` of ``results/<reference>.csv`` and ``results/<sweep>.csv`` (None if either is missing)."""
    r = Path(results_dir)
    if not (r / f"{ablation.reference}.csv").is_file() or not (r / f"{ablation.sweep}.csv").is_file():
        return None
    return paired_table(read_summary(r / f"{ablation.reference}.csv"), read_summary(r / f"{ablation.sweep}.csv"), ablation, metric)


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
    (:func:`irs_lib.pipeline.claims_map.holding_ranges`), holds_at, and the smallest and largest over
    the axis of the claim's per-point margin (its tightest condition's larger minus smaller side,
    positive where it holds, bit/s/Hz for the rate claims: how far a claim is from flipping)."""
    specs = tuple(CLAIM_BY_ID[c] for c in ablation.claims)
    if not specs:
        return pd.DataFrame(columns=["claim", "design", "statement", "holds_at", "smallest_margin", "largest_margin"])
    out = []
    for name, table in ((ablation.reference_name, reference), (ablation.ablation_name, substituted(reference, ablated, ablation))):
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
        parts.append(f"{cid} holds at {len(ref['holds_at'])} points with the {ablation.reference_name} and at {len(abl['holds_at'])} "
                     f"with {ablation.ablation_name}; its margin runs from {ref['smallest_margin']:+.3f} to "
                     f"{ref['largest_margin']:+.3f} with the {ablation.reference_name} and from {abl['smallest_margin']:+.3f} "
                     f"to {abl['largest_margin']:+.3f} with {ablation.ablation_name}")
    return f"With {ablation.ablation_name} in place of the {ablation.reference_name}: " + "; ".join(parts) + "."


def trajectory_shift(results_dir: str | Path, pairs: pd.DataFrame, reference_sweep: str, ablation_sweep: str) -> pd.DataFrame:
    """How far each ablated trajectory lies from the reference's, per paired point: mean and largest
    horizontal distance slot by slot (m), and each design's share of slots above the GN
    (:func:`irs_lib.pipeline.claims.trajectory_stats`)."""
    rows = []
    for _, p in pairs.iterrows():
        sol_r, _, system = read_point(Path(results_dir) / reference_sweep / p["point_reference"])
        sol_a, _, _ = read_point(Path(results_dir) / ablation_sweep / p["point_ablation"])
        gap = np.linalg.norm(sol_r.q_m[:, :2] - sol_a.q_m[:, :2], axis=1)
        near = [trajectory_stats(s.q_m, system.gn_m, system.jammer_center_m)["hover_share"] for s in (sol_r, sol_a)]
        rows.append({"scheme": p["scheme"], "jammer_radius_m": p["jammer_radius_m"], "mean_gap_m": path_gap_m(sol_r.q_m, sol_a.q_m),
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
        parts.append(f"{scheme}: {ablation.ablation_name} minus {ablation.reference_name} runs from {lo['difference']:+.3f} "
                     f"({sym} = {lo[by]:g}{unit}) to {hi['difference']:+.3f} bit/s/Hz ({sym} = {hi[by]:g}{unit}); "
                     f"{ablation.ablation_name} is {word} at {n_hold} of {len(g)} points ({n_cert} certified)")
    return f"{ablation.title}: " + "; ".join(parts) + "."


# -- the model ablation: every final design under the spherical-wave channel ------------------------
def _rate_bounds(metrics: dict) -> dict[str, tuple[float, float]]:
    """The point's certified far-field rates (found, certified lower bound) by rate name."""
    out = {}
    for name in ("rate_nominal_bps_hz", "rate_per_slot_worst_bps_hz", "rate_static_worst_bps_hz", "rate_mc_mean_bps_hz"):
        lb = metrics.get(lower_bound_column(name))
        value = metrics.get(name, math.nan)
        exact = name in ("rate_nominal_bps_hz", "rate_mc_mean_bps_hz")       # no search: the value itself
        out[name] = (value, value if exact else (math.nan if lb is None else lb))
    return out


def channel_model_point(point_dir: str | Path, threshold: float = DIFFERENCE_THRESHOLD) -> list[dict]:
    """The four rates of one saved design under both channel models, one row per rate.

    Columns: rate, far_field and spherical (the same sampled search, bit/s/Hz), spherical_relative_difference
    ((spherical - far_field) / |far_field|), spherical_differs (above ``threshold``), exclusion_radius_m
    (the comparison region's, :func:`~irs_lib.evaluation.channel_models.comparison_system`),
    region_as_designed (whether that region is the point's own), and the point's certified far-field
    value and lower bound (``far_field_certified``, ``far_field_certified_lower_bound``: the sampled
    far-field worst case can never lie below that bound; NaN, except for the nominal rate, where the
    comparison region is not the point's own, e.g. IRS-M inside the hemisphere). The design is not recomputed.
    """
    solution, params, system = read_point(point_dir)
    rows = compare_rates(evaluate_channel_models(solution, system, params.evaluation), threshold)
    compared = comparison_system(system)
    same = same_admissible_region(system, compared.jammer_irs_min_distance_m)
    certified = _rate_bounds(read_json(Path(point_dir) / METRICS_FILE))
    out = []
    for r in rows:
        value, lower = certified[r["rate"]]
        if r["rate"] != "rate_nominal_bps_hz" and not same:     # the point's worst cases and Monte Carlo mean are for another region
            value = lower = math.nan
        out.append({**r, "exclusion_radius_m": compared.jammer_irs_min_distance_m, "region_as_designed": same,
                    "far_field_certified": value, "far_field_certified_lower_bound": lower})
    return out


def row_code_hash() -> str:
    """sha256 of this module: it builds the cached rows (the comparison region's certified columns) and
    lies outside the design code's fingerprint, so its own hash is part of the cache key."""
    return hashlib.sha256(Path(__file__).read_bytes()).hexdigest()


def _channel_model_key(point_dir: Path, fingerprint: str, threshold: float) -> str:
    point_key = read_json(point_dir / KEY_FILE)["key"]
    blob = {"point": point_key, "code": fingerprint, "rows": row_code_hash(), "threshold": threshold}
    return hashlib.sha256(json.dumps(blob).encode()).hexdigest()


def _channel_model_job(point_dir: str, cache_file: str, key: str, threshold: float) -> list[dict]:
    rows = channel_model_point(point_dir, threshold)
    atomic.write_json(cache_file, {"key": key, "rows": rows})
    return rows


def channel_model_sweep(results_dir: str | Path, sweeps=CHANNEL_MODEL_SWEEPS, cache_dir: str | Path | None = None,
                        threshold: float = DIFFERENCE_THRESHOLD, workers: int | None = None, progress: bool = True) -> pd.DataFrame:
    """:func:`channel_model_point` of every finished IRS point of the given sweeps, one row per (point, rate).

    A point's rows are cached in ``cache_dir/<sweep>/<point>.json`` under a key made of the point's own
    key (its parameters, code and environment), the code fingerprint, this module's hash
    (:func:`row_code_hash`) and the threshold, and reused while all four are unchanged. Without an IRS the channel model changes nothing, so those points
    are left out. ``attrs`` of the table: computed and reused point counts. Columns: sweep, the point's summary columns (point, label, scheme, deployment, D_m,
    p_m, L), then those of :func:`channel_model_point`.
    """
    results = Path(results_dir)
    cache = Path(cache_dir) if cache_dir is not None else results / CHANNEL_MODEL_DIR
    fp = code_fingerprint()
    jobs, done, heads = [], {}, {}
    for sweep in sweeps:
        summary = read_summary(results / f"{sweep}.csv")
        ok = summary[(summary["status"] != "failed") & (summary["n_elements"] > 0)]
        for _, row in ok.iterrows():
            point_dir = results / sweep / row["point"]
            key = _channel_model_key(point_dir, fp, threshold)
            cache_file = cache / sweep / f"{row['point']}.json"
            heads[(sweep, row["point"])] = {"sweep": sweep, **{c: row[c] for c in CHANNEL_MODEL_COLUMNS[1:8]}}
            try:
                cached = json.loads(cache_file.read_text())
                if cached["key"] == key:
                    done[(sweep, row["point"])] = cached["rows"]
                    continue
            except (OSError, ValueError, KeyError, TypeError):
                pass
            jobs.append(((sweep, row["point"]), (str(point_dir), str(cache_file), key, threshold)))
    if jobs:
        ex, submit, result = make_executor(workers, None)
        try:
            futs = [(k, submit(_channel_model_job, *args)) for k, args in jobs]
            for k, fut in tqdm(futs, desc="spherical-wave evaluation", disable=not progress, leave=False):
                done[k] = result(fut)
        finally:
            close_executor(ex)
    for stale in cache.glob("*/*.json") if cache.is_dir() else []:      # points no longer in the sweeps
        if (stale.parent.name, stale.stem) not in heads:
            stale.unlink()
    table = pd.DataFrame([{**heads[k], **r} for k in heads for r in done[k]], columns=CHANNEL_MODEL_COLUMNS)
    table.attrs.update(computed=len(jobs), reused=len(heads) - len(jobs))
    return table


def channel_model_summary(table: pd.DataFrame) -> str:
    """A computed sentence: how many designs differ by more than the threshold, and the largest difference."""
    if table is None or table.empty:
        return "No design was evaluated under the spherical-wave channel."
    by_point = table.groupby(["sweep", "point"])
    flagged = by_point["spherical_differs"].any()
    worst = table.loc[table["spherical_relative_difference"].abs().idxmax()]
    excess, relative = search_excess(table)
    radii = ", ".join(f"{r:.2f}" for r in sorted(table["exclusion_radius_m"].unique()))
    n_same = int(by_point["region_as_designed"].all().sum())
    per_scheme = []
    for label, g in table.groupby("label", sort=True):
        f = g.groupby(["sweep", "point"])["spherical_differs"].any()
        per_scheme.append(f"{label}: {int(f.sum())} of {len(f)}")
    return (f"{int(flagged.sum())} of {len(flagged)} final designs have at least one of the four rates more than "
            f"{DIFFERENCE_THRESHOLD:.0%} apart under the spherical-wave channel ({'; '.join(per_scheme)}). The largest "
            f"difference is {worst['spherical_relative_difference']:+.1%} ({worst['rate']}, {worst['far_field']:.3f} -> "
            f"{worst['spherical']:.3f} bit/s/Hz) at {worst['sweep']}/{worst['point']}. Both models are evaluated by the "
            f"same sampled search on one admissible region, which keeps every jammer position at least r_min from every "
            f"element (exclusion radius {radii} m about the reference element; the designs' own region for "
            f"{n_same} of {len(flagged)} designs); on the far-field channel the search finds worst cases at most "
            f"{excess:.4f} bit/s/Hz ({relative:.1%} of the value) above the certified ones of those designs, so a flag on a "
            f"worst case within that margin of {DIFFERENCE_THRESHOLD:.0%} may come from the search rather than the model.")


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
            claims[a.name] = redecided_claims(read_summary(r / f"{a.reference}.csv"), read_summary(r / f"{a.sweep}.csv"), a)
    cascade = ABLATION_BY_NAME["cascade"]
    shift = None
    if pairs["cascade"] is not None and len(pairs["cascade"]):
        shift = trajectory_shift(r, pairs["cascade"], cascade.reference, cascade.sweep)
    cm = read_csv(r / CHANNEL_MODEL_CSV) if (r / CHANNEL_MODEL_CSV).is_file() else None
    return AblationResults(pairs, claims, shift, cm)


def _difference_lines(ax, pairs: pd.DataFrame, ablation: Ablation) -> None:
    """Per deployment, ablation minus reference along the axis, with the interval the true difference
    lies in (error bars from the lower bounds); filled marks where the verdict is certified."""
    for dep, g in pairs.groupby("deployment", sort=True):
        g = g.sort_values(ablation.axis)
        st = style(f"proposed@{dep}")
        low = (g["difference"] - g["difference_low"]).clip(lower=0.0)
        high = (g["difference_high"] - g["difference"]).clip(lower=0.0)
        ax.errorbar(g[ablation.axis], g["difference"], yerr=[low, high], color=st["color"], marker=st["marker"], markersize=4,
                    capsize=2, linewidth=1.2, markerfacecolor="none", label=f"{DEPLOYMENT_NAMES[dep]}")
        cert = g[g["verdict"] == HOLDS_CERTIFIED]
        ax.plot(cert[ablation.axis], cert["difference"], color=st["color"], marker=st["marker"], markersize=4, linestyle="none")
    ax.axhline(0.0, color="black", linewidth=0.8)


def plot_ablations(results_dir: str | Path, ab: AblationResults | None = None):
    """One figure, six panels: (a, b) max-min minus eq. (12) along p_m and L (D_m = 20); (c) non-robust
    minus robust along p_m, each with the interval the true difference lies in and filled marks where
    the comparison is certified; (d, e) the Fig. 2 trajectories under both cascade
    conventions at D_m = 0 and 20; (f) each final design's per-slot worst rate under the far-field
    against the spherical-wave channel (same sampled search), with the +-5 % band."""
    r = Path(results_dir)
    ab = ablations_from_results(r) if ab is None else ab
    fig, axes = plt.subplots(2, 3, figsize=(17.0, 10.0))
    for ax, name, tag in ((axes[0, 0], "maxmin_pm", "a"), (axes[0, 1], "maxmin_L", "b"), (axes[0, 2], "non_robust_pm", "c")):
        a, pairs = ABLATION_BY_NAME[name], ab.pairs.get(name)
        if pairs is None or pairs.empty:
            ax.text(0.5, 0.5, f"no results for {a.sweep}", ha="center", transform=ax.transAxes)
            ax.set_title(f"({tag}) {a.short}")
            continue
        _difference_lines(ax, pairs, a)
        xl = "jammer power p_m (dBm)" if a.axis == PM_AXIS else "number of IRS elements L"
        label_axis(ax, xl, "difference of the per-slot worst-case rates (bit/s/Hz)",
                   f"({tag}) {a.short}, D_m = {pairs['jammer_radius_m'].iloc[0]:g} m", legend_size=7)
    cascade = ABLATION_BY_NAME["cascade"]
    pairs = ab.pairs.get("cascade")
    for ax, radius, tag in ((axes[1, 0], 0.0, "d"), (axes[1, 1], 20.0, "e")):
        rows = pairs[np.isclose(pairs["jammer_radius_m"], radius)] if pairs is not None and len(pairs) else pd.DataFrame()
        system = None
        for _, p in rows.iterrows():
            st = style(f"proposed@{p['deployment']}")
            for sweep, pid, ls, name in ((cascade.reference, p["point_reference"], "-", cascade.reference_name),
                                         (cascade.sweep, p["point_ablation"], "--", cascade.ablation_name)):
                sol, _, system = read_point(r / sweep / pid)
                ax.plot(sol.q_m[:, 0], sol.q_m[:, 1], color=st["color"], linestyle=ls, linewidth=1.2,
                        label=f"{p['scheme']}, {name}")
        if system is not None:
            draw_scene(ax, system)
            ax.set_aspect("equal", adjustable="datalim")
            label_axis(ax, "x (m)", "y (m)", f"({tag}) trajectories, both cascade conventions, D_m = {radius:g} m",
                       legend_size=6, loc="upper left")
        else:
            ax.text(0.5, 0.5, f"no results for {cascade.sweep}", ha="center", transform=ax.transAxes)
    ax = axes[1, 2]
    cm = ab.channel_models
    if cm is not None and len(cm):
        w = cm[cm["rate"] == METRIC]
        for label, g in w.groupby("label", sort=True):
            st = style(label)
            flagged = g["spherical_differs"].astype(bool)
            ax.scatter(g.loc[~flagged, "far_field"], g.loc[~flagged, "spherical"], color=st["color"], marker=st["marker"], s=18,
                       label=f"{st['name']}, within 5 %")
            ax.scatter(g.loc[flagged, "far_field"], g.loc[flagged, "spherical"], facecolors="none", edgecolors=st["color"],
                       marker=st["marker"], s=30, label=f"{st['name']}, differs > 5 %")
        hi = float(max(w["far_field"].max(), w["spherical"].max())) * 1.05
        xs = np.array([0.0, hi])
        ax.plot(xs, xs, color="black", linewidth=0.8)
        ax.fill_between(xs, xs * (1 - DIFFERENCE_THRESHOLD), xs * (1 + DIFFERENCE_THRESHOLD), color="gray", alpha=0.2,
                        label="+-5 %")
        label_axis(ax, "far-field channel, sampled search (bit/s/Hz)", "spherical-wave channel, same search (bit/s/Hz)",
                   "(f) every final design (Figs. 2-4): per-slot worst rate", legend_size=6)
    else:
        ax.text(0.5, 0.5, f"no {CHANNEL_MODEL_CSV}", ha="center", transform=ax.transAxes)
    fig.tight_layout()
    return fig


def channel_model_points(table: pd.DataFrame) -> pd.DataFrame:
    """One row per design of :func:`channel_model_sweep`'s table: the per-slot worst rate under both
    models (sampled search) and its relative difference, the largest |relative difference| of the four
    rates, and the rates that differ by more than the threshold."""
    if table is None or table.empty:
        return pd.DataFrame()
    out = []
    for (sweep, point), g in table.groupby(["sweep", "point"], sort=False):
        w = g[g["rate"] == METRIC].iloc[0]
        out.append({"sweep": sweep, "point": point, "jammer_radius_m": w["jammer_radius_m"], "jammer_power_dbm": w["jammer_power_dbm"],
                    "n_elements": w["n_elements"], "worst_far_field": w["far_field"], "worst_spherical": w["spherical"],
                    "worst_relative_difference": w["spherical_relative_difference"],
                    "largest_relative_difference": float(g["spherical_relative_difference"].abs().max()),
                    "differs": ", ".join(SHORT_RATE.get(x, x) for x in g.loc[g["spherical_differs"].astype(bool), "rate"])})
    return pd.DataFrame(out)


def search_excess(table: pd.DataFrame) -> tuple[float, float]:
    """(bit/s/Hz, relative) largest amounts by which the sampled search's far-field worst case (per slot
    or static) lies above the certified one of the same design, absolute and relative to the certified
    value, over the designs whose comparison region is their own (the others have no certified value
    for it): how much a found worst case can overstate the true one here. Never below minus the
    certified bracket (the certified lower bound holds for every position)."""
    worst = table[table["rate"].isin(["rate_per_slot_worst_bps_hz", "rate_static_worst_bps_hz"])]
    if worst.empty:
        return math.nan, math.nan
    excess = worst["far_field"] - worst["far_field_certified"]
    return float(excess.max()), float((excess / worst["far_field_certified"].abs()).max())
