"""Claims are decided by the numbers: change a result and the verdict changes."""

import numpy as np
import pandas as pd

from irs_lib.analysis.claims import (
    Condition,
    Quantity,
    certified,
    exact,
    fig3_claims,
    fig4_claims,
    jammers_claims,
    phase_bits_claims,
    trajectory_stats,
    verdict,
)
from irs_lib.analysis.vocabulary import FAILS, HOLDS, HOLDS_BRACKET, HOLDS_CERTIFIED, METRIC, G, M, W
from tests.helpers.claims_tables import (
    JAMMERS_SERIES,
    PHASE_BITS_SERIES,
    fig4_summary,
    jammers_summary,
    phase_bits_summary,
)


def _fig3(g0, m0, w0, g20, m20, w20, pms=(-40.0, 0.0, 40.0)):
    rows = []
    for lbl, r, vals in ((G, 0.0, g0), (M, 0.0, m0), (W, 0.0, w0), (G, 20.0, g20), (M, 20.0, m20), (W, 20.0, w20)):
        for pm, v in zip(pms, vals):
            rows.append({"label": lbl, "jammer_radius_m": r, "jammer_power_dbm": pm, METRIC: v, "status": "ok"})
    return pd.DataFrame(rows)


def _verdicts(claims):
    return {c.claim_id: c.verdict for c in claims}


def test_fig3_verdicts_follow_the_numbers():
    df = _fig3([5, 3, 2], [4, 3.5, 3], [3, 1, 0.5], [4, 2, 1], [2, 0.5, 0.2], [2.5, 0.8, 0.4])
    v = _verdicts(fig3_claims(df))
    assert v == {"3a": "holds", "3b": "holds", "3c": "holds", "3d": "holds", "3e": "holds"}
    # IRS-M now better than IRS-G at the low end: the crossover claim no longer holds fully
    df2 = df.copy()
    df2.loc[(df2.label == M) & (df2.jammer_radius_m == 0) & (df2.jammer_power_dbm == -40), METRIC] = 6
    assert _verdicts(fig3_claims(df2))["3b"] == "partly"
    # a failed point is not counted
    df3 = df.copy()
    df3.loc[(df3.label == M) & (df3.jammer_radius_m == 20), "status"] = "failed"
    assert _verdicts(fig3_claims(df3))["3d"] == "no data"


def test_fig4_saturation_and_growth():
    rows = fig4_summary().to_dict("records")
    v = _verdicts(fig4_claims(pd.DataFrame(rows)))
    assert v == {"4a": "holds", "4b": "holds", "4c": "holds", "4d": "holds"}
    rows2 = [dict(r) for r in rows]
    for r in rows2:
        if r["label"] == M and r["jammer_radius_m"] == 0.0:
            r[METRIC] = {4: 1, 16: 1.2, 36: 1.6, 64: 2.2, 100: 3.2}[r["n_elements"]]     # accelerating, not saturating
    assert _verdicts(fig4_claims(pd.DataFrame(rows2)))["4a"] == "partly"


def test_trajectory_stats():
    q = np.array([[0, 0, 100], [100, 0, 100], [200, 100, 100], [200, 100, 100], [400, 200, 100.0]])
    st = trajectory_stats(q, np.array([200.0, 100.0, 0.0]), np.array([250.0, 50.0, 0.0]))
    assert np.isclose(st["path_length_m"], 100 + np.hypot(100, 100) + 0 + np.hypot(200, 100))
    assert st["hover_share"] == 0.5


def test_verdict_vocabulary_from_the_certified_bracket():
    def gt(a_found, a_lb, b_found, b_lb):
        return Condition("A > B", Quantity(a_found, a_lb), ">", Quantity(b_found, b_lb), "bit/s/Hz")

    # A's lower bound above B's found value: the true values are ordered whatever the search missed
    assert verdict([gt(2.0, 1.6, 1.5, 1.4)]) == HOLDS_CERTIFIED and certified([gt(2.0, 1.6, 1.5, 1.4)]) is True
    # the lower bound crosses B's found value: only the found values order them
    assert verdict([gt(2.0, 1.45, 1.5, 1.4)]) == HOLDS_BRACKET and certified([gt(2.0, 1.45, 1.5, 1.4)]) is False
    # no bound column: no bracket
    nan = float("nan")
    assert verdict([gt(2.0, nan, 1.5, nan)]) == HOLDS and certified([gt(2.0, nan, 1.5, nan)]) is None
    # exact descriptors: holds, no bracket involved
    assert verdict([Condition("x <= 1.1", exact(1.05), "<=", exact(1.1))]) == HOLDS
    # a failure decided by the bounds, and the negation of a certified "holds"
    fail = gt(1.0, 0.9, 1.5, 1.2)
    assert verdict([fail]) == FAILS and fail.decided is True
    assert fail.negated().holds and verdict([fail.negated()]) == HOLDS_CERTIFIED
    assert not gt(1.0, 0.9, 1.5, 0.95).decided


