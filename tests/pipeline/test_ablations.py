"""The ablations of the paper's choices (irs_lib.pipeline.ablations): pairing two sweeps, the verdicts
and claims decided again with the ablation's points, the computed sentences, and the spherical-wave
re-evaluation of saved designs with its per-point reuse."""

import json

import numpy as np
import pandas as pd
import pytest

from irs_lib.design.baseline import baseline_solution
from irs_lib.evaluation.channel_models import COMPARED_RATES, comparison_system
from irs_lib.evaluation.evaluate import evaluate
from irs_lib.io.solution import METRICS_FILE, save_solution
from irs_lib.model.spherical import closest_element_distances_m
from irs_lib.pipeline import ablations as A
from irs_lib.pipeline.claims import FAILS, HOLDS_BRACKET, HOLDS_CERTIFIED, PM_AXIS
from irs_lib.pipeline.sweeps import KEY_FILE
from tests.conftest import IRS_G, IRS_M, system_for

MAXMIN = A.ABLATION_BY_NAME["maxmin_pm"]
NON_ROBUST = A.ABLATION_BY_NAME["non_robust_pm"]
PMS = [-40.0, 0.0, 30.0]


def _row(label, dep, radius, pm, rate, lb=None):
    scheme = label.split("@")[0]
    return {"point": f"{label}_D{radius:g}_pm{pm:g}", "label": label, "scheme": scheme, "deployment": dep,
            "jammer_radius_m": radius, "jammer_power_dbm": pm, "irs_lx": 10 if dep else 0, "irs_lz": 10 if dep else 0,
            "n_elements": 100 if dep else 0, "status": "converged", "rate_per_slot_worst_bps_hz": rate,
            "rate_per_slot_worst_lower_bound_bps_hz": rate - 0.001 if lb is None else lb}


def _fig3(m_rates, w_rates, g_rate=3.0):
    """A synthetic Fig. 3 summary at D_m = 0 and 20 (IRS-G, IRS-M, w/o IRS) over PMS."""
    rows = []
    for radius in (0.0, 20.0):
        for pm, rm, rw in zip(PMS, m_rates, w_rates):
            rows += [_row("proposed@irs_g", "irs_g", radius, pm, g_rate), _row("proposed@irs_m", "irs_m", radius, pm, rm),
                     _row("no_irs", "", radius, pm, rw)]
    return pd.DataFrame(rows)


def _maxmin(m_rates, g_rate=3.0):
    rows = []
    for pm, rm in zip(PMS, m_rates):
        rows += [_row("proposed@irs_g", "irs_g", 20.0, pm, g_rate), _row("proposed@irs_m", "irs_m", 20.0, pm, rm)]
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


def _saved_point(folder, system_params, key="k1"):
    params, s = system_params
    sol = baseline_solution(s)
    save_solution(folder, sol, params, s)
    ev = evaluate(sol, s, params.evaluation)
    (folder / METRICS_FILE).write_text(json.dumps(ev.metrics()))
    (folder / KEY_FILE).write_text(json.dumps({"key": key, "files": {}}))
    return ev


def test_channel_models_of_a_saved_design(tmp_path):
    """IRS-G: the comparison region is the design's own, so the point's certified values stand beside
    the sampled ones, and the found worst case is never below the certified lower bound."""
    sp = system_for("smoke.yaml", f"scenario.irs.position_m={IRS_G}", "scenario.jammer_radius_m=20")
    ev = _saved_point(tmp_path / "pt", sp)
    rows = {r["rate"]: r for r in A.channel_model_point(tmp_path / "pt")}
    assert list(rows) == list(COMPARED_RATES) and all(r["region_as_designed"] for r in rows.values())
    # the nominal rate involves no search: the far-field value is the certified evaluator's own
    assert np.isclose(rows["rate_nominal_bps_hz"]["far_field"], ev.rate_nominal_bps_hz, rtol=1e-12)
    assert rows["rate_nominal_bps_hz"]["far_field_certified"] == ev.rate_nominal_bps_hz
    assert np.isclose(rows["rate_mc_mean_bps_hz"]["far_field"], ev.rate_mc_mean_bps_hz, rtol=1e-12)
    for name in ("rate_per_slot_worst_bps_hz", "rate_static_worst_bps_hz"):
        assert rows[name]["far_field"] >= rows[name]["far_field_certified_lower_bound"] - 1e-12
    for r in rows.values():
        assert np.isclose(r["spherical_relative_difference"], (r["spherical"] - r["far_field"]) / abs(r["far_field"]))
        assert r["spherical_differs"] == (abs(r["spherical_relative_difference"]) > 0.05)


