"""The channel-model cache (irs_lib.pipeline.channel_model_cache): one saved design under both channel
models, every design of the sweeps with per-point reuse, and the cache key's hash of the code that
builds the rows (exactly that code: plotting and prose edits reuse every cached point)."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from irs_lib.design.baseline import baseline_solution
from irs_lib.evaluation.channel_models import COMPARED_RATES, comparison_system
from irs_lib.evaluation.evaluate import evaluate
from irs_lib.io.solution import METRICS_FILE, save_solution
from irs_lib.model.exact import closest_element_distances_m
from irs_lib.pipeline import channel_model_cache as C
from irs_lib.pipeline.reuse import KEY_FILE, PACKAGE_DIR, fingerprinted_modules
from tests.conftest import IRS_G, IRS_M, system_for
from tests.helpers.claims_tables import summary_row
from tests.helpers.imports import closure, import_graph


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
    rows = {r["rate"]: r for r in C.channel_model_point(tmp_path / "pt")}
    assert list(rows) == list(COMPARED_RATES) and all(r["region_as_designed"] for r in rows.values())
    # the nominal rate involves no search: the far-field value is the certified evaluator's own
    assert np.isclose(rows["rate_nominal_bps_hz"]["far_field"], ev.rate_nominal_bps_hz, rtol=1e-12)
    assert rows["rate_nominal_bps_hz"]["far_field_certified"] == ev.rate_nominal_bps_hz
    assert np.isclose(rows["rate_mc_mean_bps_hz"]["far_field"], ev.rate_mc_mean_bps_hz, rtol=1e-12)
    for name in ("rate_per_slot_worst_bps_hz", "rate_static_worst_bps_hz"):
        assert rows[name]["far_field"] >= rows[name]["far_field_certified_lower_bound"] - 1e-12
    for r in rows.values():
        assert np.isclose(r["exact_relative_difference"], (r["exact"] - r["far_field"]) / abs(r["far_field"]))
        assert r["exact_differs"] == (abs(r["exact_relative_difference"]) > 0.05)


@pytest.mark.slow
def test_irs_m_is_compared_on_a_region_that_keeps_the_jammer_off_every_element(tmp_path):
    """IRS-M lies inside the hemisphere: the far-field region admits positions on the far elements,
    the comparison region none within r_min of any element; its certified worst cases and Monte Carlo
    mean are for another region, so they are not shown. (A 3 x 3 array, whose far elements the far-field region
    reaches already, certified to 1e-2 bit/s/Hz, not the profile's 1e-3: the static worst cases of the design are
    most of the test's time, 14 s at 4 x 4 against 1.4 s, and their precision is not what it checks.)"""
    lx = lz = 3
    params, s = sp = system_for("smoke.yaml", f"scenario.irs.position_m={IRS_M}", "scenario.jammer_radius_m=20",
                                f"scenario.irs.lx={lx}", f"scenario.irs.lz={lz}",
                                "evaluation.certify_tolerance_bps_hz=0.01")
    r_min = s.jammer_irs_min_distance_m
    assert closest_element_distances_m(s).min() < r_min         # the designs' region: an element is reachable
    compared = comparison_system(s)
    assert closest_element_distances_m(compared).min() >= r_min - 1e-12
    assert compared.jammer_irs_min_distance_m == pytest.approx(r_min + np.hypot(lx - 1, lz - 1) * s.element_spacing_m)
    _saved_point(tmp_path / "pt", sp)
    rows = {r["rate"]: r for r in C.channel_model_point(tmp_path / "pt")}
    assert not any(r["region_as_designed"] for r in rows.values())
    assert np.isnan(rows["rate_per_slot_worst_bps_hz"]["far_field_certified"])
    assert np.isnan(rows["rate_mc_mean_bps_hz"]["far_field_certified"])
    assert not np.isnan(rows["rate_nominal_bps_hz"]["far_field_certified"])


@pytest.mark.slow
def test_channel_model_sweep_reuses_a_point_until_its_key_changes(tmp_path, monkeypatch):
    res = tmp_path / "results"
    coarse = "evaluation.certify_tolerance_bps_hz=0.01"         # the reuse is checked, not the brackets
    sps = {"irs_g": system_for("smoke.yaml", f"scenario.irs.position_m={IRS_G}", "scenario.jammer_radius_m=20", coarse),
           "irs_m": system_for("smoke.yaml", f"scenario.irs.position_m={IRS_M}", "scenario.jammer_radius_m=20", coarse)}
    rows = []
    for dep, sp in sps.items():
        row = summary_row(f"proposed@{dep}", dep, 20.0, 30.0, 1.0)
        _saved_point(res / "fig2" / row["point"], sp)
        rows.append(row)
    rows.append(summary_row("no_irs", "", 20.0, 30.0, 1.0))               # no IRS: left out
    pd.DataFrame(rows).to_csv(res / "fig2.csv", index=False)
    first = C.channel_model_sweep(res, ["fig2"], workers=1, progress=False)
    assert first.attrs == {"computed": 2, "reused": 0} and len(first) == 2 * len(COMPARED_RATES)
    again = C.channel_model_sweep(res, ["fig2"], workers=1, progress=False)
    assert again.attrs == {"computed": 0, "reused": 2}
    pd.testing.assert_frame_equal(first, again)
    key_file = res / "fig2" / rows[0]["point"] / KEY_FILE
    key_file.write_text(json.dumps({"key": "k2", "files": {}}))    # the point was recomputed
    assert C.channel_model_sweep(res, ["fig2"], workers=1, progress=False).attrs == {"computed": 1, "reused": 1}
    # the code that builds the rows changed: every point again
    monkeypatch.setattr(C, "row_code_hash", lambda: "another version")
    assert C.channel_model_sweep(res, ["fig2"], workers=1, progress=False).attrs == {"computed": 2, "reused": 0}
    monkeypatch.undo()
    # a point gone from the sweep leaves no cache behind
    pd.DataFrame(rows[1:]).to_csv(res / "fig2.csv", index=False)
    C.channel_model_sweep(res, ["fig2"], workers=1, progress=False)
    assert sorted(p.stem for p in (res / C.CHANNEL_MODEL_DIR / "fig2").glob("*.json")) == [rows[1]["point"]]


def test_the_row_code_is_the_cache_and_what_it_imports_outside_the_fingerprint():
    """ROW_CODE lists exactly the modules behind the cached rows that code_fingerprint() leaves out:
    the cache module and every module it imports, directly or not, outside the fingerprint (package
    __init__ files, all empty, aside). No figure and no analysis (prose, vocabulary) is among them."""
    graph, _ = import_graph()
    fingerprinted = {f.relative_to(PACKAGE_DIR).as_posix() for f in fingerprinted_modules()}
    needed = set()
    for mod in closure(graph, ["irs_lib.pipeline.channel_model_cache"]):
        path = PACKAGE_DIR.parent / Path(*mod.split("."))
        path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
        rel = path.relative_to(PACKAGE_DIR).as_posix()
        if rel in fingerprinted:
            continue
        if path.name == "__init__.py":
            assert not path.read_text().strip(), rel
            continue
        needed.add(rel)
    assert needed == set(C.ROW_CODE)
    assert not [r for r in C.ROW_CODE if r.startswith(("figures/", "analysis/"))]


def test_the_row_code_hash_follows_every_row_module_and_nothing_else(tmp_path, monkeypatch):
    pkg = tmp_path / "irs_lib"
    for rel in (*C.ROW_CODE, "figures/ablations.py", "analysis/ablations.py", "analysis/vocabulary.py"):
        (pkg / rel).parent.mkdir(parents=True, exist_ok=True)
        (pkg / rel).write_text("x = 1\n")
    monkeypatch.setattr(C, "PACKAGE_DIR", pkg)
    base = C.row_code_hash()
    for rel in ("figures/ablations.py", "analysis/ablations.py", "analysis/vocabulary.py"):   # a colour, a sentence
        (pkg / rel).write_text("x = 2\n")
        assert C.row_code_hash() == base, rel
    for rel in C.ROW_CODE:
        (pkg / rel).write_text("x = 2\n")
        assert C.row_code_hash() != base, rel
        (pkg / rel).write_text("x = 1\n")
    assert C.row_code_hash() == base


def test_channel_model_sweep_submits_the_longest_design_first(tmp_path, monkeypatch):
    """The designs go to the pool by expected_cost, not in the sweeps' order: the IRS-M design (the IRS inside
    the jammer's reach) before the IRS-G one listed above it."""
    res = tmp_path / "results"
    rows = []
    for dep, irs in (("irs_g", IRS_G), ("irs_m", IRS_M)):
        row = summary_row(f"proposed@{dep}", dep, 20.0, 30.0, 1.0)
        params, s = system_for("smoke.yaml", f"scenario.irs.position_m={irs}", "scenario.jammer_radius_m=20")
        save_solution(res / "fig2" / row["point"], baseline_solution(s), params, s)
        (res / "fig2" / row["point"] / KEY_FILE).write_text(json.dumps({"key": dep, "files": {}}))
        rows.append(row)
    pd.DataFrame(rows).to_csv(res / "fig2.csv", index=False)
    submitted = []

    def job(point_dir, *rest):
        submitted.append(Path(point_dir).name)
        return []

    monkeypatch.setattr(C, "_channel_model_job", job)
    monkeypatch.setattr(C, "make_executor", lambda workers, scheduler: (None, lambda fn, *a: fn(*a), lambda f: f))
    monkeypatch.setattr(C, "close_executor", lambda ex: None)
    C.channel_model_sweep(res, ["fig2"], workers=1, progress=False)
    assert submitted == [rows[1]["point"], rows[0]["point"]]
