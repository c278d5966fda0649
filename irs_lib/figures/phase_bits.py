"""b-bit IRS phases (not in the paper): the evaluated rate versus the phase resolution b, one panel per D_m.

Per deployment, the design for the b-bit alphabet (``proposed`` with ``design.phase_bits``; solid, its
continuous design at the right end) and the continuous design's phases rounded to the alphabet
(``quantised``; dashed, open marks); w/o IRS, which has no phases, as a horizontal line. Below, each curve
minus its deployment's continuous design: what b-bit phases cost. A failed point is a red dashed vertical
line at its b.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from irs_lib.analysis.vocabulary import BITS_AXIS, METRIC, W
from irs_lib.figures.style import RATE_LABELS, label_axis, style

CONTINUOUS = "continuous"
FIGURE_NAMES = {label: {"name": name} for label, name in (
    ("proposed@irs_g", "IRS-G, designed for b bits"), ("proposed@irs_m", "IRS-M, designed for b bits"),
    ("quantised@irs_g", "IRS-G, continuous design rounded"), ("quantised@irs_m", "IRS-M, continuous design rounded"))}


def bits_positions(summary: pd.DataFrame) -> dict[float | None, float]:
    """x position of each phase resolution of the summary: b itself, continuous (None) one step after the
    largest b (or at 1 when there is none)."""
    bits = sorted({float(b) for b in summary[BITS_AXIS].dropna()}) if BITS_AXIS in summary else []
    return {**{b: b for b in bits}, None: (bits[-1] + 1.0) if bits else 1.0}


def _x(summary: pd.DataFrame, positions: dict) -> pd.Series:
    col = summary[BITS_AXIS].astype(float) if BITS_AXIS in summary else pd.Series(np.nan, index=summary.index)
    return col.map(lambda b: positions[None] if pd.isna(b) else positions[float(b)])


def _curves(rows: pd.DataFrame, x: pd.Series, metric: str):
    """(label, its style, x, values) per scheme label of rows, in x order (w/o IRS: x None)."""
    for label, grp in rows.groupby("label", sort=False):
        st = {**style(label), **FIGURE_NAMES.get(label, {})}
        if label == W:
            yield label, st, None, grp[metric].to_numpy()
            continue
        xs = x[grp.index].to_numpy()
        order = np.argsort(xs)
        yield label, st, xs[order], grp[metric].to_numpy()[order]


def _draw(ax, st: dict, xs, ys) -> None:
    rounded = st.get("markerfacecolor") == "none"
    ax.plot(xs, ys, color=st["color"], marker=st["marker"], linestyle=st["linestyle"],
            markerfacecolor=st.get("markerfacecolor", st["color"]), markersize=9 if rounded else 5,
            zorder=3 if rounded else 2, label=st["name"])


def rate_vs_bits(summary: pd.DataFrame, metric: str = METRIC):
    """The figure from the b-bit phases' sweep summary (column ``phase_bits``, empty for continuous phases):
    ``metric`` (a rate column, bit/s/Hz; by default the per-slot worst case) versus b, one column per D_m;
    below, each curve minus its deployment's continuous design (the loss of b-bit phases). Returns the Figure."""
    positions = bits_positions(summary)
    x = _x(summary, positions)
    radii = sorted(summary["jammer_radius_m"].unique())
    fig, axes = plt.subplots(2, len(radii), figsize=(6.0 * len(radii), 7.6), squeeze=False, sharex=True,
                             gridspec_kw={"height_ratios": [3, 2]})
    ticks = sorted(positions.values())
    names = {v: (CONTINUOUS if b is None else f"{b:g}") for b, v in positions.items()}
    for col, radius in enumerate(radii):
        top, low = axes[0][col], axes[1][col]
        here = summary["jammer_radius_m"] == radius
        rows = summary[here & (summary["status"] != "failed")]
        continuous = {lbl: v[-1] for lbl, _, xs, v in _curves(rows, x, metric)
                      if xs is not None and len(xs) and xs[-1] == positions[None]}
        for label, st, xs, ys in _curves(rows, x, metric):
            if xs is None:
                top.axhline(float(ys[0]), color=st["color"], linestyle=":", label=st["name"])
                continue
            _draw(top, st, xs, ys)
            ref = continuous.get(label.replace("quantised@", "proposed@"))
            if ref is not None:
                _draw(low, st, xs, ys - ref)
        for xf in x[here & (summary["status"] == "failed")]:
            for ax in (top, low):
                ax.axvline(xf, color="red", alpha=0.3, linestyle="--")
        low.axhline(0.0, color="black", linewidth=0.8)
        low.set_xticks(ticks, [names[t] for t in ticks])
        label_axis(top, None, RATE_LABELS.get(metric, metric), f"D_m = {radius:g} m", legend_size=7)
        label_axis(low, "phase resolution b (bits per IRS element)", "minus the continuous design (bit/s/Hz)",
                   f"D_m = {radius:g} m: loss of b-bit phases", legend_size=7)
        low.get_legend().remove()              # the same curves as above
    fig.tight_layout()
    return fig