def test_irs_m_is_compared_on_a_region_that_keeps_the_jammer_off_every_element(tmp_path):
    """IRS-M lies inside the hemisphere: the far-field region admits positions on the far elements,
    the comparison region none within r_min of any element; its certified worst cases and Monte Carlo
    mean are for another region, so they are not shown."""
    params, s = sp = system_for("smoke.yaml", f"scenario.irs.position_m={IRS_M}", "scenario.jammer_radius_m=20",
                                "scenario.irs.lx=4", "scenario.irs.lz=4")
    r_min = s.jammer_irs_min_distance_m
    assert closest_element_distances_m(s).min() < r_min                    # the designs' region: an element is reachable
    compared = comparison_system(s)
    assert closest_element_distances_m(compared).min() >= r_min - 1e-12
    assert compared.jammer_irs_min_distance_m == pytest.approx(r_min + np.sqrt(2) * 3 * s.element_spacing_m)
    _saved_point(tmp_path / "pt", sp)
    rows = {r["rate"]: r for r in A.channel_model_point(tmp_path / "pt")}
    assert not any(r["region_as_designed"] for r in rows.values())
    assert np.isnan(rows["rate_per_slot_worst_bps_hz"]["far_field_certified"]) and np.isnan(rows["rate_mc_mean_bps_hz"]["far_field_certified"])
    assert not np.isnan(rows["rate_nominal_bps_hz"]["far_field_certified"])


def test_channel_model_sweep_reuses_a_point_until_its_key_changes(tmp_path, monkeypatch):
    res = tmp_path / "results"
    sps = {"irs_g": system_for("smoke.yaml", f"scenario.irs.position_m={IRS_G}", "scenario.jammer_radius_m=20"),
           "irs_m": system_for("smoke.yaml", f"scenario.irs.position_m={IRS_M}", "scenario.jammer_radius_m=20")}
    rows = []
    for dep, sp in sps.items():
        row = _row(f"proposed@{dep}", dep, 20.0, 30.0, 1.0)
        _saved_point(res / "fig2" / row["point"], sp)
        rows.append(row)
    rows.append(_row("no_irs", "", 20.0, 30.0, 1.0))               # no IRS: left out
    pd.DataFrame(rows).to_csv(res / "fig2.csv", index=False)
    first = A.channel_model_sweep(res, ["fig2"], workers=1, progress=False)
    assert first.attrs == {"computed": 2, "reused": 0} and len(first) == 2 * len(COMPARED_RATES)
    again = A.channel_model_sweep(res, ["fig2"], workers=1, progress=False)
    assert again.attrs == {"computed": 0, "reused": 2}
    pd.testing.assert_frame_equal(first, again)
    key_file = res / "fig2" / rows[0]["point"] / KEY_FILE
    key_file.write_text(json.dumps({"key": "k2", "files": {}}))    # the point was recomputed
    assert A.channel_model_sweep(res, ["fig2"], workers=1, progress=False).attrs == {"computed": 1, "reused": 1}
    # the code that builds the rows changed: every point again
    monkeypatch.setattr(A, "row_code_hash", lambda: "another version")
    assert A.channel_model_sweep(res, ["fig2"], workers=1, progress=False).attrs == {"computed": 2, "reused": 0}
    monkeypatch.undo()
    # a point gone from the sweep leaves no cache behind
    pd.DataFrame(rows[1:]).to_csv(res / "fig2.csv", index=False)
    A.channel_model_sweep(res, ["fig2"], workers=1, progress=False)
    assert sorted(p.stem for p in (res / A.CHANNEL_MODEL_DIR / "fig2").glob("*.json")) == [rows[1]["point"]]


def test_summary_sentence_counts_flagged_designs_and_names_the_largest():
    t = pd.DataFrame([{"sweep": "fig3", "point": p, "label": "proposed@irs_g", "rate": rate, "far_field": 2.0,
                       "spherical": 2.0 * (1 + d), "spherical_relative_difference": d, "spherical_differs": abs(d) > 0.05,
                       "far_field_certified": 1.999, "jammer_radius_m": 20.0, "jammer_power_dbm": 30.0, "n_elements": 100,
                       "exclusion_radius_m": 4.53, "region_as_designed": True}
                      for p, d in (("a", 0.01), ("b", -0.2)) for rate in COMPARED_RATES])
    s = A.channel_model_summary(t)
    assert s.startswith("1 of 2 final designs") and "-20.0%" in s and "fig3/b" in s and "0.0010 bit/s/Hz (0.1% of the value)" in s
    pts = A.channel_model_points(t).set_index("point")
    assert pts.loc["a", "differs"] == "" and pts.loc["b", "differs"] == "nominal, per-slot worst, static worst, MC mean"
    assert A.search_excess(t) == pytest.approx((0.001, 0.001 / 1.999))         # found 2.0 against certified 1.999
