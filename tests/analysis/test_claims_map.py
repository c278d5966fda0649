"""The claims map on synthetic result tables: per-point verdicts follow the numbers, and the stated
range where a claim holds moves when a number crosses its threshold."""

import numpy as np
import pandas as pd

from irs_lib.analysis.claims_map import (
    MAP_COLUMNS,
    claims_map,
    describe_runs,
    holding_ranges,
    point_verdicts,
)
from irs_lib.analysis.vocabulary import HOVER_SHARE, METRIC, G, M, W
from irs_lib.io.results import lower_bound_column
from tests.helpers.claims_tables import FIG3_PMS, fig3_base, fig3_summary, fig4_summary

LB = lower_bound_column(METRIC)


def _point(cmap, claim, x, radius=None):
    p = point_verdicts(cmap)
    sel = (p["claim"] == claim) & np.isclose(p["regime_value"], x)
    if radius is not None:
        sel &= np.isclose(p["jammer_radius_m"], radius)
    return p[sel].iloc[0]


def _statement(cmap, claim):
    h = holding_ranges(cmap)
    return h[h["claim"] == claim].iloc[0]


def test_table_is_tidy_and_has_every_point():
    cmap = claims_map(fig3_summary(fig3_base(), bound_gap=0.05))
    assert list(cmap.columns) == MAP_COLUMNS
    # every Fig. 3 claim at every p_m; 3a has two conditions per point, 3c three
    assert sorted(cmap["claim"].unique()) == ["3a", "3b", "3c", "3d", "3e"]
    for claim, n in (("3a", 2), ("3b", 1), ("3c", 3), ("3d", 1), ("3e", 1)):
        rows = cmap[cmap["claim"] == claim]
        assert sorted(rows["regime_value"].unique()) == list(FIG3_PMS)
        assert len(rows) == n * len(FIG3_PMS)
    assert cmap.loc[cmap["claim"] == "3c", "jammer_radius_m"].isna().all()


def test_verdict_flips_and_the_range_moves_with_the_numbers():
    vals = fig3_base()
    cmap = claims_map(fig3_summary(vals))
    # 3b: IRS-G ahead at -40 and 0 dBm, IRS-M ahead at 20 and 40: a crossover between 0 and 20 dBm
    assert _point(cmap, "3b", 0.0).verdict == "holds" and _point(cmap, "3b", 20.0).verdict == "does not hold"
    st = _statement(cmap, "3b")
    assert "holds for p_m <= 0 dBm" in st.statement and "between 0 and 20 dBm" in st.statement
    assert st.as_paper and st.holds_at == [-40.0, 0.0]
    # IRS-M crosses IRS-G at 0 dBm: the verdict there flips and the crossover moves down
    vals[(M, 0.0)] = [4.5, 4.01, 3.2, 2.6]
    cmap2 = claims_map(fig3_summary(vals))
    assert _point(cmap2, "3b", 0.0).verdict == "does not hold"
    st2 = _statement(cmap2, "3b")
    assert "holds at p_m = -40 dBm, does not hold for p_m >= 0 dBm" in st2.statement
    assert "between -40 and 0 dBm" in st2.statement
    assert st2.holds_at == [-40.0]
    # and just below IRS-G again: back to holding
    vals[(M, 0.0)] = [4.5, 3.99, 3.2, 2.6]
    assert _point(claims_map(fig3_summary(vals)), "3b", 0.0).verdict == "holds"


def test_non_monotone_pattern_lists_the_sub_ranges():
    vals = fig3_base()
    vals[(M, 20.0)] = [3.5, 2.9, 1.2, 0.9]          # above w/o IRS at 0 and 40 dBm only
    st = _statement(claims_map(fig3_summary(vals)), "3d")
    assert st.statement.startswith("3d at D_m = 20 m: holds at p_m = -40 dBm and at p_m = 20 dBm; "
                                   "does not hold at p_m = 0 dBm and at p_m = 40 dBm")
    assert not st.as_paper and st.holds_at == [-40.0, 20.0]
    assert describe_runs([1.0, 2.0, 3.0], ["holds", "holds", "holds"], "n_elements") == "holds at every L (1 to 3)"
    assert describe_runs([3.0, 1.0, 2.0], ["does not hold", "holds", "holds"], "n_elements") == \
        "holds for L <= 2, does not hold at L = 3 (the change lies between 2 and 3)"


