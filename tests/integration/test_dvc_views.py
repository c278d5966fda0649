"""DVC's own views of the pipeline, on the smoke profile in a copy of the repository: the sweep's metrics
(``dvc metrics show/diff``), its rate plot (``dvc plots show/diff``) and an experiment (``dvc exp run -S``,
``dvc exp show``).

To stay affordable the copy runs only ``sweep@fig3`` (it depends on no other stage), with Fig. 3's p_m axis
trimmed to two values before the first commit: 12 points, certified to a coarser tolerance
(tests/helpers/dvc.py). The experiment changes one of them.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from irs_lib.analysis.claims import fig3_claims
from irs_lib.analysis.vocabulary import METRIC, VERDICTS, G, M, W
from irs_lib.io.results import lower_bound_column, read_summary
from irs_lib.pipeline.sweep_metrics import POINT_METRICS
from tests.helpers.dvc import coarser_certification, run, smoke_repository, stages_run

pytestmark = [pytest.mark.pipeline, pytest.mark.slow]
AXIS = "  jammer_power_dbm: [-60.0, -40.0, -20.0, 0.0, 10.0, 20.0, 30.0, 40.0]\n"
TRIMMED, CHANGED = [-20.0, 30.0], [-20.0, 35.0]
METRICS = "results/fig3.metrics.json"
PLOT = "fig3_rate_vs_pm"
EXPERIMENT = "pm35"


def _trim_fig3(repo: Path) -> None:
    f = repo / "params" / "fig3.yaml"
    text = f.read_text()
    assert text.count(AXIS) == 1, "params/fig3.yaml's p_m axis moved: update AXIS"
    f.write_text(text.replace(AXIS, f"  jammer_power_dbm: {TRIMMED}\n"))
    coarser_certification(repo)


def _first_json(text: str):
    """The JSON document a ``dvc ... --json`` command prints (DVC may add a warning line after it)."""
    start = min(i for i in (text.find("{"), text.find("[")) if i >= 0)
    return json.JSONDecoder().raw_decode(text[start:])[0]


def _key(label: str, radius: float, pm: float, metric: str) -> str:
    return f"{label}.D{radius:g}.pm{pm:g}.{metric}"


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    """The copy after ``dvc repro sweep@fig3``, committed with its dvc.lock; what DVC showed then."""
    repo = smoke_repository(tmp_path_factory.mktemp("dvc_views") / "repo", _trim_fig3)
    log = run(["dvc", "repro", "sweep@fig3"], repo)
    run("git add -A && git commit -qm 'smoke results of Fig. 3'", repo)
    return {"repo": repo, "log": log, "metrics": json.loads((repo / METRICS).read_text()),
            "summary": read_summary(repo / "results" / "fig3.csv"),
            "show": _first_json(run(["dvc", "metrics", "show", "--json"], repo)),    # every declared metric
            "plot": _first_json(run(["dvc", "plots", "show", "--json", PLOT], repo))}


@pytest.fixture(scope="module")
def experiment(baseline):
    """``dvc exp run -S`` with one changed Fig. 3 value, then DVC's views of it; then an experiment that
    changes only a value sweep@fig3 does not read."""
    repo = baseline["repo"]
    log = run(["dvc", "exp", "run", "sweep@fig3", "-n", EXPERIMENT, "-S",
               f"params/fig3.yaml:sweep.jammer_power_dbm={json.dumps(CHANGED)}"], repo)
    views = {"log": log,
             "show": _first_json(run(["dvc", "exp", "show", "--json"], repo)),
             "metrics_diff": _first_json(run(["dvc", "metrics", "diff", "--json", "HEAD", EXPERIMENT], repo)),
             "metrics_diff_text": run(["dvc", "metrics", "diff", "HEAD", EXPERIMENT], repo),
             "plots_diff": _first_json(run(["dvc", "plots", "diff", "--json", "HEAD", EXPERIMENT, "--targets", PLOT],
                                           repo))}
    views["unrelated_log"] = run(["dvc", "exp", "run", "sweep@fig3", "-n", "fig4_only", "-S",
                                  "params/fig4.yaml:radio.jammer_power_dbm=16.0"], repo)
    return views


def test_the_sweep_writes_its_metrics_and_dvc_shows_them(baseline):
    """One key per point and rate, equal to the summary's numbers; the verdicts of claims 3a-3e as
    analysis.claims computes them from the same summary; `dvc metrics show` (no target: what dvc.yaml
    declares) reads the same file."""
    assert stages_run(baseline["log"]) == {"sweep@fig3"}
    m, summary = baseline["metrics"], baseline["summary"]
    assert len(summary) == 12 and set(m) == {G, M, W, "claims"}
    for _, row in summary.iterrows():
        point = m[row["label"]][f"D{row['jammer_radius_m']:g}"][f"pm{row['jammer_power_dbm']:g}"]
        assert point == {name: float(row[name]) for name in POINT_METRICS}, row["point"]
    assert m["claims"] == {c.claim_id: c.verdict for c in fig3_claims(summary)}
    assert sorted(m["claims"]) == ["3a", "3b", "3c", "3d", "3e"] and set(m["claims"].values()) <= set(VERDICTS)
    shown = baseline["show"][""]["data"][METRICS]["data"]
    assert shown == m
    assert shown[G]["D20"]["pm30"][METRIC] >= shown[G]["D20"]["pm30"][lower_bound_column(METRIC)]


def test_dvc_plots_the_rate_against_the_axis(baseline):
    """The plot of Fig. 3: x the p_m column, y the per-slot worst rate, one mark per point of the summary."""
    (plot,) = baseline["plot"]["data"][PLOT]
    enc = plot["content"]["encoding"]
    assert enc["x"]["field"] == "jammer_power_dbm" and enc["y"]["field"] == METRIC
    values = plot["content"]["data"]["values"]
    assert len(values) == len(baseline["summary"])
    assert sorted((float(v["jammer_power_dbm"]), float(v[METRIC])) for v in values) == sorted(
        zip(baseline["summary"]["jammer_power_dbm"], baseline["summary"][METRIC]))


def test_an_experiment_reruns_only_what_the_change_touches(experiment):
    """The changed p_m reruns sweep@fig3, and inside it only its six new points (3 schemes x 2 radii); an
    experiment that changes only params/fig4.yaml runs nothing for sweep@fig3."""
    log = experiment["log"]
    assert stages_run(log) == {"sweep@fig3"}, log
    assert re.search(r"fig3: 12 points \(6 computed, 6 reused; 0 damaged; 0 failed; 0 retried\)", log), log
    assert stages_run(experiment["unrelated_log"]) == set(), experiment["unrelated_log"]


def test_dvc_exp_show_lists_the_experiment(experiment):
    exps = [e for rev in experiment["show"] for e in (rev.get("experiments") or [])]
    (exp,) = [e for e in exps if e.get("name") == EXPERIMENT]
    data = exp["revs"][0]["data"]
    assert data["params"]["params/fig3.yaml"]["data"]["sweep"]["jammer_power_dbm"] == CHANGED
    points = data["metrics"][METRICS]["data"][G]["D20"]
    assert set(points) == {"pm-20", "pm35"} and METRIC in points["pm35"]


def test_dvc_metrics_diff_names_the_changed_metrics(experiment):
    """Between the commit and the experiment: the p_m = 30 points' metrics are gone, the p_m = 35 ones new,
    the unchanged p_m = -20 points (reused, same bytes) are not listed."""
    diff = experiment["metrics_diff"][METRICS]
    for label in (G, M, W):
        for radius in (0, 20):
            for metric in POINT_METRICS:
                old, new = _key(label, radius, 30, metric), _key(label, radius, 35, metric)
                assert diff[old]["new"] is None and diff[old]["old"] is not None, old
                assert diff[new]["old"] is None and diff[new]["new"] is not None, new
    assert not [k for k in diff if ".pm-20." in k], diff
    assert _key(G, 20, 35, METRIC) in experiment["metrics_diff_text"]


def test_dvc_plots_diff_overlays_both_revisions(experiment):
    (plot,) = experiment["plots_diff"]["data"][PLOT]
    assert plot["revisions"] == ["HEAD", EXPERIMENT]
    marks = {(v["rev"], float(v["jammer_power_dbm"])) for v in plot["content"]["data"]["values"]}
    assert marks == {("HEAD", -20.0), ("HEAD", 30.0), (EXPERIMENT, -20.0), (EXPERIMENT, 35.0)}
