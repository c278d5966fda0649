"""The ablations of the paper's choices (irs_lib.analysis.ablations): pairing two sweeps, the verdicts
and claims decided again with the ablation's points, the computed sentences, and the summaries of the
spherical-wave re-evaluation."""

import numpy as np
import pandas as pd
import pytest

from irs_lib.analysis import ablations as A
from irs_lib.analysis.vocabulary import FAILS, HOLDS_BRACKET, HOLDS_CERTIFIED, PM_AXIS
from irs_lib.evaluation.channel_models import COMPARED_RATES
from tests.helpers.claims_tables import summary_row

MAXMIN = A.ABLATION_BY_NAME["maxmin_pm"]
NON_ROBUST = A.ABLATION_BY_NAME["non_robust_pm"]
PMS = [-40.0, 0.0, 30.0]


def _fig3(m_rates, w_rates, g_rate=3.0):
    """A synthetic Fig. 3 summary at D_m = 0 and 20 (IRS-G, IRS-M, w/o IRS) over PMS."""
    rows = []
    for radius in (0.0, 20.0):
        for pm, rm, rw in zip(PMS, m_rates, w_rates):
            rows += [summary_row("proposed@irs_g", "irs_g", radius, pm, g_rate),
                     summary_row("proposed@irs_m", "irs_m", radius, pm, rm),
                     summary_row("no_irs", "", radius, pm, rw)]
    return pd.DataFrame(rows)


def _maxmin(m_rates, g_rate=3.0):
    rows = []
    for pm, rm in zip(PMS, m_rates):
        rows += [summary_row("proposed@irs_g", "irs_g", 20.0, pm, g_rate),
                 summary_row("proposed@irs_m", "irs_m", 20.0, pm, rm)]
    return pd.DataFrame(rows)


def test_pairs_join_on_deployment_radius_and_axis_and_the_verdict_follows_the_brackets():
    ref = _fig3([1.0, 1.0, 0.5], [2.0, 2.0, 1.0])
    pairs = A.paired_table(ref, _maxmin([1.0005, 1.2, 0.4]), MAXMIN)
    assert len(pairs) == 6 and set(pairs["scheme"]) == {"IRS-G", "IRS-M"} and set(pairs["jammer_radius_m"]) == {20.0}
    m = pairs[pairs["scheme"] == "IRS-M"].set_index(PM_AXIS)
    assert np.isclose(m.loc[0.0, "difference"], 0.2) and np.isclose(m.loc[0.0, "relative_difference"], 0.2)
    assert m.loc[0.0, "verdict"] == HOLDS_CERTIFIED          # 1.2 - 0.001 > 1.0
    assert m.loc[-40.0, "verdict"] == HOLDS_BRACKET          # 1.0005 - 0.001 < 1.0 < 1.0005
    assert m.loc[30.0, "verdict"] == FAILS
    # a failed point has no pair; the expected direction is the ablation's own
    abl = _maxmin([1.0005, 1.2, 0.4])
    abl.loc[abl["jammer_power_dbm"] == 0.0, "status"] = "failed"
    assert len(A.paired_table(ref, abl, MAXMIN)) == 4
    nr = _maxmin([0.8, 0.8, 0.3]).assign(label=lambda d: d["label"].str.replace("proposed", "non_robust"))
    got = A.paired_table(ref, nr, NON_ROBUST)
    assert (got[got["scheme"] == "IRS-M"]["verdict"] == HOLDS_CERTIFIED).all()     # non-robust below robust


def test_claims_are_decided_again_with_the_ablation_points_in_place():
    """3d (IRS-M below w/o IRS at D_m = 20) holds everywhere with the reference; with max-min rates above
    w/o IRS at p_m = 0 it no longer holds there, and the statement names that p_m."""
    ref = _fig3([1.0, 1.0, 0.5], [2.0, 2.0, 1.0])
    abl = _maxmin([1.0, 2.5, 0.5])
    sub = A.substituted(ref, abl, MAXMIN)
    assert len(sub) == len(ref)
    swapped = sub[(sub["deployment"] == "irs_m") & (sub["jammer_radius_m"] == 20.0) & (sub["jammer_power_dbm"] == 0.0)]
    assert swapped["rate_per_slot_worst_bps_hz"].item() == 2.5 and swapped["label"].item() == "proposed@irs_m"
    claims = A.redecided_claims(ref, abl, MAXMIN).set_index(["claim", "design"])
    assert claims.loc[("3d", "eq. (12) weights"), "holds_at"] == PMS
    assert claims.loc[("3d", "max-min"), "holds_at"] == [-40.0, 30.0]
    assert "0 dBm" in claims.loc[("3d", "max-min"), "statement"]
    # the margin of 3d (w/o IRS minus IRS-M) is 0.5 at best with max-min (at 30 dBm), 1.0 with eq. (12)
    assert claims.loc[("3d", "eq. (12) weights"), "largest_margin"] == pytest.approx(1.0)
    assert claims.loc[("3d", "max-min"), "smallest_margin"] == pytest.approx(-0.5)
    sentence = A.claims_sentence(A.redecided_claims(ref, abl, MAXMIN), MAXMIN)
    assert "3d holds at 3 points with the eq. (12) weights and at 2 with max-min" in sentence and "-0.500" in sentence


def test_the_sentence_is_computed_from_the_numbers():
    ref = _fig3([1.0, 1.0, 0.5], [2.0, 2.0, 1.0])
    one = A.ablation_sentence(A.paired_table(ref, _maxmin([1.1, 1.3, 0.6]), MAXMIN), MAXMIN)
    two = A.ablation_sentence(A.paired_table(ref, _maxmin([1.1, 1.7, 0.6]), MAXMIN), MAXMIN)
    assert "+0.300" in one and "+0.700" in two and one != two
    assert "max-min is above at 3 of 3 points (3 certified)" in one
    assert "no paired points" in A.ablation_sentence(None, MAXMIN)


def test_summary_sentence_counts_flagged_designs_and_names_the_largest():
    t = pd.DataFrame([{"sweep": "fig3", "point": p, "label": "proposed@irs_g", "rate": rate, "far_field": 2.0,
                       "exact": 2.0 * (1 + d), "exact_relative_difference": d,
                       "exact_differs": abs(d) > 0.05,
                       "far_field_certified": 1.999, "jammer_radius_m": 20.0, "jammer_power_dbm": 30.0,
                       "n_elements": 100,
                       "exclusion_radius_m": 4.53, "region_as_designed": True}
                      for p, d in (("a", 0.01), ("b", -0.2)) for rate in COMPARED_RATES])
    s = A.channel_model_summary(t)
    assert s.startswith("1 of 2 final designs") and "-20.0%" in s and "fig3/b" in s
    assert "within 0.0010 bit/s/Hz (0.1% of the value)" in s
    pts = A.channel_model_points(t).set_index("point")
    assert pts.loc["a", "differs"] == "" and pts.loc["b", "differs"] == "nominal, per-slot worst, static worst, MC mean"
    assert A.certified_discrepancy(t) == pytest.approx((0.001, 0.001 / 1.999))   # 2.0 against its own 1.999
