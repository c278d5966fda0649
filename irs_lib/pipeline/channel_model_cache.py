"""The channel-model cache: every final design of the figure sweeps re-evaluated under the exact spherical-
wave channel, without recomputing it, with per-point reuse like the sweeps (docs/ablations.md).

:func:`channel_model_point` compares the four rates of one saved design under both channel models by the
certified evaluator, each model under its own bound (:mod:`irs_lib.evaluation.channel_models`), beside
the point's own certified far-field rates, and flags differences above 5 %; :func:`channel_model_sweep`
does so for every IRS point of the sweeps and caches each point's rows under a key that changes with the
point, the design code and the code that builds the rows (:func:`row_code_hash`). The summaries of its
table are in :mod:`irs_lib.analysis.ablations`.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import pandas as pd
from tqdm.auto import tqdm

from irs_lib.evaluation.channel_models import (
    DIFFERENCE_THRESHOLD,
    compare_rates,
    comparison_system,
    evaluate_channel_models,
)
from irs_lib.io import atomic
from irs_lib.io.results import lower_bound_column, read_json, read_point, read_summary
from irs_lib.io.solution import CONFIG_FILE, METRICS_FILE
from irs_lib.model.jammer import same_admissible_region
from irs_lib.pipeline.cost import expected_cost
from irs_lib.pipeline.reuse import KEY_FILE, PACKAGE_DIR, close_executor, code_fingerprint, make_executor

CHANNEL_MODEL_SWEEPS = ("fig2", "fig3", "fig4")      # every final design of the figures
CHANNEL_MODEL_DIR = "channel_models"                 # the cache, under the results folder
CHANNEL_MODEL_COLUMNS = ["sweep", "point", "label", "scheme", "deployment", "jammer_radius_m", "jammer_power_dbm",
                         "n_elements", "rate", "far_field", "exact", "exact_relative_difference",
                         "exact_differs", "exclusion_radius_m", "region_as_designed", "far_field_certified",
                         "far_field_certified_lower_bound"]
# The code behind the cached rows that code_fingerprint() leaves out (relative to the package): this module
# and the modules it imports, directly or not, outside the fingerprint (tests/pipeline checks the list
# against the imports). Plotting and prose are not in it: editing them reuses every cached point.
ROW_CODE = ("pipeline/channel_model_cache.py", "pipeline/cost.py", "pipeline/reuse.py", "io/results.py")


def _rate_bounds(metrics: dict) -> dict[str, tuple[float, float]]:
    """The point's certified far-field rates (found, certified lower bound) by rate name."""
    out = {}
    for name in ("rate_nominal_bps_hz", "rate_per_slot_worst_bps_hz", "rate_static_worst_bps_hz",
                 "rate_mc_mean_bps_hz"):
        lb = metrics.get(lower_bound_column(name))
        value = metrics.get(name, math.nan)
        exact = name in ("rate_nominal_bps_hz", "rate_mc_mean_bps_hz")       # no search: the value itself
        out[name] = (value, value if exact else (math.nan if lb is None else lb))
    return out


def channel_model_point(point_dir: str | Path, threshold: float = DIFFERENCE_THRESHOLD) -> list[dict]:
    """The four rates of one saved design under both channel models, one row per rate.

    Columns: rate, far_field and exact (certified on one region, bit/s/Hz), exact_relative_difference
    ((exact - far_field) / |far_field|), exact_differs (above ``threshold``), exclusion_radius_m
    (the comparison region's, :func:`~irs_lib.evaluation.channel_models.comparison_system`),
    region_as_designed (whether that region is the point's own), and the point's certified far-field
    value and lower bound (``far_field_certified``, ``far_field_certified_lower_bound``: on the point's own
    region the comparison's far-field worst case agrees with it within the brackets; NaN, except for the
    nominal rate, where the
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
        if r["rate"] != "rate_nominal_bps_hz" and not same:
            value = lower = math.nan        # the point's worst cases and Monte Carlo mean are for another region
        out.append({**r, "exclusion_radius_m": compared.jammer_irs_min_distance_m, "region_as_designed": same,
                    "far_field_certified": value, "far_field_certified_lower_bound": lower})
    return out


def row_code_hash() -> str:
    """sha256 over the relative path and source of each module of :data:`ROW_CODE`: the code that builds
    the cached rows and lies outside the design code's fingerprint, so its hash is part of the cache key."""
    h = hashlib.sha256()
    for rel in ROW_CODE:
        h.update(rel.encode())
        h.update((PACKAGE_DIR / rel).read_bytes())
    return h.hexdigest()


def _channel_model_key(point_dir: Path, fingerprint: str, threshold: float) -> str:
    point_key = read_json(point_dir / KEY_FILE)["key"]
    blob = {"point": point_key, "code": fingerprint, "rows": row_code_hash(), "threshold": threshold}
    return hashlib.sha256(json.dumps(blob).encode()).hexdigest()


def _channel_model_job(point_dir: str, cache_file: str, key: str, threshold: float) -> list[dict]:
    rows = channel_model_point(point_dir, threshold)
    atomic.write_json(cache_file, {"key": key, "rows": rows})
    return rows


def channel_model_sweep(results_dir: str | Path, sweeps=CHANNEL_MODEL_SWEEPS, cache_dir: str | Path | None = None,
                        threshold: float = DIFFERENCE_THRESHOLD, workers: int | None = None,
                        progress: bool = True) -> pd.DataFrame:
    """:func:`channel_model_point` of every finished IRS point of the given sweeps, one row per (point, rate).

    A point's rows are cached in ``cache_dir/<sweep>/<point>.json`` under a key made of the point's own
    key (its parameters, code and environment), the code fingerprint, the hash of the code that builds
    the rows (:func:`row_code_hash`) and the threshold, and reused while all four are unchanged. Without
    an IRS the channel model changes nothing, so those points are left out. ``attrs`` of the table:
    computed and reused point counts. Columns: sweep, the point's summary columns (point, label, scheme,
    deployment, D_m, p_m, L), then those of :func:`channel_model_point`.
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
    if jobs:       # the longest first (a stable sort: equal costs keep the sweeps' order)
        jobs.sort(key=lambda job: -expected_cost(read_json(Path(job[1][0]) / CONFIG_FILE)["params"]))
        ex, submit, result = make_executor(workers, None)
        try:
            futs = [(k, submit(_channel_model_job, *args)) for k, args in jobs]
            for k, fut in tqdm(futs, desc="exact-channel evaluation", disable=not progress, leave=False):
                done[k] = result(fut)
        finally:
            close_executor(ex)
    for stale in cache.glob("*/*.json") if cache.is_dir() else []:      # points no longer in the sweeps
        if (stale.parent.name, stale.stem) not in heads:
            stale.unlink()
    table = pd.DataFrame([{**heads[k], **r} for k in heads for r in done[k]], columns=CHANNEL_MODEL_COLUMNS)
    table.attrs.update(computed=len(jobs), reused=len(heads) - len(jobs))
    return table
