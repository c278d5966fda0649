"""The paper's claims (Section IV), each decided by numbers from the result files.

Every claim returns the numbers that decide it and a verdict computed from them: ``holds``,
``partly`` (it holds for some of the compared points), ``does not hold``, or ``no data``. Nothing here is
typed by hand: change a result file and the verdict follows. The rate used throughout is the
evaluator's per-slot worst-case rate (with D_m = 0 it equals the rate at the known position).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from irs_lib.pipeline.results import read_point, read_summary

METRIC = "rate_per_slot_worst_bps_hz"
G, M, W = "proposed@irs_g", "proposed@irs_m", "no_irs"
HOVER_RADIUS_M = 10.0      # "hovers above the GN": horizontal distance <= this
STRAIGHT_RATIO = 1.10      # "almost straight": path length <= this x |qN - q0|
SATURATION_SHARE = 0.25    # "saturates": the last L step gives < this share of the whole gain


@dataclass(frozen=True)
class Claim:
    """One claim of the paper: its id (2a ... 4d), figure, the paper's words, the numbers that decide it
    (as a sentence built from the results) and the verdict computed from them."""

    claim_id: str
    figure: str
    text: str
    evidence: str
    verdict: str


def _verdict(flags: list[bool]) -> str:
    """holds (every compared point agrees), partly (some do), does not hold (none), no data (no point)."""
    if not flags:
        return "no data"
    if all(flags):
        return "holds"
    return "partly" if any(flags) else "does not hold"


def _ok(df: pd.DataFrame) -> pd.DataFrame:
    return df[df["status"] != "failed"] if "status" in df else df


def _series(df: pd.DataFrame, label: str, radius: float, x: str) -> pd.Series:
    rows = _ok(df)
    rows = rows[(rows["label"] == label) & (np.isclose(rows["jammer_radius_m"], radius))]
    return rows.set_index(x)[METRIC].sort_index()


def _fmt(s: pd.Series) -> str:
    return ", ".join(f"{k:g}: {v:.3f}" for k, v in s.items())


# -- trajectory descriptors (Fig. 2) --------------------------------------------------------------
def trajectory_stats(q_m: np.ndarray, gn_m: np.ndarray, jammer_m: np.ndarray) -> dict:
    """Path length, hover share above the GN and mean horizontal distance to the jammer of a (N+1, 3) path."""
    q = np.asarray(q_m)
    steps = np.linalg.norm(np.diff(q, axis=0), axis=1)
    slots = q[1:, :2]
    return {
        "path_length_m": float(steps.sum()),
        "hover_share": float(np.mean(np.linalg.norm(slots - gn_m[:2], axis=1) <= HOVER_RADIUS_M)),
        "mean_jammer_distance_m": float(np.mean(np.linalg.norm(slots - jammer_m[:2], axis=1))),
        "straight_length_m": float(np.linalg.norm(q[-1] - q[0])),
    }


def fig2_stats(summary: pd.DataFrame, results_dir: str | Path) -> pd.DataFrame:

    rows = []
    for _, r in _ok(summary).iterrows():
        sol, _, system = read_point(Path(results_dir) / r["point"])
        st = trajectory_stats(sol.q_m, system.gn_m, system.jammer_center_m)
        rows.append({"label": r["label"], "jammer_radius_m": r["jammer_radius_m"], "point": r["point"], METRIC: r[METRIC], **st,
                     "q": sol.q_m})
    return pd.DataFrame(rows)


def _traj(stats: pd.DataFrame, label: str, radius: float):
    rows = stats[(stats["label"] == label) & np.isclose(stats["jammer_radius_m"], radius)]
    return None if rows.empty else rows.iloc[0]


def fig2_claims(stats: pd.DataFrame) -> list[Claim]:
    """Claims 2a-2f of Fig. 2 (L = 100, p_m = 30 dBm) from the trajectory descriptors of :func:`fig2_stats`.

    2a: with D_m = 0 IRS-G hovers above the GN (at least 30 % of the slots within HOVER_RADIUS_M of it);
    2b: IRS-M's path is at most STRAIGHT_RATIO x the straight line; 2c: w/o IRS keeps the largest mean
    distance to the jammer; 2d: both IRS paths are shorter than w/o IRS's; 2e: with D_m = 20 the IRS-M
    path comes closer to w/o IRS's than with D_m = 0; 2f: with D_m = 20 IRS-G's rate exceeds w/o IRS's.
    """
    out = []
    g0, m0, w0 = (_traj(stats, lbl, 0.0) for lbl in (G, M, W))
    g20, m20, w20 = (_traj(stats, lbl, 20.0) for lbl in (G, M, W))
    if g0 is not None:
        out.append(Claim("2a", "Fig. 2(a)", "D_m = 0: IRS-G finally hovers directly above the GN.",
                         f"share of slots within {HOVER_RADIUS_M:g} m of the GN: {g0.hover_share:.2f}",
                         _verdict([g0.hover_share >= 0.3])))
    if m0 is not None:
        ratio = m0.path_length_m / m0.straight_length_m
        out.append(Claim("2b", "Fig. 2(a)", "D_m = 0: IRS-M flies almost along the straight line q0 -> qN.",
                         f"path length {m0.path_length_m:.0f} m = {ratio:.2f} x the straight {m0.straight_length_m:.0f} m",
                         _verdict([ratio <= STRAIGHT_RATIO])))
    if all(x is not None for x in (g0, m0, w0)):
        d = {lbl: r.mean_jammer_distance_m for lbl, r in ((G, g0), (M, m0), (W, w0))}
        out.append(Claim("2c", "Fig. 2(a)", "D_m = 0: w/o IRS keeps farthest from the jammer.",
                         "mean distance to the jammer: " + ", ".join(f"{k}: {v:.0f} m" for k, v in d.items()),
                         _verdict([d[W] >= max(d[G], d[M])])))
        out.append(Claim("2d", "Fig. 2(a)", "D_m = 0: both IRS schemes shorten the flying path compared with w/o IRS.",
                         f"path length IRS-G {g0.path_length_m:.0f} m, IRS-M {m0.path_length_m:.0f} m, w/o IRS {w0.path_length_m:.0f} m",
                         _verdict([g0.path_length_m < w0.path_length_m, m0.path_length_m < w0.path_length_m])))
    if all(x is not None for x in (m0, w0, m20, w20)):
        def gap(a, b):
            return float(np.mean(np.linalg.norm(a.q[:, :2] - b.q[:, :2], axis=1)))
        g_0, g_20 = gap(m0, w0), gap(m20, w20)
        out.append(Claim("2e", "Fig. 2(b)", "D_m = 20: IRS-M's trajectory becomes similar to w/o IRS's.",
                         f"mean distance between the IRS-M and w/o IRS paths: {g_0:.1f} m at D_m = 0, {g_20:.1f} m at D_m = 20",
                         _verdict([g_20 < g_0])))
    if all(x is not None for x in (g20, w20)):
        out.append(Claim("2f", "Fig. 2(b)", "D_m = 20: deploying the IRS near the GN is still helpful.",
                         f"per-slot worst rate IRS-G {g20[METRIC]:.3f} vs w/o IRS {w20[METRIC]:.3f} bit/s/Hz",
                         _verdict([g20[METRIC] > w20[METRIC]])))
    return out


def fig3_claims(df: pd.DataFrame) -> list[Claim]:
    """Claims 3a-3e of Fig. 3 (rate versus p_m) from the sweep summary, compared point by point in p_m.

    3a: with D_m = 0 both IRS schemes beat w/o IRS; 3b: IRS-G ahead at the lowest p_m, IRS-M at the
    highest (a crossover); 3c: every scheme's rate is lower at D_m = 20 than at D_m = 0; 3d: with
    D_m = 20 IRS-M is below w/o IRS; 3e: with D_m = 20 IRS-G is the best of the three.
    """
    x = "jammer_power_dbm"
    g0, m0, w0 = (_series(df, lbl, 0.0, x) for lbl in (G, M, W))
    g20, m20, w20 = (_series(df, lbl, 20.0, x) for lbl in (G, M, W))
    out = []
    common = g0.index.intersection(m0.index).intersection(w0.index)
    out.append(Claim("3a", "Fig. 3", "D_m = 0: IRS-G and IRS-M both beat w/o IRS.",
                     f"IRS-G {_fmt(g0)}; IRS-M {_fmt(m0)}; w/o IRS {_fmt(w0)} (p_m dBm: bit/s/Hz)",
                     _verdict([g0[p] > w0[p] for p in common] + [m0[p] > w0[p] for p in common])))
    if len(common) >= 2:
        lo, hi = common.min(), common.max()
        out.append(Claim("3b", "Fig. 3", "D_m = 0: IRS-G is ahead at low p_m, IRS-M at high p_m (a crossover).",
                         f"at {lo:g} dBm IRS-G {g0[lo]:.3f} vs IRS-M {m0[lo]:.3f}; at {hi:g} dBm IRS-G {g0[hi]:.3f} vs IRS-M {m0[hi]:.3f}",
                         _verdict([g0[lo] > m0[lo], m0[hi] > g0[hi]])))
    flags, ev = [], []
    for lbl, s0, s20 in ((G, g0, g20), (M, m0, m20), (W, w0, w20)):
        both = s0.index.intersection(s20.index)
        flags += [s20[p] < s0[p] for p in both]
        ev.append(f"{lbl}: {sum(s20[p] < s0[p] for p in both)}/{len(both)} points lower")
    out.append(Claim("3c", "Fig. 3", "D_m = 20: the rates of all three schemes decrease compared with D_m = 0.", "; ".join(ev), _verdict(flags)))
    common20 = g20.index.intersection(m20.index).intersection(w20.index)
    out.append(Claim("3d", "Fig. 3", "D_m = 20: IRS-M becomes lower than w/o IRS.",
                     f"IRS-M {_fmt(m20)}; w/o IRS {_fmt(w20)}", _verdict([m20[p] < w20[p] for p in common20])))
    out.append(Claim("3e", "Fig. 3", "D_m = 20: IRS-G stays the best scheme.",
                     f"IRS-G {_fmt(g20)}", _verdict([g20[p] >= max(m20[p], w20[p]) for p in common20])))
    return out


def fig4_claims(df: pd.DataFrame) -> list[Claim]:
    """Claims 4a-4d of Fig. 4 (rate versus L) from the sweep summary.

    4a: with D_m = 0 IRS-M rises and saturates (the last L step gives less than SATURATION_SHARE of
    the whole gain); 4b: IRS-G rises at every step; 4c: with D_m = 20 IRS-G is above both others at
    every L and rises from the first to the last L; 4d: with D_m = 20 IRS-M is below w/o IRS at every
    L and falls from the first to the last L.
    """
    x = "n_elements"
    g0, m0 = _series(df, G, 0.0, x), _series(df, M, 0.0, x)
    g20, m20 = _series(df, G, 20.0, x), _series(df, M, 20.0, x)
    w0, w20 = _series(df, W, 0.0, x), _series(df, W, 20.0, x)
    out = []
    if len(m0) >= 3:
        total = m0.iloc[-1] - m0.iloc[0]
        last = m0.iloc[-1] - m0.iloc[-2]
        share = last / total if total > 0 else float("nan")
        out.append(Claim("4a", "Fig. 4", "D_m = 0: IRS-M increases at first, then saturates in L.",
                         f"IRS-M {_fmt(m0)} (L: bit/s/Hz); last step gives {share:.2f} of the total gain",
                         _verdict([total > 0, bool(share < SATURATION_SHARE)])))
    if len(g0) >= 2:
        out.append(Claim("4b", "Fig. 4", "D_m = 0: IRS-G keeps a steady growth in L.",
                         f"IRS-G {_fmt(g0)}", _verdict([bool(d > 0) for d in np.diff(g0.values)])))
    if len(g20) >= 2 and len(w20):
        wv = float(w20.iloc[0])
        common = g20.index.intersection(m20.index)
        out.append(Claim("4c", "Fig. 4", "D_m = 20: IRS-G is far above the other two and still benefits from larger L.",
                         f"IRS-G {_fmt(g20)}; IRS-M {_fmt(m20)}; w/o IRS {wv:.3f}",
                         _verdict([g20[p] > max(m20[p], wv) for p in common] + [bool(g20.iloc[-1] > g20.iloc[0])])))
    if len(m20) >= 2 and len(w20):
        wv = float(w20.iloc[0])
        out.append(Claim("4d", "Fig. 4", "D_m = 20: IRS-M is below w/o IRS and even decreases as L grows.",
                         f"IRS-M {_fmt(m20)}; w/o IRS {wv:.3f}",
                         _verdict([bool(v < wv) for v in m20.values] + [bool(m20.iloc[-1] < m20.iloc[0])])))
    del w0
    return out


def all_claims(results_dir: str | Path) -> list[Claim]:
    """Every claim from the summaries under results_dir (fig2.csv with its points, fig3.csv, fig4.csv)."""
    r = Path(results_dir)
    out: list[Claim] = []
    if (r / "fig2.csv").is_file():
        out += fig2_claims(fig2_stats(read_summary(r / "fig2.csv"), r / "fig2"))
    if (r / "fig3.csv").is_file():
        out += fig3_claims(read_summary(r / "fig3.csv"))
    if (r / "fig4.csv").is_file():
        out += fig4_claims(read_summary(r / "fig4.csv"))
    return out
