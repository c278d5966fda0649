"""Shared plotting for the figure notebooks: styles, labels, loading, saving.

The notebooks only call these functions; every number they show comes from the sweep summaries
(``results/*.csv``) and the points' solution directories, which the evaluator wrote.
"""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.patches import Circle

from irs_lib.io import atomic
from irs_lib.pipeline.results import read_csv, read_point, read_summary

SCHEME_STYLE = {
    "proposed@irs_g": {"name": "IRS-G (proposed)", "color": "#1f77b4", "marker": "o"},
    "proposed@irs_m": {"name": "IRS-M (proposed)", "color": "#d62728", "marker": "s"},
    "no_irs": {"name": "w/o IRS", "color": "#2ca02c", "marker": "^"},
    "non_robust@irs_g": {"name": "IRS-G non-robust", "color": "#1f77b4", "marker": "o", "linestyle": "--"},
    "non_robust@irs_m": {"name": "IRS-M non-robust", "color": "#d62728", "marker": "s", "linestyle": "--"},
    "straight_line@irs_g": {"name": "IRS-G straight line", "color": "#9467bd", "marker": "v"},
    "random_phases@irs_g": {"name": "IRS-G random phases", "color": "#8c564b", "marker": "x"},
}

RATE_LABELS = {
    "rate_per_slot_worst_bps_hz": "per-slot worst-case rate (bit/s/Hz)",
    "rate_static_worst_bps_hz": "static worst-case rate (bit/s/Hz)",
    "rate_nominal_bps_hz": "rate, jammer at its nominal centre (bit/s/Hz)",
    "rate_mc_mean_bps_hz": "Monte Carlo mean rate (bit/s/Hz)",
    "rate_mc_p05_bps_hz": "Monte Carlo 5th-percentile rate (bit/s/Hz)",
    "rate_per_slot_worst_lower_bound_bps_hz": "certified lower bound, per-slot worst (bit/s/Hz)",
}
SHORT_RATE = {
    "rate_nominal_bps_hz": "nominal",
    "rate_per_slot_worst_bps_hz": "per-slot worst",
    "rate_static_worst_bps_hz": "static worst",
    "rate_mc_mean_bps_hz": "MC mean",
}


def style(label: str) -> dict:
    """Matplotlib keyword arguments (and a display name) of a sweep scheme label."""
    s = dict(SCHEME_STYLE.get(label, {"name": label, "color": "#444444", "marker": "."}))
    s.setdefault("linestyle", "-")
    return s


def load_summary(path: str | Path) -> pd.DataFrame:
    """A sweep's summary CSV (a damaged file is named with the command that rebuilds it)."""
    return read_summary(path)


def load_point(results_dir: str | Path, point_id: str):
    """(Solution, Params, System) of one point."""
    return read_point(Path(results_dir) / point_id)


def save_figure(fig, figures_dir: str | Path, name: str) -> list[Path]:
    """Save ``name``.png and ``name``.pdf under figures_dir (atomically, no timestamps)."""
    out = []
    for ext, meta in (("png", {"Software": None}), ("pdf", {"CreationDate": None, "Producer": None})):
        buf = io.BytesIO()
        fig.savefig(buf, format=ext, dpi=150, bbox_inches="tight", metadata=meta)
        out.append(atomic.write_bytes(Path(figures_dir) / f"{name}.{ext}", buf.getvalue()))
    return out


def label_axis(ax, xlabel: str | None, ylabel: str, title: str, legend_size: int = 7, grid_axis: str = "both", **legend) -> None:
    """The labels, title, grid and legend every panel carries."""
    if xlabel is not None:
        ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3, axis=grid_axis)
    ax.legend(fontsize=legend_size, **legend)


def draw_scene(ax, system, label_irs: dict[str, np.ndarray] | None = None) -> None:
    """GN, jammer centre with its uncertainty disc, start/end and IRS positions on an (x, y) axis."""

    ax.plot(*system.gn_m[:2], marker="*", color="#2ca02c", markersize=14, linestyle="none", label="GN")
    ax.plot(*system.jammer_center_m[:2], marker="X", color="black", markersize=10, linestyle="none", label="jammer (centre)")
    if system.jammer_radius_m > 0:
        ax.add_patch(Circle(system.jammer_center_m[:2], system.jammer_radius_m, color="black", alpha=0.12,
                            label=f"jammer uncertainty, D_m = {system.jammer_radius_m:g} m"))
    for name, pos in (label_irs or {}).items():
        ax.plot(pos[0], pos[1], marker="D", color=SCHEME_STYLE.get(f"proposed@{name}", {}).get("color", "gray"),
                markersize=8, linestyle="none", markeredgecolor="black", label=f"{name.upper().replace('_', '-')} position")
    ax.plot(*system.q_start_m[:2], marker="o", color="gray", linestyle="none")
    ax.plot(*system.q_end_m[:2], marker="o", color="gray", linestyle="none")
    ax.annotate("q0", system.q_start_m[:2], textcoords="offset points", xytext=(5, 5))
    ax.annotate("qN", system.q_end_m[:2], textcoords="offset points", xytext=(-18, 5))


