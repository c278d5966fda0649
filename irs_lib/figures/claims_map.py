"""The claims-map figure: every claim of the paper (rows, one per claim and D_m) at every regime
point (columns, one panel per axis: p_m, L), each cell coloured by the claim's verdict there
(:mod:`irs_lib.analysis.claims_map` computes the verdicts)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pandas as pd
from matplotlib.patches import Patch

from irs_lib.analysis.claims_map import point_verdicts
from irs_lib.analysis.vocabulary import AXIS_SYMBOL, L_AXIS, PM_AXIS, VERDICT_COLOR


def _row_label(claim: str, radius: float) -> str:
    return f"{claim} (D_m 0 vs 20)" if pd.isna(radius) else f"{claim} (D_m = {radius:g})"


def plot_claims_map(cmap: pd.DataFrame):
    """One figure: claims (rows, one per claim and D_m) x regime points (columns, one panel per axis:
    p_m, L), each cell coloured by the verdict; a black dot marks a verdict the certified bracket
    decides (column ``certified`` True), a hollow one a verdict that rests on the found values only
    (False). Returns the matplotlib Figure."""
    pts = point_verdicts(cmap)
    axes_present = [a for a in (PM_AXIS, L_AXIS) if (pts["regime_axis"] == a).any()] or [PM_AXIS]
    panels = {a: pts[pts["regime_axis"] == a] for a in axes_present}
    n_rows = max(max(1, len({_row_label(c, r) for c, r in zip(p["claim"], p["jammer_radius_m"])}))
                 for p in panels.values())
    fig, axs = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 0.38 * n_rows + 1.6), squeeze=False,
                            gridspec_kw={"width_ratios": [max(1, p["regime_value"].nunique())
                                                          for p in panels.values()]})
    for ax, (axis, p) in zip(axs[0], panels.items()):
        labels = list(dict.fromkeys(_row_label(c, r) for c, r in zip(p["claim"], p["jammer_radius_m"])))
        xs = sorted(p["regime_value"].unique())
        for _, row in p.iterrows():
            i, j = labels.index(_row_label(row["claim"], row["jammer_radius_m"])), xs.index(row["regime_value"])
            ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, facecolor=VERDICT_COLOR.get(row["verdict"], "#ffffff"),
                                       edgecolor="white", linewidth=1.5))
            if not pd.isna(row["certified"]):
                ax.plot(j, i, "o", markersize=4, color="black",
                        markerfacecolor="black" if bool(row["certified"]) else "none")
        ax.set_xlim(-0.5, len(xs) - 0.5)
        ax.set_ylim(n_rows - 0.5, -0.5)          # the same cell height in every panel
        ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs])
        ax.set_yticks(range(len(labels)), labels, fontsize=8)
        sym, unit = AXIS_SYMBOL[axis]
        ax.set_xlabel(f"{sym} ({unit})" if unit else sym)
        ax.tick_params(length=0)
        for side in ax.spines.values():
            side.set_visible(False)
    handles = [Patch(facecolor=c, label=v) for v, c in VERDICT_COLOR.items()]
    handles += [plt.Line2D([], [], marker="o", color="black", linestyle="", markersize=4,
                           label="decided by the certified bracket"),
                plt.Line2D([], [], marker="o", color="black", markerfacecolor="none", linestyle="", markersize=4,
                           label="found values only")]
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=7, frameon=False, bbox_to_anchor=(0.5, -0.02))
    fig.suptitle("The paper's claims at every sweep point")
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    return fig
