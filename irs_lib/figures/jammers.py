"""K jammers (not in the paper): the certified rate with K = 1, 2, 3 jammers transmitting at once, one row per D_m.

Left, the headline: the certified per-slot worst-case rate versus K, IRS-G, IRS-M (the IRS next to the strongest
jammer) and w/o IRS. Right, the static worst case (one position per jammer for the whole flight) as its
certified bracket [lower bound, found value] per scheme, side by side at each K, each minus the scheme's
per-slot worst rate (what a jammer that adapts per slot gains over one that stays put; the brackets, a few
thousandths wide, would not show on the rates themselves): a filled mark where the evaluation converged
(``certify_converged``), an open one where the product-box search ran to its box budget (the bracket is still
valid, only wider than the tolerance). A failed point is a red dashed vertical line at its K.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from irs_lib.analysis.vocabulary import JAMMERS_AXIS, METRIC
from irs_lib.figures.style import RATE_LABELS, label_axis, style
from irs_lib.io.results import lower_bound_column

STATIC = "rate_static_worst_bps_hz"
CONVERGED = "certify_converged"
OFFSET = 0.12            # horizontal spacing of the schemes' static brackets at one K


def converged(summary: pd.DataFrame) -> pd.Series:
    """certify_converged of every row as a bool (a CSV gives True/False, or text where a failed point left it
    empty; missing: False)."""
    if CONVERGED not in summary:
        return pd.Series(False, index=summary.index)
    return summary[CONVERGED].map(lambda v: v is True or str(v).strip().lower() == "true")


def _draw_rates(ax, rows: pd.DataFrame, metric: str) -> None:
    for label, grp in rows.groupby("label", sort=False):
        st = style(label)
        grp = grp.sort_values(JAMMERS_AXIS)
        ax.plot(grp[JAMMERS_AXIS], grp[metric], color=st["color"], marker=st["marker"], linestyle=st["linestyle"],
                label=st["name"])


def _draw_static(ax, rows: pd.DataFrame) -> None:
    labels = list(dict.fromkeys(rows["label"]))
    ok = converged(rows)
    low = lower_bound_column(STATIC)
    for i, label in enumerate(labels):
        st = style(label)
        grp = rows[rows["label"] == label].sort_values(JAMMERS_AXIS)
        x = grp[JAMMERS_AXIS].astype(float).to_numpy() + (i - (len(labels) - 1) / 2) * OFFSET
        ref = grp[METRIC].to_numpy(float)
        hi, lo = grp[STATIC].to_numpy(float) - ref, grp[low].to_numpy(float) - ref
        ax.vlines(x, lo, hi, color=st["color"], linewidth=2.0)
        for xi, yi, done in zip(x, hi, ok[grp.index].to_numpy()):
            ax.plot(xi, yi, marker=st["marker"], color=st["color"], markersize=6, linestyle="none",
                    markerfacecolor=st["color"] if done else "white")
        ax.plot([], [], marker=st["marker"], color=st["color"], linewidth=2.0, label=st["name"])
    ax.plot([], [], marker="o", color="gray", markerfacecolor="white", linestyle="none",
            label="open: box budget reached (bracket valid)")


def rate_vs_jammers(summary: pd.DataFrame, metric: str = METRIC):
    """The figure from the K jammers' sweep summary (column ``n_jammers``): ``metric`` (a rate column, bit/s/Hz;
    by default the certified per-slot worst case) versus K, and the static worst case's certified bracket with
    its converged flag, one row per D_m. Returns the Figure."""
    radii = sorted(summary["jammer_radius_m"].unique())
    fig, axes = plt.subplots(len(radii), 2, figsize=(12.0, 4.4 * len(radii)), squeeze=False)
    ks = sorted({int(k) for k in summary[JAMMERS_AXIS]})
    for (left, right), radius in zip(axes, radii):
        here = summary["jammer_radius_m"] == radius
        rows = summary[here & (summary["status"] != "failed")]
        _draw_rates(left, rows, metric)
        _draw_static(right, rows)
        for k in summary.loc[here & (summary["status"] == "failed"), JAMMERS_AXIS]:
            for ax in (left, right):
                ax.axvline(float(k), color="red", alpha=0.3, linestyle="--")
        for ax in (left, right):
            ax.set_xticks(ks)
            ax.set_xlim(min(ks) - 0.5, max(ks) + 0.5)
        xlabel = "number of jammers K (the first K of scenario.jammers)"
        label_axis(left, xlabel, RATE_LABELS.get(metric, metric), f"D_m = {radius:g} m (jammer 0)", legend_size=8)
        label_axis(right, xlabel, "static minus per-slot worst-case rate (bit/s/Hz)",
                   f"D_m = {radius:g} m: static worst case, certified bracket", legend_size=7)
    fig.tight_layout()
    return fig


def static_table(summary: pd.DataFrame) -> pd.DataFrame:
    """The static worst case per point: its bracket (lower bound, found value), the bracket's width and the
    converged flag, by K and scheme label (the numbers the right panels draw, there minus the per-slot worst)."""
    low = lower_bound_column(STATIC)
    out = summary[["label", "jammer_radius_m", JAMMERS_AXIS, low, STATIC]].copy()
    out["width_bps_hz"] = out[STATIC] - out[low]
    out[CONVERGED] = converged(summary)
    return out.sort_values(["jammer_radius_m", "label", JAMMERS_AXIS]).reset_index(drop=True).round(
        {low: 4, STATIC: 4, "width_bps_hz": 4}).replace({np.nan: None})
