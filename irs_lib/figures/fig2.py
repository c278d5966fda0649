"""Fig. 2: the final (x, y) trajectories of every scheme, one panel per jammer radius D_m."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from irs_lib.figures.style import draw_scene, label_axis, style
from irs_lib.io.results import read_point


def trajectory_panels(summary: pd.DataFrame, results_dir: str | Path, radii=None):
    """Fig. 2: one (x, y) panel per jammer radius with every scheme's final trajectory."""

    radii = sorted(summary["jammer_radius_m"].unique()) if radii is None else radii
    fig, axes = plt.subplots(1, len(radii), figsize=(6.5 * len(radii), 5.0), squeeze=False)
    deployments = {}
    for _, r in summary.iterrows():
        if r["deployment"] and isinstance(r["deployment"], str):
            _, _, sys_ = read_point(Path(results_dir) / r["point"])
            deployments[r["deployment"]] = sys_.irs_m
    for ax, radius in zip(axes[0], radii):
        rows = summary[summary["jammer_radius_m"] == radius]
        system = None
        for k, (_, r) in enumerate(rows.iterrows()):
            if r["status"] == "failed":
                continue
            sol, _, system = read_point(Path(results_dir) / r["point"])
            st = style(r["label"])
            ax.plot(sol.q_m[:, 0], sol.q_m[:, 1], color=st["color"], linestyle=st["linestyle"], marker=st["marker"],
                    markersize=3, linewidth=1.3, label=st["name"])
            # where the UAV hovers (steps shorter than 1 m), with the number of such slots
            steps = np.linalg.norm(np.diff(sol.q_m, axis=0), axis=1)
            hover = sol.q_m[1:][steps < 1.0]
            if len(hover):
                centre = hover.mean(axis=0)
                ax.plot(centre[0], centre[1], marker="o", markersize=11, markerfacecolor="none", markeredgewidth=2,
                        color=st["color"], linestyle="none")
                ax.annotate(f"{st['name']} hovers {len(hover)} slots", centre[:2], textcoords="offset points",
                            xytext=(25, -20 - 11 * k), color=st["color"], fontsize=7,
                            arrowprops={"arrowstyle": "-", "color": st["color"], "lw": 0.5})
        if system is not None:
            draw_scene(ax, system, deployments)
        ax.set_aspect("equal", adjustable="datalim")
        label_axis(ax, "x (m)", "y (m)", f"({'ab'[list(radii).index(radius)]}) D_m = {radius:g} m", loc="upper left")
    fig.tight_layout()
    return fig
