"""Fig. 2: the final (x, y) trajectories of every scheme, one panel per jammer radius D_m (and, with the
exact-channel sweep, one row of panels per IRS channel model: far field above, exact below)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from irs_lib.figures.style import draw_scene, label_axis, style
from irs_lib.io.results import read_point


def _draw_trajectories(ax, rows: pd.DataFrame, results_dir: Path, deployments: dict) -> None:
    """Every finished point of ``rows`` (one D_m) as its (x, y) trajectory, with where it hovers, and the scene."""
    system = None
    for k, (_, r) in enumerate(rows.iterrows()):
        if r["status"] == "failed":
            continue
        sol, _, system = read_point(results_dir / r["point"])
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
            # the labels in one column of the panel (offsets from the hover points overlapped where they lie close)
            ax.annotate(f"{st['name']} hovers {len(hover)} slots", centre[:2], textcoords="axes fraction",
                        xytext=(0.56, 0.58 - 0.05 * k), color=st["color"], fontsize=7,
                        arrowprops={"arrowstyle": "-", "color": st["color"], "lw": 0.5})
    if system is not None:
        draw_scene(ax, system, deployments)
    ax.set_aspect("equal", adjustable="datalim")


def trajectory_panels(summary: pd.DataFrame, results_dir: str | Path, radii=None,
                      exact_summary: pd.DataFrame | None = None, exact_results_dir: str | Path | None = None):
    """Fig. 2: one (x, y) panel per jammer radius with every scheme's final trajectory. With ``exact_summary``
    and ``exact_results_dir`` (the same sweep on the exact spherical-wave channel, ``results/exact_fig2``) a
    second row of panels draws its trajectories, the same radii in the same columns."""

    radii = sorted(summary["jammer_radius_m"].unique()) if radii is None else radii
    models = [("far field", summary, Path(results_dir))]
    if exact_summary is not None:
        if exact_results_dir is None:
            raise ValueError("trajectory_panels: exact_summary needs exact_results_dir (its points' folder)")
        models.append(("exact channel", exact_summary, Path(exact_results_dir)))
    fig, axes = plt.subplots(len(models), len(radii), figsize=(6.5 * len(radii), 5.0 * len(models)), squeeze=False)
    deployments = {}
    for _, r in summary.iterrows():
        if r["deployment"] and isinstance(r["deployment"], str):
            _, _, sys_ = read_point(Path(results_dir) / r["point"])
            deployments[r["deployment"]] = sys_.irs_m
    letters = "abcdefgh"
    for i, (model, table, folder) in enumerate(models):
        for j, radius in enumerate(radii):
            ax = axes[i][j]
            _draw_trajectories(ax, table[table["jammer_radius_m"] == radius], folder, deployments)
            title = f"({letters[i * len(radii) + j]}) D_m = {radius:g} m" + (f", {model}" if len(models) > 1 else "")
            label_axis(ax, "x (m)", "y (m)", title, loc="upper left")
    fig.tight_layout()
    return fig