def test_certified_marker_follows_the_bound_column():
    vals = fig3_base()
    cmap = claims_map(fig3_summary(vals, bound_gap=0.05))
    assert _point(cmap, "3e", 40.0, 20.0).verdict == "holds, certified"
    # the bracket widens past the gap between IRS-G and the runner-up: within the bracket only (at -40 dBm
    # the gap is exactly 1.0, so IRS-G >= 3.8 is still decided there)
    cmap2 = claims_map(fig3_summary(vals, bound_gap=1.0))
    p = _point(cmap2, "3e", 40.0, 20.0)
    assert p.verdict == "holds within the bracket" and not p.certified and not pd.isna(p.certified)
    assert "certified by the bracket at 1 of the 4 points" in _statement(cmap2, "3e").statement
    # without a bound column the verdict has no bracket
    assert pd.isna(_point(claims_map(fig3_summary(vals)), "3e", 40.0, 20.0).certified)


def test_failed_point_gives_no_data():
    df = fig3_summary(fig3_base())
    df.loc[(df.label == W) & (df.jammer_radius_m == 20.0) & (df.jammer_power_dbm == 40.0), "status"] = "failed"
    cmap = claims_map(df)
    assert _point(cmap, "3d", 40.0).verdict == "no data"
    assert "no data at p_m = 40 dBm" in _statement(cmap, "3d").statement


def _traj(shares: dict):
    """Trajectory descriptors of the Fig. 3 points: IRS-G's hover share by (D_m, p_m), the rest fixed."""
    q = np.array([[0, 0, 100], [200, 100, 100], [400, 200, 100.0]])
    rows = []
    for r in (0.0, 20.0):
        for pm in FIG3_PMS:
            for lbl, length, dist in ((G, 400.0, 150.0), (M, 420.0, 140.0), (W, 450.0, 160.0)):
                rows.append({"label": lbl, "jammer_radius_m": r, "jammer_power_dbm": pm, "status": "ok", METRIC: 1.0,
                             "hover_share": shares.get((r, pm), 0.8) if lbl == G else 0.0, "path_length_m": length,
                             "straight_length_m": 447.2, "mean_jammer_distance_m": dist,
                             "q": q + (r / 10.0 if lbl == M else 0.0)})
    return pd.DataFrame(rows)


def test_trajectory_claims_at_every_pm_and_both_radii():
    shares = {(0.0, 20.0): 0.1, (0.0, 40.0): 0.0}
    cmap = claims_map(trajectories=_traj(shares))
    assert sorted(cmap["claim"].unique()) == ["2a", "2b", "2c", "2d", "2e", "2f"]
    assert set(cmap.loc[cmap["claim"] == "2a", "jammer_radius_m"]) == {0.0, 20.0}
    st = holding_ranges(cmap)
    s0 = st[(st.claim == "2a") & (st.jammer_radius_m == 0.0)].iloc[0]
    assert ("holds for p_m <= 0 dBm, does not hold for p_m >= 20 dBm (the change lies between 0 and 20 dBm)"
            in s0.statement)
    assert pd.isna(s0.as_paper)
    assert "holds at every p_m" in st[(st.claim == "2a") & (st.jammer_radius_m == 20.0)].iloc[0].statement
    # the share crosses the threshold at 20 dBm: the range extends
    shares[(0.0, 20.0)] = HOVER_SHARE
    s1 = holding_ranges(claims_map(trajectories=_traj(shares)))
    assert "holds for p_m <= 20 dBm" in s1[(s1.claim == "2a") & (s1.jammer_radius_m == 0.0)].iloc[0].statement


def test_fig4_claims_per_L():
    cmap = claims_map(fig4=fig4_summary(jammer_power_dbm=15.0))
    # 4a and 4b are steps: not defined at the first L
    assert sorted(cmap.loc[cmap.claim == "4a", "regime_value"].unique()) == [16, 36, 64, 100]
    st = _statement(cmap, "4a")
    assert "holds for L >= 36" in st.statement and st.as_paper
    assert _statement(cmap, "4d").statement.startswith("4d at D_m = 20 m: holds at every L (4 to 100)")
