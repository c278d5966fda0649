"""The sweep's metrics file for DVC: one key per point and rate, named by the axes the sweep varies, the
verdicts of the claims the sweep decides (from irs_lib.analysis.claims), written byte-stable."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from irs_lib.analysis.claims import fig3_claims, fig4_claims, jammers_claims, phase_bits_claims
from irs_lib.analysis.vocabulary import METRIC, G, M, W, is_holding
from irs_lib.config.loading import load_params
from irs_lib.core.errors import ConfigError
from irs_lib.io.results import lower_bound_column
from irs_lib.pipeline.sweep_metrics import CLAIMS_KEY, POINT_METRICS, sweep_metrics, write_sweep_metrics
from tests.conftest import PARAMS
from tests.helpers.claims_tables import (
    FIG3_PMS,
    fig3_base,
    fig3_summary,
    fig4_summary,
    jammers_summary,
    phase_bits_summary,
)

OTHER_RATES = [m for m in POINT_METRICS if m not in (METRIC, lower_bound_column(METRIC))]


def _with_rates(df: pd.DataFrame) -> pd.DataFrame:
    """Every rate column of the metrics file, each a distinct function of the per-slot worst rate."""
    df = df.copy()
    for i, name in enumerate(OTHER_RATES):
        df[name] = df[METRIC] + 0.25 * (i + 1)
    return df


@pytest.fixture
def fig3():
    return load_params(PARAMS / "fig3.yaml"), _with_rates(fig3_summary(fig3_base(), bound_gap=0.01))


def test_every_point_and_rate_of_fig3_has_its_key(fig3, tmp_path):
    params, summary = fig3
    m = sweep_metrics(params, summary, tmp_path)
    assert set(m) == {G, M, W, CLAIMS_KEY}
    assert set(m[G]) == {"D0", "D20"} and set(m[G]["D20"]) == {f"pm{pm:g}" for pm in FIG3_PMS}
    for _, row in summary.iterrows():
        point = m[row["label"]][f"D{row['jammer_radius_m']:g}"][f"pm{row['jammer_power_dbm']:g}"]
        assert point == {name: row[name] for name in POINT_METRICS}
    assert m[M]["D20"]["pm40"][METRIC] == 0.4 and m[M]["D20"]["pm40"][lower_bound_column(METRIC)] == 0.4 - 0.01


def test_the_claims_are_the_analysis_verdicts(fig3, tmp_path):
    """Fig. 3's claims 3a-3e with the verdicts irs_lib.analysis.claims computes; the table puts IRS-M below
    w/o IRS at D_m = 20 (3d holds), and lifting IRS-M above it makes 3d fail."""
    params, summary = fig3
    claims = sweep_metrics(params, summary, tmp_path)[CLAIMS_KEY]
    assert claims == {c.claim_id: c.verdict for c in fig3_claims(summary)}
    assert sorted(claims) == ["3a", "3b", "3c", "3d", "3e"]
    assert is_holding(claims["3d"])
    values = fig3_base()
    values[(M, 20.0)] = [v + 10 for v in values[(M, 20.0)]]         # IRS-M now above w/o IRS at D_m = 20
    assert not is_holding(sweep_metrics(params, _with_rates(fig3_summary(values, bound_gap=0.01)),
                                        tmp_path)[CLAIMS_KEY]["3d"])


def test_fig4_points_are_named_by_l(tmp_path):
    params = load_params(PARAMS / "fig4.yaml")
    summary = _with_rates(fig4_summary(jammer_power_dbm=15.0))
    m = sweep_metrics(params, summary, tmp_path)
    assert set(m[G]["D0"]) == {"L4", "L16", "L36", "L64", "L100"} and set(m[W]["D20"]) == {"L0"}
    assert m[M]["D20"]["L100"][METRIC] == 0.4
    assert m[CLAIMS_KEY] == {c.claim_id: c.verdict for c in fig4_claims(summary)}


def test_phase_bits_points_are_named_by_their_bits(tmp_path):
    """The b-bit phases' sweep: a level b1 .. b3, bc (continuous) under each IRS scheme's D_m, none without
    IRS (no phases), and its claims Ba-Bb."""
    params = load_params(PARAMS / "phase_bits.yaml")
    summary = _with_rates(phase_bits_summary())
    m = sweep_metrics(params, summary, tmp_path)
    assert set(m) == {G, M, "quantised@irs_g", "quantised@irs_m", W, CLAIMS_KEY}
    assert set(m[G]["D20"]) == {"b1", "b2", "b3", "bc"} and set(m["quantised@irs_m"]["D0"]) == {"b1", "b2", "b3"}
    assert m[G]["D0"]["bc"][METRIC] == 3.4 and m[W]["D20"][METRIC] == 1.2
    assert m[CLAIMS_KEY] == {c.claim_id: c.verdict for c in phase_bits_claims(summary)} == {
        "Ba": "holds, certified", "Bb": "holds, certified"}


def test_jammers_points_are_named_by_k(tmp_path):
    """The K jammers' sweep: a level K1 .. K3 under each scheme's D_m (w/o IRS too: it is jammed), and its
    claims Ja-Jb."""
    params = load_params(PARAMS / "jammers.yaml")
    summary = _with_rates(jammers_summary())
    m = sweep_metrics(params, summary, tmp_path)
    assert set(m) == {G, M, W, CLAIMS_KEY}
    assert set(m[G]["D20"]) == set(m[W]["D20"]) == {"K1", "K2", "K3"}
    assert m[G]["D20"]["K3"][METRIC] == 0.71 and m[W]["D20"]["K1"][METRIC] == 1.18
    assert m[CLAIMS_KEY] == {c.claim_id: c.verdict for c in jammers_claims(summary)} == {
        "Ja": "holds, certified", "Jb": "holds, certified"}


def test_a_sweep_without_claims_of_its_own_and_a_failed_point(fig3, tmp_path):
    """An ablation of Fig. 3's file decides no paper claim by itself; a failed point says so instead of rates."""
    _, summary = fig3
    params = load_params(PARAMS / "ablation_non_robust_pm.yaml")
    summary.loc[0, "status"] = "failed"
    m = sweep_metrics(params, summary, tmp_path)
    assert CLAIMS_KEY not in m
    first = summary.iloc[0]
    assert m[first["label"]][f"D{first['jammer_radius_m']:g}"][f"pm{first['jammer_power_dbm']:g}"] == {
        "status": "failed"}


def test_two_points_with_one_key_are_refused(fig3, tmp_path):
    params, summary = fig3
    twice = pd.concat([summary, summary.iloc[[0]]], ignore_index=True)
    with pytest.raises(ConfigError, match=r"share the metrics key proposed@irs_g\.D0\.pm-40"):
        sweep_metrics(params, twice, tmp_path)


def test_written_from_the_summary_csv_byte_stable(fig3, tmp_path):
    params, summary = fig3
    summary = summary.assign(scheme="proposed", deployment="", irs_lx=0, irs_lz=0, jammer_power_dbm=[
        2.5 if pm == 0 else pm for pm in summary["jammer_power_dbm"]])
    csv = tmp_path / "fig3.csv"
    summary.to_csv(csv, index=False)
    a = write_sweep_metrics(tmp_path / "a.json", params, csv, tmp_path).read_bytes()
    b = write_sweep_metrics(tmp_path / "b.json", params, csv, tmp_path).read_bytes()
    assert a == b
    m = json.loads(a)
    assert "pm2p5" in m[G]["D0"] and "pm0" not in m[G]["D0"]          # a dot in a value would read as a level
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "b.json", "fig3.csv"]
