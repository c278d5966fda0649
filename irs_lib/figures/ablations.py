"""The ablations figure: the design ablations' differences along their axes, the Fig. 2
trajectories under both cascade conventions, and every final design under the far-field against the
spherical-wave channel (:mod:`irs_lib.analysis.ablations` computes the tables)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from irs_lib.analysis.ablations import (
    ABLATION_BY_NAME,
    CHANNEL_MODEL_CSV,
    Ablation,
    AblationResults,
    ablations_from_results,
)
from irs_lib.analysis.vocabulary import DEPLOYMENT_NAMES, DIFFERENCE_THRESHOLD, HOLDS_CERTIFIED, METRIC, PM_AXIS
from irs_lib.figures.style import draw_scene, label_axis, style
from irs_lib.io.results import read_point


def _difference_lines(ax, pairs: pd.DataFrame, ablation: Ablation) -> None:
    """Per deployment, ablation minus reference along the axis, with the interval the true difference
    lies in (error bars from the lower bounds); filled marks where the verdict is certified."""
    for dep, g in pairs.groupby("deployment", sort=True):
        g = g.sort_values(ablation.axis)
        st = style(f"proposed@{dep}")
        low = (g["difference"] - g["difference_low"]).clip(lower=0.0)
        high = (g["difference_high"] - g["difference"]).clip(lower=0.0)
        ax.errorbar(g[ablation.axis], g["difference"], yerr=[low, high], color=st["color"], marker=st["marker"],
                    markersize=4, capsize=2, linewidth=1.2, markerfacecolor="none", label=f"{DEPLOYMENT_NAMES[dep]}")
        cert = g[g["verdict"] == HOLDS_CERTIFIED]
        ax.plot(cert[ablation.axis], cert["difference"], color=st["color"], marker=st["marker"], markersize=4,
                linestyle="none")
    ax.axhline(0.0, color="black", linewidth=0.8)


def plot_ablations(results_dir: str | Path, ab: AblationResults | None = None):
    """One figure, six panels: (a, b) max-min minus eq. (12) along p_m and L (D_m = 20); (c) non-robust
    minus robust along p_m, each with the interval the true difference lies in and filled marks where
    the comparison is certified; (d, e) the Fig. 2 trajectories under both cascade
    conventions at D_m = 0 and 20; (f) each final design's per-slot worst rate under the far-field
    against the spherical-wave channel (both certified, on one region), with the +-5 % band."""
    r = Path(results_dir)
    ab = ablations_from_results(r) if ab is None else ab
    fig, axes = plt.subplots(2, 3, figsize=(17.0, 10.0))
    for ax, name, tag in ((axes[0, 0], "maxmin_pm", "a"), (axes[0, 1], "maxmin_L", "b"),
                          (axes[0, 2], "non_robust_pm", "c")):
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
        rows = (pairs[np.isclose(pairs["jammer_radius_m"], radius)] if pairs is not None and len(pairs)
                else pd.DataFrame())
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
            flagged = g["exact_differs"].astype(bool)
            ax.scatter(g.loc[~flagged, "far_field"], g.loc[~flagged, "exact"], color=st["color"],
                       marker=st["marker"], s=18, label=f"{st['name']}, within 5 %")
            ax.scatter(g.loc[flagged, "far_field"], g.loc[flagged, "exact"], facecolors="none",
                       edgecolors=st["color"], marker=st["marker"], s=30, label=f"{st['name']}, differs > 5 %")
        hi = float(max(w["far_field"].max(), w["exact"].max())) * 1.05
        xs = np.array([0.0, hi])
        ax.plot(xs, xs, color="black", linewidth=0.8)
        ax.fill_between(xs, xs * (1 - DIFFERENCE_THRESHOLD), xs * (1 + DIFFERENCE_THRESHOLD), color="gray", alpha=0.2,
                        label="+-5 %")
        label_axis(ax, "far-field channel, certified (bit/s/Hz)", "exact spherical-wave channel, certified (bit/s/Hz)",
                   "(f) every final design (Figs. 2-4): per-slot worst rate", legend_size=6)
    else:
        ax.text(0.5, 0.5, f"no {CHANNEL_MODEL_CSV}", ha="center", transform=ax.transAxes)
    fig.tight_layout()
    return fig

