"""The claims-map figure: every claim of the paper (rows, one per claim and D_m) at every regime
point (columns, one panel per axis: p_m, L), each cell coloured by the claim's verdict there
(:mod:`irs_lib.analysis.claims_map` computes the verdicts); one row of panels per IRS channel model."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pandas as pd
from matplotlib.patches import Patch

from irs_lib.analysis.claims import MODEL_NAMES
from irs_lib.analysis.claims_map import MODEL_COLUMN, by_model, point_verdicts
from irs_lib.analysis.vocabulary import AXIS_SYMBOL, L_AXIS, PM_AXIS, VERDICT_COLOR


def _row_label(claim: str, radius: float) -> str:
    return f"{claim} (D_m 0 vs 20)" if pd.isna(radius) else f"{claim} (D_m = {radius:g})"


def plot_claims_map(cmap: pd.DataFrame):
    """One figure: claims (rows, one per claim and D_m) x regime points (columns, one panel per axis:
    p_m, L), each cell coloured by the verdict; a black dot marks a verdict the certified bracket
    decides (column ``certified`` True), a hollow one a verdict that rests on the found values only
    (False). A map with a ``channel_model`` column (:func:`irs_lib.analysis.claims_map.claims_maps_by_model`)
    gets one row of panels per model (far field above, exact below), the same claims on the same rows.
    Returns the matplotlib Figure."""
    maps = by_model(cmap)
    pts_by_model = {m: point_verdicts(c) for m, c in maps.items()}
    every = pd.concat(list(pts_by_model.values()), ignore_index=True)
    axes_present = [a for a in (PM_AXIS, L_AXIS) if (every["regime_axis"] == a).any()] or [PM_AXIS]
    # the row labels and columns of each axis, the union over the models (a claim on the same row in every panel)
    labels = {a: list(dict.fromkeys(_row_label(c, r) for c, r in zip(every.loc[every["regime_axis"] == a, "claim"],
                                                                     every.loc[every["regime_axis"] == a,
                                                                               "jammer_radius_m"])))
              for a in axes_present}
    columns = {a: sorted(every.loc[every["regime_axis"] == a, "regime_value"].unique()) for a in axes_present}
    n_rows = max(max(1, len(v)) for v in labels.values())
    n_models = len(pts_by_model)
    height = n_models * (0.38 * n_rows + 1.0) + 0.6
    fig, axs = plt.subplots(n_models, len(axes_present), figsize=(5.5 * len(axes_present), height),
                            squeeze=False, gridspec_kw={"width_ratios": [max(1, len(columns[a]))
                                                                         for a in axes_present]})
    for k, (model, pts) in enumerate(pts_by_model.items()):
        for ax, axis in zip(axs[k], axes_present):
            p = pts[pts["regime_axis"] == axis]
            xs, rows = columns[axis], labels[axis]
            for _, row in p.iterrows():
                i, j = rows.index(_row_label(row["claim"], row["jammer_radius_m"])), xs.index(row["regime_value"])
                ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1,
                                           facecolor=VERDICT_COLOR.get(row["verdict"], "#ffffff"),
                                           edgecolor="white", linewidth=1.5))
                if not pd.isna(row["certified"]):
                    ax.plot(j, i, "o", markersize=4, color="black",
                            markerfacecolor="black" if bool(row["certified"]) else "none")
            ax.set_xlim(-0.5, max(len(xs), 1) - 0.5)
            ax.set_ylim(n_rows - 0.5, -0.5)          # the same cell height in every panel
            ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs])
            ax.set_yticks(range(len(rows)), rows, fontsize=8)
            sym, unit = AXIS_SYMBOL[axis]
            ax.set_xlabel(f"{sym} ({unit})" if unit else sym)
            if n_models > 1 or MODEL_COLUMN in cmap:
                ax.set_title(f"{MODEL_NAMES.get(model, model)} channel", fontsize=9)
            ax.tick_params(length=0)
            for side in ax.spines.values():
                side.set_visible(False)
    handles = [Patch(facecolor=c, label=v) for v, c in VERDICT_COLOR.items()]
    handles += [plt.Line2D([], [], marker="o", color="black", linestyle="", markersize=4,
                           label="decided by the certified bracket"),
                plt.Line2D([], [], marker="o", color="black", markerfacecolor="none", linestyle="", markersize=4,
                           label="found values only")]
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=7, frameon=False, bbox_to_anchor=(0.5, 0.0))
    fig.suptitle("The paper's claims at every sweep point" + (", under each channel model" if n_models > 1 else ""))
    fig.tight_layout(rect=(0, min(0.08, 0.55 / height), 1, 1))     # room for the legend's two lines
    return fig
