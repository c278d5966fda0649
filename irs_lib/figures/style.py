"""What every figure shares: the schemes' styles, the rate labels, the panel labelling, the scene
(GN, jammer, IRS) of a trajectory plot, the rate-versus-axis panels of Figs. 3 and 4 (and of the b-bit
phases), and saving.

The figure modules (:mod:`irs_lib.figures.fig2` ... :mod:`irs_lib.figures.ablations`) only draw;
every number they show comes from the sweep summaries (``results/*.csv``) and the points' solution
directories, which the evaluator wrote, read through :mod:`irs_lib.io.results`.
"""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.patches import Circle

from irs_lib.analysis.vocabulary import G, M, W
from irs_lib.io import atomic

SCHEME_STYLE = {
    G: {"name": "IRS-G (proposed)", "color": "#1f77b4", "marker": "o"},
    M: {"name": "IRS-M (proposed)", "color": "#d62728", "marker": "s"},
    W: {"name": "w/o IRS", "color": "#2ca02c", "marker": "^"},
    "non_robust@irs_g": {"name": "IRS-G non-robust", "color": "#1f77b4", "marker": "o", "linestyle": "--"},
    "non_robust@irs_m": {"name": "IRS-M non-robust", "color": "#d62728", "marker": "s", "linestyle": "--"},
    "straight_line@irs_g": {"name": "IRS-G straight line", "color": "#9467bd", "marker": "v"},
    "random_phases@irs_g": {"name": "IRS-G random phases", "color": "#8c564b", "marker": "x"},
    "quantised@irs_g": {"name": "IRS-G continuous design, rounded", "color": "#1f77b4", "marker": "o",
                        "linestyle": "--", "markerfacecolor": "none"},
    "quantised@irs_m": {"name": "IRS-M continuous design, rounded", "color": "#d62728", "marker": "s",
                        "linestyle": "--", "markerfacecolor": "none"},
}

RATE_LABELS = {
    "rate_per_slot_worst_bps_hz": "per-slot worst-case rate (bit/s/Hz)",
    "rate_static_worst_bps_hz": "static worst-case rate (bit/s/Hz)",
    "rate_nominal_bps_hz": "rate, jammer at its nominal centre (bit/s/Hz)",
    "rate_mc_mean_bps_hz": "Monte Carlo mean rate (bit/s/Hz)",
    "rate_mc_p05_bps_hz": "Monte Carlo 5th-percentile rate (bit/s/Hz)",
    "rate_per_slot_worst_lower_bound_bps_hz": "certified lower bound, per-slot worst (bit/s/Hz)",
}


def style(label: str) -> dict:
    """Matplotlib keyword arguments (and a display name) of a sweep scheme label."""
    s = dict(SCHEME_STYLE.get(label, {"name": label, "color": "#444444", "marker": "."}))
    s.setdefault("linestyle", "-")
    return s


def save_figure(fig, figures_dir: str | Path, name: str) -> list[Path]:
    """Save ``name``.png, ``name``.pdf and ``name``.svg under figures_dir (atomically, no timestamps).

    The SVG (vector, text as paths, so it shows the same without the fonts) is what the report embeds;
    its element ids are hashed with a fixed salt (the figure's name) instead of a random one, so the
    same figure gives the same bytes.
    """
    out = []
    for ext, meta in (("png", {"Software": None}), ("pdf", {"CreationDate": None, "Producer": None}),
                      ("svg", {"Date": None})):
        buf = io.BytesIO()
        with plt.rc_context({"svg.hashsalt": name, "svg.fonttype": "path"}):
            fig.savefig(buf, format=ext, dpi=150, bbox_inches="tight", metadata=meta)
        out.append(atomic.write_bytes(Path(figures_dir) / f"{name}.{ext}", buf.getvalue()))
    return out


