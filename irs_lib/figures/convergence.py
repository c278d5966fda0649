"""The convergence of Algorithm 2: the evaluated objective after each iteration for every point of
a sweep (the Fig. 2 runs), accepted iterates as lines, rejected candidates as crosses."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from irs_lib.figures.style import label_axis, style
from irs_lib.io.results import read_csv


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
                linestyle="-" if r["jammer_radius_m"] == 0 else "--",
                label=f"{st['name']}, D_m = {r['jammer_radius_m']:g} m")
        rej = h[~h["accepted"].astype(bool)]
        ax.plot(rej["iteration"], rej["objective_bps_hz"], color=st["color"], marker="x", linestyle="none", alpha=0.6)
    label_axis(ax, "Algorithm 2 iteration", "evaluated per-slot worst-case rate (bit/s/Hz)",
               "Convergence (line: accepted iterate; x: rejected candidate)")
    fig.tight_layout()
    return fig