def trajectory_panels(summary: pd.DataFrame, results_dir: str | Path, radii=None):
    """Fig. 2: one (x, y) panel per jammer radius with every scheme's final trajectory."""

    radii = sorted(summary["jammer_radius_m"].unique()) if radii is None else radii
    fig, axes = plt.subplots(1, len(radii), figsize=(6.5 * len(radii), 5.0), squeeze=False)
    deployments = {}
    for _, r in summary.iterrows():
        if r["deployment"] and isinstance(r["deployment"], str):
            _, _, sys_ = load_point(results_dir, r["point"])
            deployments[r["deployment"]] = sys_.irs_m
    for ax, radius in zip(axes[0], radii):
        rows = summary[summary["jammer_radius_m"] == radius]
        system = None
        for k, (_, r) in enumerate(rows.iterrows()):
            if r["status"] == "failed":
                continue
            sol, _, system = load_point(results_dir, r["point"])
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


def rate_panels(summary: pd.DataFrame, x: str, metric: str, xlabel: str, radii=None, logx: bool = False):
    """Figs. 3-4: rate (the metric named on the axis) versus x, one panel per jammer radius."""

    radii = sorted(summary["jammer_radius_m"].unique()) if radii is None else radii
    fig, axes = plt.subplots(1, len(radii), figsize=(6.0 * len(radii), 4.4), squeeze=False, sharey=True)
    for ax, radius in zip(axes[0], radii):
        rows = summary[(summary["jammer_radius_m"] == radius) & (summary["status"] != "failed")]
        for label, grp in rows.groupby("label", sort=False):
            st = style(label)
            grp = grp.sort_values(x)
            if label == "no_irs" and x == "n_elements":
                # w/o IRS does not depend on L: draw it as a horizontal reference
                ax.axhline(float(grp[metric].iloc[0]), color=st["color"], linestyle=":", label=st["name"])
                continue
            ax.plot(grp[x], grp[metric], color=st["color"], marker=st["marker"], linestyle=st["linestyle"], label=st["name"])
        failed = summary[(summary["jammer_radius_m"] == radius) & (summary["status"] == "failed")]
        for _, r in failed.iterrows():
            ax.axvline(r[x], color="red", alpha=0.3, linestyle="--")
        if logx:
            ax.set_xscale("log")
        label_axis(ax, xlabel, RATE_LABELS.get(metric, metric), f"D_m = {radius:g} m", legend_size=8)
    fig.tight_layout()
    return fig


def convergence_panel(summary: pd.DataFrame, results_dir: str | Path):
    """The evaluated objective after each Algorithm-2 iteration for every point of a sweep."""

    fig, ax = plt.subplots(figsize=(7.0, 4.4))
    for _, r in summary.iterrows():
        path = Path(results_dir) / r["point"] / "history.csv"
        if r["status"] == "failed" or not path.is_file():
            continue
        h = read_csv(path)
        st = style(r["label"])
        ax.plot(h["iteration"], h["best_objective_bps_hz"], color=st["color"], marker=st["marker"],
                linestyle="-" if r["jammer_radius_m"] == 0 else "--", label=f"{st['name']}, D_m = {r['jammer_radius_m']:g} m")
        rej = h[~h["accepted"].astype(bool)]
        ax.plot(rej["iteration"], rej["objective_bps_hz"], color=st["color"], marker="x", linestyle="none", alpha=0.6)
    label_axis(ax, "Algorithm 2 iteration", "evaluated per-slot worst-case rate (bit/s/Hz)",
               "Convergence (line: accepted iterate; x: rejected candidate)")
    fig.tight_layout()
    return fig


def robustness_panels(summary: pd.DataFrame, min_distance: pd.DataFrame | None):
    """Left: the four evaluated rates per scheme (D_m > 0). Right: worst cases versus the admissible jammer-IRS distance."""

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
            ax.plot(grp["min_irs_distance_m"], grp["rate_per_slot_worst_bps_hz"], color=st["color"], marker=st["marker"],
                    linestyle=st["linestyle"], label=f"{st['name']}: per-slot worst")
            ax.plot(grp["min_irs_distance_m"], grp["rate_static_worst_bps_hz"], color=st["color"], marker=st["marker"],
                    linestyle=":", alpha=0.7, label=f"{st['name']}: static worst")
        ax.set_xscale("log")
        ticks = sorted(min_distance["min_irs_distance_m"].unique())
        ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
        ax.minorticks_off()
    label_axis(ax, "minimum admissible jammer-IRS distance (m)", "evaluated worst-case rate (bit/s/Hz)",
               "How the worst case moves with the admissible region")
    fig.tight_layout()
    return fig