def label_axis(ax, xlabel: str | None, ylabel: str, title: str, legend_size: int = 7, grid_axis: str = "both",
               **legend) -> None:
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
    ax.plot(*system.jammer_center_m[:2], marker="X", color="black", markersize=10, linestyle="none",
            label="jammer (centre)")
    if system.jammer_radius_m > 0:
        ax.add_patch(Circle(system.jammer_center_m[:2], system.jammer_radius_m, color="black", alpha=0.12,
                            label=f"jammer uncertainty, D_m = {system.jammer_radius_m:g} m"))
    for name, pos in (label_irs or {}).items():
        ax.plot(pos[0], pos[1], marker="D", color=SCHEME_STYLE.get(f"proposed@{name}", {}).get("color", "gray"),
                markersize=8, linestyle="none", markeredgecolor="black",
                label=f"{name.upper().replace('_', '-')} position")
    ax.plot(*system.q_start_m[:2], marker="o", color="gray", linestyle="none")
    ax.plot(*system.q_end_m[:2], marker="o", color="gray", linestyle="none")
    ax.annotate("q0", system.q_start_m[:2], textcoords="offset points", xytext=(5, 5))
    ax.annotate("qN", system.q_end_m[:2], textcoords="offset points", xytext=(-18, 5))


EXACT_LINESTYLE = "--"        # the exact channel's curves beside the far-field ones (Figs. 3-4): dashed, hollow marks


def _same_rates(a: pd.DataFrame, b: pd.DataFrame, x: str, metric: str) -> bool:
    """Whether two groups of points have the same axis values and rates (w/o IRS under both channel models)."""
    a, b = a.sort_values(x), b.sort_values(x)
    return (len(a) == len(b) and np.allclose(a[x].astype(float), b[x].astype(float))
            and np.allclose(a[metric].astype(float), b[metric].astype(float), rtol=0, atol=1e-12))


def rate_panels(summary: pd.DataFrame, x: str, metric: str, xlabel: str, radii=None, logx: bool = False,
                exact: pd.DataFrame | None = None):
    """Figs. 3-4: rate (the metric named on the axis) versus x, one panel per jammer radius. ``exact``: the
    same sweep on the exact spherical-wave channel, drawn beside the far-field curves in the same colours,
    dashed with hollow marks (a scheme whose exact points equal its far-field ones, w/o IRS without an IRS
    channel, is drawn once and named so)."""

    radii = sorted(summary["jammer_radius_m"].unique()) if radii is None else radii
    fig, axes = plt.subplots(1, len(radii), figsize=(6.0 * len(radii), 4.4), squeeze=False, sharey=True)
    for ax, radius in zip(axes[0], radii):
        rows = summary[(summary["jammer_radius_m"] == radius) & (summary["status"] != "failed")]
        ex_rows = None if exact is None else exact[(exact["jammer_radius_m"] == radius) & (exact["status"] != "failed")]
        for label, grp in rows.groupby("label", sort=False):
            st = style(label)
            grp = grp.sort_values(x)
            ex = None if ex_rows is None else ex_rows[ex_rows["label"] == label].sort_values(x)
            same = ex is not None and len(ex) and _same_rates(grp, ex, x, metric)
            name = st["name"] + (" (the same under both models)" if same else "")
            if label == "no_irs" and x == "n_elements":
                # w/o IRS does not depend on L: draw it as a horizontal reference
                ax.axhline(float(grp[metric].iloc[0]), color=st["color"], linestyle=":", label=name)
                if ex is not None and len(ex) and not same:
                    ax.axhline(float(ex[metric].iloc[0]), color=st["color"], linestyle=(0, (6, 3)), linewidth=1.0)
                continue
            ax.plot(grp[x], grp[metric], color=st["color"], marker=st["marker"], linestyle=st["linestyle"],
                    label=name)
            if ex is not None and len(ex) and not same:
                ax.plot(ex[x], ex[metric], color=st["color"], marker=st["marker"], linestyle=EXACT_LINESTYLE,
                        markerfacecolor="none", linewidth=1.2)
        for frame in (summary,) if exact is None else (summary, exact):
            failed = frame[(frame["jammer_radius_m"] == radius) & (frame["status"] == "failed")]
            for _, r in failed.iterrows():
                ax.axvline(r[x], color="red", alpha=0.3, linestyle="--")
        if logx:
            ax.set_xscale("log")
        if exact is not None:
            ax.plot([], [], color="gray", linestyle="-", marker="o", label="far field (the paper's eq. 7-8)")
            ax.plot([], [], color="gray", linestyle=EXACT_LINESTYLE, marker="o", markerfacecolor="none",
                    label="exact spherical wave")
        label_axis(ax, xlabel, RATE_LABELS.get(metric, metric), f"D_m = {radius:g} m", legend_size=8)
    fig.tight_layout()
    return fig
