"""What robustness buys: the four evaluated rates of every scheme at D_m > 0, and how the worst
cases move with the minimum admissible jammer-IRS distance."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from irs_lib.analysis.vocabulary import SHORT_RATE
from irs_lib.figures.style import label_axis, style


def robustness_panels(summary: pd.DataFrame, min_distance: pd.DataFrame | None):
    """Left: the four evaluated rates per scheme (D_m > 0). Right: worst cases versus the admissible
    jammer-IRS distance."""

    fig, axes = plt.subplots(1, 2, figsize=(13.0, 4.6))
    ax = axes[0]
    rows = summary[summary["status"] != "failed"].reset_index(drop=True)
    metrics = list(SHORT_RATE)
    width = 0.8 / len(metrics)
    xs = np.arange(len(rows))
    for k, m in enumerate(metrics):
        ax.bar(xs + (k - (len(metrics) - 1) / 2) * width, rows[m], width, label=SHORT_RATE[m])
    ax.set_xticks(xs, [style(lbl)["name"] for lbl in rows["label"]], rotation=30, ha="right", fontsize=8)
    label_axis(ax, None, "evaluated rate (bit/s/Hz)",
               f"Four evaluated rates, D_m = {rows['jammer_radius_m'].iloc[0]:g} m" if len(rows) else "no results",
               legend_size=8, grid_axis="y")
    ax = axes[1]
    if min_distance is not None and len(min_distance):
        for label, grp in min_distance.groupby("label", sort=False):
            if not str(label).startswith(("proposed", "non_robust")):
                continue
            st = style(label)
            grp = grp.sort_values("min_irs_distance_m")
            # a deployment's two designs share its colour: the non-robust one (dashed) has open markers and a
            # dash-dotted static line, so that no two legend entries look alike
            dashed = st["linestyle"] != "-"
            face = "none" if dashed else st["color"]
            ax.plot(grp["min_irs_distance_m"], grp["rate_per_slot_worst_bps_hz"], color=st["color"],
                    marker=st["marker"], markerfacecolor=face, linestyle=st["linestyle"],
                    label=f"{st['name']}: per-slot worst")
            ax.plot(grp["min_irs_distance_m"], grp["rate_static_worst_bps_hz"], color=st["color"], marker=st["marker"],
                    markerfacecolor=face, linestyle="-." if dashed else ":", alpha=0.7,
                    label=f"{st['name']}: static worst")
        ax.set_xscale("log")
        ticks = sorted(min_distance["min_irs_distance_m"].unique())
        ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
        ax.minorticks_off()
    label_axis(ax, "minimum admissible jammer-IRS distance (m)", "evaluated worst-case rate (bit/s/Hz)",
               "How the worst case moves with the admissible region", handlelength=3.5)
    fig.tight_layout()
    return fig
