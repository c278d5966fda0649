"""A claim as data: the points that decide it, each condition's smallest margin, the deciding condition
and the sweep points each number is read from."""

from irs_lib.analysis.claims import Claim, fig3_claims, fig4_claims
from irs_lib.analysis.vocabulary import L_AXIS, METRIC, PM_AXIS, M, W
from tests.helpers.claims_tables import FIG3_PMS, fig3_base, fig3_summary, fig4_summary


def _by_id(claims) -> dict[str, Claim]:
    return {c.claim_id: c for c in claims}


def test_each_condition_keeps_its_smallest_margin_and_the_points_it_compares():
    claims = _by_id(fig3_claims(fig3_summary(fig3_base(), bound_gap=0.001)))
    c = claims["3d"]                     # IRS-M < w/o IRS at D_m = 20: w/o IRS ahead by 0.3, 0.3, 0.6, 0.4
    assert (c.axis, c.radius_m) == (PM_AXIS, 20.0)
    assert [x for x, _ in c.points] == list(FIG3_PMS)
    (t,) = c.tightest
    assert (t.x, t.n_points, t.condition.name) == (-40.0, 4, "IRS-M < w/o IRS")
    assert abs(t.condition.margin - 0.3) < 1e-12
    assert t.condition.points == (f"{M}_20.0_-40.0", f"{W}_20.0_-40.0")
    assert c.deciding == t
    # 3c compares the radii (no single D_m); 3b's last point is negated
    assert claims["3c"].radius_m is None and len(claims["3c"].tightest) == 3
    assert [x for x, _ in claims["3b"].points] == [FIG3_PMS[0], FIG3_PMS[-1]]
    assert claims["3b"].points[-1][1][0].name.startswith("not (")


def test_a_failing_condition_decides_before_a_smaller_holding_margin():
    df = fig4_summary()
    sel = (df["label"] == M) & (df["jammer_radius_m"] == 20.0) & (df["n_elements"] == 64)
    df.loc[sel, METRIC] = 1.0          # above w/o IRS (0.9) and above IRS-M's rate at L = 4 (0.8)
    c = _by_id(fig4_claims(df))["4d"]
    assert c.axis == L_AXIS and c.verdict == "partly"
    assert {t.condition.name: (t.x, t.condition.holds) for t in c.tightest} == {
        "IRS-M < w/o IRS": (64.0, False), "IRS-M below its rate at the smallest L": (64.0, False)}
    assert c.deciding.condition.name == "IRS-M below its rate at the smallest L"
    assert abs(c.deciding.condition.margin + 0.2) < 1e-12
    assert c.tightest[0].n_points == 5 and c.tightest[1].n_points == 4      # the trend starts at the second L
    # a summary without a point column: the numbers carry no point names
    assert c.deciding.condition.points == ()


def test_a_claim_without_points_has_no_deciding_condition():
    df = fig3_summary(fig3_base())
    c = _by_id(fig3_claims(df[df["label"] != M]))["3d"]
    assert c.points == () and c.tightest == () and c.deciding is None
    assert c.verdict == "no data"
