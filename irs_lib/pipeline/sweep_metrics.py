"""A sweep's metrics file for DVC's own views (``dvc metrics show/diff``, ``dvc exp show``).

``python -m irs_lib sweep ... --metrics results/fig3.metrics.json`` writes, beside the summary CSV,
one small JSON file that ``dvc.yaml`` declares as the stage's ``metrics:``. Its nested keys flatten
(DVC joins them with dots) to one readable name per number:

- ``<label>.D<D_m>[.pm<p_m>][.L<L>].<metric>``: for every point, the certified evaluator's rates in
  bit/s/Hz (:data:`POINT_METRICS`: the per-slot worst case and its certified lower bound, the static
  worst case and its lower bound, the nominal rate, and the two bracket widths), e.g.
  ``proposed@irs_g.D20.pm30.rate_per_slot_worst_bps_hz``. The point is named by the axes the sweep
  varies: D_m (m) always, p_m (dBm) when ``sweep.jammer_power_dbm`` is given, L (the element count,
  0 without IRS) when ``sweep.irs_elements`` is given, the phase bits (``b3``, ``bc`` for continuous; none
  without IRS) when ``sweep.phase_bits`` is given, the number of jammers (``K2``) when ``sweep.n_jammers`` is
  given. A failed point has ``status: failed`` instead.
- ``claims.<id>``: the verdict (:data:`irs_lib.analysis.vocabulary.VERDICTS`) of every claim of the paper
  that this sweep alone decides, computed by :mod:`irs_lib.analysis.claims` (Fig. 2: 2a-2f, Fig. 3:
  3a-3e, Fig. 4: 4a-4d, the same on the exact channel's exact_fig2-4, and the b-bit phases' Ba-Bb and the
  K jammers' Ja-Jb, not the paper's; :data:`CLAIMS_BY_SWEEP`); absent for a sweep that decides none alone.

The numbers are those of the summary CSV (read back with :func:`irs_lib.io.results.read_summary`, the
reader every notebook uses), so the metrics and the figures never disagree. The file is written
atomically and byte-stable (:mod:`irs_lib.io.atomic`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import pandas as pd

from irs_lib.analysis.claims import (
    Claim,
    fig2_claims,
    fig2_stats,
    fig3_claims,
    fig4_claims,
    jammers_claims,
    phase_bits_claims,
)
from irs_lib.config.schema import Params
from irs_lib.core.errors import ConfigError
from irs_lib.io import atomic
from irs_lib.io.results import read_summary
from irs_lib.pipeline.sweeps import bits_id, jammers_id

POINT_METRICS = (
    "rate_per_slot_worst_bps_hz",
    "rate_per_slot_worst_lower_bound_bps_hz",
    "rate_static_worst_bps_hz",
    "rate_static_worst_lower_bound_bps_hz",
    "rate_nominal_bps_hz",
    "per_slot_bracket_width_bps_hz",
    "static_bracket_width_bps_hz",
)
"""The per-point numbers of the metrics file (bit/s/Hz; metrics.json's names, README "The solution format")."""

CLAIMS_KEY = "claims"

CLAIMS_BY_SWEEP: dict[str, Callable[[pd.DataFrame, Path], list[Claim]]] = {
    # sweep name -> (summary, folder of its points) -> the claims that sweep alone decides
    "fig2": lambda summary, points: fig2_claims(fig2_stats(summary, points)),
    "fig3": lambda summary, points: fig3_claims(summary),
    "fig4": lambda summary, points: fig4_claims(summary),
    "phase_bits": lambda summary, points: phase_bits_claims(summary),
    "jammers": lambda summary, points: jammers_claims(summary),
    # the same claims on the exact channel (params/exact_fig*.yaml)
    "exact_fig2": lambda summary, points: fig2_claims(fig2_stats(summary, points)),
    "exact_fig3": lambda summary, points: fig3_claims(summary),
    "exact_fig4": lambda summary, points: fig4_claims(summary),
}


def _number(x: float) -> str:
    """An axis value as a key part: ``30``, ``-60``, ``2p5`` (a dot would read as a level of the key)."""
    return f"{float(x):g}".replace(".", "p")


def point_keys(params: Params, row: pd.Series) -> tuple[str, ...]:
    """The nested keys of one summary row: (label, D<D_m>[, pm<p_m>][, L<L>][, b<bits>][, K<K>]), by the axes the
    sweep varies (no bits level without IRS: no phases)."""
    keys = [str(row["label"]), f"D{_number(row['jammer_radius_m'])}"]
    if params.sweep.jammer_power_dbm:
        keys.append(f"pm{_number(row['jammer_power_dbm'])}")
    if params.sweep.irs_elements:
        keys.append(f"L{int(row['n_elements'])}")
    if params.sweep.phase_bits and row["scheme"] != "no_irs":
        keys.append(bits_id(None if pd.isna(row["phase_bits"]) else row["phase_bits"]))
    if params.sweep.n_jammers:
        keys.append(jammers_id(row["n_jammers"]))
    return tuple(keys)


def _point_values(row: pd.Series) -> dict:
    if row.get("status") == "failed":
        return {"status": "failed"}
    out = {}
    for name in POINT_METRICS:
        v = row.get(name, math.nan)
        out[name] = None if pd.isna(v) else float(v)
    return out


def sweep_metrics(params: Params, summary: pd.DataFrame, points_dir: str | Path) -> dict:
    """The metrics file's content (see the module docstring) from a sweep's summary (one row per point,
    :func:`irs_lib.io.results.read_summary`) and the folder of its points (read for Fig. 2's trajectories)."""
    if params.sweep is None:
        raise ConfigError(f"{params.name}: the parameter file has no sweep section")
    out: dict = {}
    for _, row in summary.iterrows():
        *parents, leaf = point_keys(params, row)
        level = out
        for k in parents:
            level = level.setdefault(k, {})
        if leaf in level:
            raise ConfigError(f"{params.name}: two points of the sweep share the metrics key "
                              f"{'.'.join((*parents, leaf))} (point {row['point']})")
        level[leaf] = _point_values(row)
    decide = CLAIMS_BY_SWEEP.get(params.name)
    if decide is not None:
        out[CLAIMS_KEY] = {c.claim_id: c.verdict for c in decide(summary, Path(points_dir))}
    return out


def write_sweep_metrics(path: str | Path, params: Params, summary_csv: str | Path, points_dir: str | Path) -> Path:
    """Write :func:`sweep_metrics` of the summary CSV ``summary_csv`` to ``path`` (atomically, canonical JSON)."""
    return atomic.write_json(path, sweep_metrics(params, read_summary(summary_csv), points_dir))