def test_certified_verdict_follows_the_lower_bound_column():
    df = _fig3([5, 3, 2], [4, 3.5, 3], [3, 1, 0.5], [4, 2, 1], [2, 0.5, 0.2], [2.5, 0.8, 0.4])
    df["rate_per_slot_worst_lower_bound_bps_hz"] = df[METRIC] - 0.01
    assert _verdicts(fig3_claims(df))["3e"] == "holds, certified"
    # IRS-G's bound at one p_m drops below IRS-M's found value: 3e holds only within the bracket
    sel = (df.label == G) & (df.jammer_radius_m == 20) & (df.jammer_power_dbm == 0)
    df.loc[sel, "rate_per_slot_worst_lower_bound_bps_hz"] = 0.6
    assert _verdicts(fig3_claims(df))["3e"] == "holds within the bracket"


def test_phase_bits_claims_follow_the_numbers():
    """Ba (the design for the alphabet >= the rounded continuous design, at every b, deployment and D_m) and
    Bb (3 bits within 0.1 bit/s/Hz of continuous) on a synthetic table: both certified; one rounded point
    above its design, one 3-bit point 0.2 below continuous, a failed point, and a table without the sweep."""
    claims = phase_bits_claims(phase_bits_summary())
    assert _verdicts(claims) == {"Ba": HOLDS_CERTIFIED, "Bb": HOLDS_CERTIFIED}
    ba, bb = claims
    assert [x for x, _ in ba.points] == [1.0, 2.0, 3.0] and all(len(c) == 4 for _, c in ba.points)
    assert [x for x, _ in bb.points] == [3.0] and len(bb.points[0][1]) == 4
    # the tightest Ba condition: IRS-M at D_m = 20 and b = 3 (1.15 against 1.145), the points it reads
    tight = ba.deciding
    assert tight.x == 3.0 and np.isclose(tight.condition.margin, 0.005)
    assert tight.condition.points == ("proposed-irs_m_D20_b3", "quantised-irs_m_D20_b3")
    series = {k: list(v) for k, v in PHASE_BITS_SERIES.items()}
    series[("quantised@irs_m", 20.0)][2] = 1.15                      # equal rates: within the bracket only
    assert _verdicts(phase_bits_claims(phase_bits_summary(series)))["Ba"] == HOLDS_BRACKET
    series = {k: list(v) for k, v in PHASE_BITS_SERIES.items()}
    series[("quantised@irs_m", 0.0)][0] = 2.6                        # rounding beats the design at b = 1
    series[("proposed@irs_g", 20.0)][2] = 2.1                        # 3 bits 0.2 below continuous
    v = _verdicts(phase_bits_claims(phase_bits_summary(series)))
    assert v == {"Ba": "partly", "Bb": "partly"}
    df = phase_bits_summary()
    df.loc[df["label"].str.startswith("proposed") & (df["phase_bits"] == 3), "status"] = "failed"
    assert _verdicts(phase_bits_claims(df))["Bb"] == "no data"
    assert _verdicts(phase_bits_claims(fig4_summary())) == {"Ba": "no data", "Bb": "no data"}


def test_jammers_claims_follow_the_numbers():
    """Ja (each added jammer lowers every scheme's rate) and Jb (IRS-G above w/o IRS at every K) on a synthetic
    table: both certified; a step within the bracket, a rate that rises with a jammer, IRS-G below w/o IRS at
    K = 3, a failed point, and a table without the sweep."""
    claims = jammers_claims(jammers_summary())
    assert _verdicts(claims) == {"Ja": HOLDS_CERTIFIED, "Jb": HOLDS_CERTIFIED}
    ja, jb = claims
    assert [x for x, _ in ja.points] == [2.0, 3.0] and all(len(c) == 3 for _, c in ja.points)
    assert [x for x, _ in jb.points] == [1.0, 2.0, 3.0] and all(len(c) == 1 for _, c in jb.points)
    # the tightest Jb condition: K = 3 (0.71 against 0.69), and the points it reads
    tight = jb.deciding
    assert tight.x == 3.0 and np.isclose(tight.condition.margin, 0.02)
    assert tight.condition.points == ("proposed-irs_g_D20_K3", "no_irs_D20_K3")
    assert "K in jammers" in ja.evidence
    series = {k: list(v) for k, v in JAMMERS_SERIES.items()}
    series[("no_irs", 20.0)][2] = 0.7995                        # 0.0005 below K = 2: inside the bracket
    assert _verdicts(jammers_claims(jammers_summary(series)))["Ja"] == HOLDS_BRACKET
    series = {k: list(v) for k, v in JAMMERS_SERIES.items()}
    series[("proposed@irs_m", 20.0)][2] = 0.85                  # IRS-M gains from the third jammer
    series[("proposed@irs_g", 20.0)][2] = 0.68                  # IRS-G below w/o IRS at K = 3
    assert _verdicts(jammers_claims(jammers_summary(series))) == {"Ja": "partly", "Jb": "partly"}
    df = jammers_summary()
    df.loc[df["label"] == G, "status"] = "failed"
    assert _verdicts(jammers_claims(df))["Jb"] == "no data"
    assert _verdicts(jammers_claims(fig4_summary())) == {"Ja": "no data", "Jb": "no data"}
