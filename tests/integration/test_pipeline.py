"""The DVC pipeline end to end on the smoke profile, in a copy of the repository (some axes trimmed, worst cases
certified to a coarser tolerance: see _trim).

Runs every stage (sweeps, notebooks, report), then checks: every output exists; a second
`dvc repro` runs nothing; the results can be pushed to a DVC remote and pulled into a fresh clone
that then has nothing to run; DVC's own views (the sweep's metrics, `dvc metrics show/diff`, its rate plot,
`dvc plots show/diff`, an experiment: `dvc exp run -S`, `dvc exp show`); changing one sweep value reruns only that
figure's stages and the ablations that extend it (and only their new points); damaged point files are found by
name and recomputed; the ablations run end to end; the report is a working web
page (headless Chromium: every figure loaded, every link resolves, every anchor of the table of contents
and every claim's anchor scrolls its element into view, and at a 1400 px window the page is no wider
than the window).
"""

import ast
import json
import re
import shlex
import shutil
import subprocess
from html import escape, unescape
from pathlib import Path

import nbformat
import pandas as pd
import pytest
import yaml
from matplotlib.image import imread

from irs_lib.analysis.ablations import ABLATIONS, ablations_from_results
from irs_lib.analysis.claims import EXACT, FAR_FIELD, fig3_claims, paper_claims
from irs_lib.analysis.claims_map import claims_maps_by_model
from irs_lib.analysis.vocabulary import METRIC, VERDICTS, G, M, W
from irs_lib.evaluation.channel_models import COMPARED_RATES
from irs_lib.io.results import lower_bound_column, read_summary
from irs_lib.pipeline.report import build_report
from irs_lib.pipeline.sweep_metrics import POINT_METRICS
from irs_lib.pipeline.sweeps import damaged_files
from tests.helpers.dvc import coarser_certification, smoke_repository
from tests.helpers.dvc import dvc_env as _env
from tests.helpers.dvc import run as _run
from tests.helpers.dvc import stages_run as _stages_run

pytestmark = [pytest.mark.pipeline, pytest.mark.slow]
FIGS = ["fig2_trajectories", "fig3_rate_vs_pm", "fig4_rate_vs_L", "convergence", "robustness", "claims_map",
        "ablations", "phase_bits", "jammers"]
ABLATION_SWEEPS = ["ablation_maxmin_pm", "ablation_maxmin_L", "ablation_non_robust_pm", "ablation_cascade"]
EXACT_SWEEPS = ["exact_fig2", "exact_fig3", "exact_fig4"]     # the figures on the exact channel (fig4's trimmed too)
CERTIFIED_SWEEPS = ["fig2", "fig3", "fig4", "robustness", "ablation_maxmin_pm", "ablation_maxmin_L",
                    "ablation_non_robust_pm", "phase_bits"] + EXACT_SWEEPS


# Fig. 4's L axis (and the max-min ablation's, which extends it) up to 3 x 3 in this copy: its 4 x 4 to 10 x 10
# points took most of those sweeps' point time (an IRS-M point at D_m = 20 on the exact channel: 11.4 s at 4 x 4,
# 4.2 s at 3 x 3), and L = 100 is tested apart (tests/solvers, tests/evaluation); the pipeline's mechanics are
# the same for any axis
L_AXIS = "  irs_elements: [[2, 2], [4, 4], [6, 6], [8, 8], [10, 10]]\n"
L_AXIS_TRIMMED = "  irs_elements: [[2, 2], [3, 3]]\n"


# the b-bit phases' sweep takes its array from the profile (2 x 2 here); its b axis is trimmed to 3 bits and
# continuous in this copy (14 points instead of 30, the D_m = 20 ones most of the cost), which still decides
# both its claims (Ba at b = 3, Bb); the mechanics are the same for any b
BITS_AXIS = "  phase_bits: [1, 2, 3, null]\n"
BITS_AXIS_TRIMMED = "  phase_bits: [3, null]\n"


# Fig. 3's p_m axis (and so those of exact_fig3 and the two p_m ablations, which extend it) at its two ends in this
# copy, noise- and jamming-limited: 12 points instead of 48, and four instead of 16 per ablation; claim 3b (a
# crossover between the lowest and the highest p_m) still has both. The sweep-value change below moves the top end.
PM_AXIS = "  jammer_power_dbm: [-60.0, -40.0, -20.0, 0.0, 10.0, 20.0, 30.0, 40.0]\n"
PM_AXIS_TRIMMED = "  jammer_power_dbm: [-60.0, 40.0]\n"
PM_CHANGED = [-60.0, 35.0]       # the experiment below: the top end moved
EXPERIMENT = "pm35"
FIG3_METRICS = "results/fig3.metrics.json"
FIG3_PLOT = "fig3_rate_vs_pm"


# the robustness sweep's admissible jammer-IRS distances at their two ends in this copy: each distance that changes
# a design's region is a certified re-evaluation of that design (most of the sweep's time); the figure's panel and
# the report's table take any number of them
DISTANCE_AXIS = "  min_irs_distance_m: [0.25, 0.5, 1.0, 2.0, 5.0]\n"
DISTANCE_AXIS_TRIMMED = "  min_irs_distance_m: [0.25, 5.0]\n"


def _trim(repo) -> None:
    for name, axis, trimmed in (("fig4", L_AXIS, L_AXIS_TRIMMED), ("phase_bits", BITS_AXIS, BITS_AXIS_TRIMMED),
                                ("fig3", PM_AXIS, PM_AXIS_TRIMMED),
                                ("robustness", DISTANCE_AXIS, DISTANCE_AXIS_TRIMMED)):
        f = repo / "params" / f"{name}.yaml"
        text = f.read_text()
        assert text.count(axis) == 1, f"params/{name}.yaml's axis moved: update {axis.strip()!r} here"
        f.write_text(text.replace(axis, trimmed))
    coarser_certification(repo)


@pytest.fixture(scope="module")
def repo(tmp_path_factory):
    dst = smoke_repository(tmp_path_factory.mktemp("pipeline") / "repo", _trim)
    log = _run(["dvc", "repro"], dst)
    return dst, log


def test_every_output_exists(repo):
    dst, log = repo
    assert {"sweep@fig2", "sweep@fig3", "sweep@fig4", "sweep@robustness", "sweep@phase_bits", "sweep@jammers", "report",
            "claims_map", "channel_models", "ablations"} | {f"sweep@{a}" for a in ABLATION_SWEEPS + EXACT_SWEEPS} | {
        f"notebook@{f}" for f in FIGS if f not in ("claims_map", "ablations")} <= _stages_run(log)
    for name in (["fig2", "fig3", "fig4", "robustness", "channel_models", "phase_bits", "jammers"] + ABLATION_SWEEPS
                 + EXACT_SWEEPS):
        assert (dst / "results" / f"{name}.csv").is_file()
    for fig in FIGS:
        for ext in ("png", "pdf", "svg"):
            assert (dst / "reports" / "figures" / f"{fig}.{ext}").stat().st_size > 1000
        assert (dst / "reports" / "notebooks" / f"{fig}.ipynb").is_file()
    assert (dst / "reports" / "report.html").stat().st_size > 10000
    # every fig2 run carries its recording
    assert len(list((dst / "results" / "fig2").glob("*/run.rrd"))) == 6


def test_every_point_is_certified_within_the_tolerance(repo):
    """The bracket of every point of every figure, per slot (averaged) and static, is at most the
    tolerance; with D_m = 0 it is exactly zero."""
    dst, _ = repo
    for name in CERTIFIED_SWEEPS:
        df = pd.read_csv(dst / "results" / f"{name}.csv")
        assert (df["status"] != "failed").all() and df["certify_converged"].all(), name
        for col in ("per_slot_bracket_width_bps_hz", "static_bracket_width_bps_hz"):
            assert (df[col] >= 0).all() and (df[col] <= df["certify_tolerance_bps_hz"] + 1e-12).all(), (name, col)
            assert (df.loc[df["jammer_radius_m"] == 0, col] == 0).all(), (name, col)


def test_the_jammers_sweep_is_certified_per_slot_and_brackets_the_static_case(repo):
    """K jammers: every point within the tolerance per slot (the headline, separable per jammer); the static
    worst case certified with one jammer and, with K >= 2, a valid bracket that may end at the product-box
    budget (certify_converged false) without leaving the order per-slot lower bound <= per-slot <= static."""
    dst, _ = repo
    df = pd.read_csv(dst / "results" / "jammers.csv")
    assert (df["status"] != "failed").all() and sorted(set(df["n_jammers"])) == [1, 2, 3]
    tol = df["certify_tolerance_bps_hz"] + 1e-12
    assert ((df["per_slot_bracket_width_bps_hz"] >= 0) & (df["per_slot_bracket_width_bps_hz"] <= tol)).all()
    assert (df["static_bracket_width_bps_hz"] >= 0).all()
    one = df["n_jammers"] == 1
    assert df.loc[one, "certify_converged"].all() and (df.loc[one, "static_bracket_width_bps_hz"] <= tol[one]).all()
    open_ = df[~df["certify_converged"]]
    assert (open_["static_bracket_width_bps_hz"] > open_["certify_tolerance_bps_hz"]).all()
    assert (df["rate_per_slot_worst_lower_bound_bps_hz"] <= df["rate_per_slot_worst_bps_hz"]).all()
    assert (df["rate_per_slot_worst_bps_hz"] <= df["rate_static_worst_bps_hz"] + 1e-12).all()


def test_the_ablations_run_end_to_end(repo):
    """Every ablation sweep ran every point, is paired with its figure's points, and the report has a
    section for each; every IRS design of Figs. 2-4 is under both channel models, and the sampled
    far-field worst case is never below the certified lower bound of the same design."""
    dst, _ = repo
    ab = ablations_from_results(dst / "results")
    for a in ABLATIONS:
        abl = pd.read_csv(dst / "results" / f"{a.sweep}.csv")
        assert (abl["status"] != "failed").all(), a.sweep
        assert len(ab.pairs[a.name]) == len(abl), a.name
    assert set(ab.claims) == {"maxmin_pm", "maxmin_L"}
    assert len(ab.shift) == len(ab.pairs["cascade"]) == 4
    cm = ab.channel_models
    n_irs = sum(int((pd.read_csv(dst / "results" / f"{s}.csv")["n_elements"] > 0).sum()) for s in ("fig2", "fig3",
                                                                                                   "fig4"))
    assert len(cm) == n_irs * len(COMPARED_RATES)
    worst = cm[cm["rate"].isin(["rate_per_slot_worst_bps_hz", "rate_static_worst_bps_hz"])]
    worst = worst[worst["region_as_designed"].astype(bool)]                 # IRS-G: the designs' own region
    assert len(worst) and (worst["far_field"] >= worst["far_field_certified_lower_bound"] - 1e-12).all()
    html = (dst / "reports" / "report.html").read_text()
    assert "Ablations of the paper" in html and all(escape(a.title) in html for a in ABLATIONS)
    assert "spherical-wave channel" in html


def test_the_report_decides_every_claim_under_both_channel_models(repo):
    """The section "Do the conclusions survive the exact channel?": every claim 2a-4d with its verdict under the far
    field and under the exact channel, each the verdict the claim functions give on that model's sweeps (and the
    exact sweeps' metrics files); where the two differ, a reason with numbers, and the same verdicts in the claims
    map notebook's figure data. The verdicts of the smoke run are printed (pytest -s)."""
    dst, _ = repo
    html = (dst / "reports" / "report.html").read_text()
    assert 'id="section-exact-channel"' in html and "Do the conclusions survive the exact channel?" in html
    rows = dict(re.findall(r'<tr id="exact-(\w+)">(.*?)</tr>', html, re.S))
    ids = [f"{f}{c}" for f, cs in (("2", "abcdef"), ("3", "abcde"), ("4", "abcd")) for c in cs]
    assert sorted(rows) == ids
    far = {c.claim_id: c.verdict for c in paper_claims(dst / "results", FAR_FIELD)}
    exact = {c.claim_id: c.verdict for c in paper_claims(dst / "results", EXACT)}
    for sweep in EXACT_SWEEPS:
        metrics = json.loads((dst / "results" / f"{sweep}.metrics.json").read_text())["claims"]
        assert metrics == {k: v for k, v in exact.items() if k in metrics} and metrics, sweep
    for cid, row in rows.items():
        shown = [unescape(v) for v in re.findall(r'<td class="verdict verdict-(?:far_field|exact)"[^>]*>([^<]*)</td>',
                                                 row)]
        assert shown == [far[cid], exact[cid]], cid
        assert all(v in VERDICTS for v in shown), cid
        why = unescape(re.findall(r"<td>(.*?)</td>", row, re.S)[-1])
        if far[cid] != exact[cid]:
            assert re.search(r"[-+]?\d+\.\d+", why) and "exact" in why and "far field" in why, (cid, why)
        else:
            assert why == "\u2014", (cid, why)
    changed = [c for c in ids if far[c] != exact[c]]
    print("\nsmoke verdicts (far field | exact):", {c: (far[c], exact[c]) for c in ids}, "\nchanged:", changed)
    cmap = claims_maps_by_model(dst / "results")
    assert set(cmap["channel_model"]) == {FAR_FIELD, EXACT}


def test_second_repro_runs_nothing(repo):
    dst, _ = repo
    log = _run(["dvc", "repro"], dst)
    assert _stages_run(log) == set(), log
    assert "up to date" in _run(["dvc", "status"], dst).lower()


def test_results_are_shared_through_a_dvc_remote(repo, tmp_path):
    """push to a local-directory remote, clone, pull: the clone has every result and nothing to run."""
    dst, _ = repo
    remote = tmp_path / "remote"
    _run(["dvc", "remote", "add", "-f", "-d", "shared", str(remote)], dst)
    _run("git add -A && git commit -qm 'results of the smoke pipeline'", dst)
    _run(["dvc", "push"], dst)
    clone = tmp_path / "clone"
    _run(["git", "clone", "-q", str(dst), str(clone)], tmp_path)
    _run(["dvc", "pull"], clone)
    for fig in FIGS:
        png = Path("reports") / "figures" / f"{fig}.png"
        assert (clone / png).read_bytes() == (dst / png).read_bytes()
    assert (clone / "results" / "fig3.csv").read_bytes() == (dst / "results" / "fig3.csv").read_bytes()
    assert "up to date" in _run(["dvc", "status"], clone).lower()
    assert _stages_run(_run(["dvc", "repro"], clone)) == set()


def _first_json(text: str):
    """The JSON document a ``dvc ... --json`` command prints (DVC may add a warning line after it)."""
    start = min(i for i in (text.find("{"), text.find("[")) if i >= 0)
    return json.JSONDecoder().raw_decode(text[start:])[0]


def _metric_key(label: str, radius: float, pm: float, metric: str) -> str:
    return f"{label}.D{radius:g}.pm{pm:g}.{metric}"


@pytest.fixture(scope="module")
def experiment(repo):
    """DVC's views of the pipeline's results (committed first); then ``dvc exp run sweep@fig3`` with one value of
    Fig. 3's p_m axis changed (40 -> 35 dBm, ``-S``), and DVC's views of that experiment; then an experiment that
    changes only a value sweep@fig3 does not read (params/fig4.yaml, put back after it). The workspace is left
    with the first experiment's parameters and Fig. 3 results, the stages that read them not yet run."""
    dst, _ = repo
    _run("git add -A && git commit -q --allow-empty -m 'results of the smoke pipeline'", dst)
    views = {"metrics": json.loads((dst / FIG3_METRICS).read_text()),
             "summary": read_summary(dst / "results" / "fig3.csv"),
             "show": _first_json(_run(["dvc", "metrics", "show", "--json"], dst)),     # every declared metric
             "plot": _first_json(_run(["dvc", "plots", "show", "--json", FIG3_PLOT], dst))}
    views["log"] = _run(["dvc", "exp", "run", "sweep@fig3", "-n", EXPERIMENT, "-S",
                         f"params/fig3.yaml:sweep.jammer_power_dbm={json.dumps(PM_CHANGED)}"], dst)
    views.update(
        exp_show=_first_json(_run(["dvc", "exp", "show", "--json"], dst)),
        metrics_diff=_first_json(_run(["dvc", "metrics", "diff", "--json", "HEAD", EXPERIMENT], dst)),
        plots_diff=_first_json(_run(["dvc", "plots", "diff", "--json", "HEAD", EXPERIMENT, "--targets", FIG3_PLOT],
                                    dst)))
    fig4 = dst / "params" / "fig4.yaml"
    fig4_text = fig4.read_text()
    views["unrelated_log"] = _run(["dvc", "exp", "run", "sweep@fig3", "-n", "fig4_only", "-S",
                                   "params/fig4.yaml:radio.jammer_power_dbm=16.0"], dst)
    fig4.write_text(fig4_text)
    return views


def test_the_sweep_writes_its_metrics_and_dvc_shows_them(experiment):
    """One key per point and rate, equal to the summary's numbers; the verdicts of claims 3a-3e as
    analysis.claims computes them from the same summary; `dvc metrics show` (no target: what dvc.yaml
    declares) reads the same file."""
    m, summary = experiment["metrics"], experiment["summary"]
    assert len(summary) == 12 and set(m) == {G, M, W, "claims"}
    for _, row in summary.iterrows():
        point = m[row["label"]][f"D{row['jammer_radius_m']:g}"][f"pm{row['jammer_power_dbm']:g}"]
        assert point == {name: float(row[name]) for name in POINT_METRICS}, row["point"]
    assert m["claims"] == {c.claim_id: c.verdict for c in fig3_claims(summary)}
    assert sorted(m["claims"]) == ["3a", "3b", "3c", "3d", "3e"] and set(m["claims"].values()) <= set(VERDICTS)
    shown = experiment["show"][""]["data"][FIG3_METRICS]["data"]
    assert shown == m
    assert shown[G]["D20"]["pm40"][METRIC] >= shown[G]["D20"]["pm40"][lower_bound_column(METRIC)]


def test_dvc_plots_the_rate_against_the_axis(experiment):
    """The plot of Fig. 3: x the p_m column, y the per-slot worst rate, one mark per point of the summary."""
    (plot,) = experiment["plot"]["data"][FIG3_PLOT]
    enc = plot["content"]["encoding"]
    assert enc["x"]["field"] == "jammer_power_dbm" and enc["y"]["field"] == METRIC
    values = plot["content"]["data"]["values"]
    summary = experiment["summary"]
    assert len(values) == len(summary)
    assert sorted((float(v["jammer_power_dbm"]), float(v[METRIC])) for v in values) == sorted(
        zip(summary["jammer_power_dbm"], summary[METRIC]))


def test_an_experiment_reruns_only_what_the_change_touches(experiment):
    """The changed p_m reruns sweep@fig3, and inside it only its six new points (3 schemes x 2 radii); an
    experiment that changes only params/fig4.yaml runs nothing for sweep@fig3."""
    log = experiment["log"]
    assert _stages_run(log) == {"sweep@fig3"}, log
    assert re.search(r"fig3: 12 points \(6 computed, 6 reused; 0 damaged; 0 failed; 0 retried\)", log), log
    assert _stages_run(experiment["unrelated_log"]) == set(), experiment["unrelated_log"]


def test_a_changed_value_and_damaged_points_rerun_only_what_they_touch(experiment, repo):
    """After the experiment (Fig. 3's p_m axis changed, its sweep rerun) a truncated solution.npz and one changed
    digit in another Fig. 3 point's metrics.json (points the change kept), then one `dvc repro`: exactly those two
    points are recomputed, by name; the stages that read Fig. 3's file run (the ablations and the exact-channel
    sweep that extend it, and what reads them), and only their new points are computed; dvc.lock ends up
    recording good files."""
    dst, _ = repo
    points = sorted(p for p in (dst / "results" / "fig3").iterdir() if p.is_dir() and "_pmm60_" in p.name)
    truncated, edited = points[0], points[1]
    npz = truncated / "solution.npz"
    npz.write_bytes(npz.read_bytes()[:100])
    m = edited / "metrics.json"
    text = m.read_text()
    digit = re.search(r'"rate_nominal_bps_hz": \d+\.(\d)', text)
    pos = digit.start(1)
    m.write_text(text[:pos] + str((int(text[pos]) + 1) % 10) + text[pos + 1:])
    log = _run(["dvc", "repro"], dst)
    assert f"point {truncated.name}: damaged (solution.npz" in log, log
    assert f"point {edited.name}: damaged (metrics.json" in log, log
    # the figure, the ablations and the exact-channel sweep that extend its file, and what reads them
    assert _stages_run(log) == {"sweep@fig3", "notebook@fig3_rate_vs_pm", "claims_map", "report",
                                "sweep@ablation_maxmin_pm", "sweep@exact_fig3",
                                "sweep@ablation_non_robust_pm", "channel_models", "ablations"}, log
    # in Fig. 3 the two damaged points (its new ones came with the experiment); six new points in the exact-channel
    # sweep (3 schemes x 2 radii at the new p_m), the others reused; two in each ablation (2 deployments at
    # D_m = 20); the spherical-wave evaluation only of the four new IRS designs (a recomputed point has its old key)
    for name, new, damaged in (("fig3", 2, 2), ("exact_fig3", 6, 0), ("ablation_maxmin_pm", 2, 0),
                               ("ablation_non_robust_pm", 2, 0)):
        m = re.search(r"(?<!\w)" + name + r": (\d+) points \((\d+) computed, (\d+) reused; (\d+) damaged", log)
        assert m and int(m.group(2)) == new and int(m.group(3)) == int(m.group(1)) - new, (name, log)
        assert int(m.group(4)) == damaged, (name, log)
    m = re.search(r"channel models: (\d+) designs \((\d+) computed, (\d+) reused\)", log)
    assert m and int(m.group(2)) == 4 and int(m.group(3)) == int(m.group(1)) - 4, log
    assert _stages_run(_run(["dvc", "repro"], dst)) == set()
    assert damaged_files(truncated) == [] and damaged_files(edited) == []


def test_dvc_exp_show_lists_the_experiment(experiment):
    exps = [e for rev in experiment["exp_show"] for e in (rev.get("experiments") or [])]
    (exp,) = [e for e in exps if e.get("name") == EXPERIMENT]
    data = exp["revs"][0]["data"]
    assert data["params"]["params/fig3.yaml"]["data"]["sweep"]["jammer_power_dbm"] == PM_CHANGED
    points = data["metrics"][FIG3_METRICS]["data"][G]["D20"]
    assert set(points) == {"pm-60", "pm35"} and METRIC in points["pm35"]


def test_dvc_metrics_diff_names_the_changed_metrics(experiment):
    """Between the commit and the experiment: the p_m = 40 points' metrics are gone, the p_m = 35 ones new,
    the unchanged p_m = -60 points (reused, the same bytes) are not listed."""
    diff = experiment["metrics_diff"][FIG3_METRICS]
    for label in (G, M, W):
        for radius in (0, 20):
            for metric in POINT_METRICS:
                old, new = _metric_key(label, radius, 40, metric), _metric_key(label, radius, 35, metric)
                assert diff[old]["new"] is None and diff[old]["old"] is not None, old
                assert diff[new]["old"] is None and diff[new]["new"] is not None, new
    assert not [k for k in diff if ".pm-60." in k], diff


def test_dvc_plots_diff_overlays_both_revisions(experiment):
    (plot,) = experiment["plots_diff"]["data"][FIG3_PLOT]
    assert plot["revisions"] == ["HEAD", EXPERIMENT]
    marks = {(v["rev"], float(v["jammer_power_dbm"])) for v in plot["content"]["data"]["values"]}
    assert marks == {("HEAD", -60.0), ("HEAD", 40.0), (EXPERIMENT, -60.0), (EXPERIMENT, 35.0)}


def test_a_damaged_summary_is_named_by_the_notebook(repo, tmp_path):
    """A notebook run on a damaged result names the file and the command that rebuilds it."""
    dst, _ = repo
    bad = tmp_path / "results" / "fig3.csv"
    bad.parent.mkdir(parents=True)
    bad.write_bytes(b"\x00\x01garbage")
    cmd = ["papermill", "--cwd", str(dst), "-k", "irs-lib", "--no-progress-bar", "notebooks/fig3_rate_vs_pm.ipynb",
           str(tmp_path / "out.ipynb"), "-p", "summary_csv", str(bad), "-p", "figures_dir", str(tmp_path)]
    r = subprocess.run(cmd, cwd=dst, env=_env(dst), capture_output=True, text=True, timeout=300)
    assert r.returncode != 0
    assert "ResultFileError" in r.stdout + r.stderr and "dvc repro sweep@fig3" in r.stdout + r.stderr


# Runs in the report once it has loaded: counts the images that did not load; then, for every anchor of the
# table of contents and every claim's row, scrolls to the top, navigates to the anchor and records where its
# element lies in the window (and whether the page is scrolled to its end); and the page's width against the
# window's. The result goes into <pre id="probe">.
PROBE = """<script>window.addEventListener('load', function () {
  var im = document.images, bad = 0;
  for (var i = 0; i < im.length; i++) { if (!im[i].complete || im[i].naturalWidth === 0) bad++; }
  var targets = [];
  document.querySelectorAll('nav#toc a[href^="#"]').forEach(function (a) {
    targets.push(['toc', a.getAttribute('href').slice(1)]); });
  document.querySelectorAll('tr[id^="claim-"]').forEach(function (tr) { targets.push(['claim', tr.id]); });
  var anchors = targets.map(function (t) {
    window.scrollTo(0, 0);
    location.hash = '#' + t[1];
    var el = document.getElementById(t[1]), r = el ? el.getBoundingClientRect() : null;
    var end = window.scrollY + window.innerHeight >= document.documentElement.scrollHeight - 1;
    return {kind: t[0], id: t[1], found: !!el, top: r ? r.top : null, bottom: r ? r.bottom : null, at_end: end};
  });
  var out = {images: im.length, broken: bad, scrollWidth: document.documentElement.scrollWidth,
             innerWidth: window.innerWidth, innerHeight: window.innerHeight, anchors: anchors};
  var pre = document.createElement('pre'); pre.id = 'probe'; pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});</script>"""


# every link of the report read by the browser in one page: a <base> at the report's folder resolves each href as
# the report does, and a synchronous XMLHttpRequest (file:// with --allow-file-access-from-files) reads its file
LINKS_PAGE = """<!doctype html><html><head><base href="%s/"></head><body><script>
var out = [];
%s.forEach(function (h) {
  var x = new XMLHttpRequest(), n = -1, err = '';
  try { x.open('GET', h, false); x.send(); n = x.responseText.length; } catch (e) { err = String(e); }
  out.push({href: h, url: new URL(h, document.baseURI).href, length: n, error: err});
});
var pre = document.createElement('pre'); pre.id = 'links'; pre.textContent = JSON.stringify(out);
document.body.appendChild(pre);
</script></body></html>"""


def _chromium_flags(profile: Path) -> list[str]:
    return ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            f"--user-data-dir={profile}"]


def test_report_renders_in_a_browser_with_every_figure(repo, tmp_path):
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        pytest.skip("chromium is not installed (.ci/run installs it)")
    dst, _ = repo
    reports = dst / "reports"
    html = (reports / "report.html").read_text()
    page = tmp_path / "probe.html"
    page.write_text(html.replace("</body>", PROBE + "</body>"))
    flags = _chromium_flags(tmp_path / "profile")
    dom = subprocess.run([chromium, *flags, "--window-size=1400,2000", "--virtual-time-budget=5000", "--dump-dom",
                          page.as_uri()], capture_output=True, text=True, timeout=120).stdout
    m = re.search(r'<pre id="probe">(.*?)</pre>', dom, re.S)
    assert m, dom[:500]
    probe = json.loads(unescape(m.group(1)))
    # every figure is an SVG that loaded
    assert probe["images"] == len(FIGS) and probe["broken"] == 0
    assert html.count('src="data:image/svg+xml;base64,') == len(FIGS)
    # at a 1400 px window the page is not wider than the window (wide tables scroll in their own box)
    assert probe["innerWidth"] == 1400 and probe["scrollWidth"] <= probe["innerWidth"], probe
    # every anchor of the contents and every claim's anchor: its element exists and is in view after the jump
    # from the top of the page (the contents list every claim, figure and section)
    claims = {f"claim-{c}" for c in ("2a", "2b", "2c", "2d", "2e", "2f", "3a", "3b", "3c", "3d", "3e", "4a", "4b",
                                      "4c", "4d", "Ba", "Bb", "Ja", "Jb")}
    toc = {a["id"] for a in probe["anchors"] if a["kind"] == "toc"}
    assert claims | {f"figure-{f}" for f in FIGS} | {"section-claims", "section-figures", "section-runs"} <= toc
    assert {a["id"] for a in probe["anchors"] if a["kind"] == "claim"} == claims
    for a in probe["anchors"]:
        assert a["found"], a
        assert 0 <= a["top"] < probe["innerHeight"] and a["bottom"] > 0, a
        assert a["top"] < 50 or a["at_end"], a     # at the top of the window, unless the page ends first
    # every link of the report resolves to a file that the browser reads (a summary CSV holds the point named
    # on the line the report gives: below), all in one page (LINKS_PAGE)
    links = sorted(set(re.findall(r'href="([^"#]+)"', html)))
    assert len(links) >= len(FIGS)
    assert any(h.endswith("/metrics.json") for h in links) and any(h.endswith(".pdf") for h in links)
    assert all((reports / href).resolve().is_file() for href in links), links
    probe_links = tmp_path / "links.html"
    probe_links.write_text(LINKS_PAGE % (reports.as_uri(), json.dumps(links)))
    dom = subprocess.run([chromium, *flags, "--allow-file-access-from-files", "--dump-dom", probe_links.as_uri()],
                         capture_output=True, text=True, timeout=120).stdout
    m = re.search(r'<pre id="links">(.*?)</pre>', dom, re.S)
    assert m, dom[:500]
    read = json.loads(unescape(m.group(1)))
    assert [r["href"] for r in read] == links
    for r, href in zip(read, links):
        assert r["error"] == "" and r["length"] > 100, r
        assert r["url"] == (reports / href).resolve().as_uri(), r
        if href.endswith(".csv"):
            pd.read_csv(reports / href)
    rows = re.findall(r'<tr id="claim-.*?</tr>(?=<tr id="claim-|</tbody></table></div>)', html, re.S)
    assert len(rows) == len(claims)
    for row in rows:            # every claim links its deciding points and names their lines in the summary
        m = re.search(r'href="([^"]+\.csv)">[^<]+</a> lines? ([\d, ]+)', row)
        assert m, row[:200]
        lines = (reports / m.group(1)).read_text().splitlines()
        points = re.findall(r'/([^/"]+)/metrics\.json"', row)
        assert [lines[int(n) - 1].split(",")[0] for n in m.group(2).split(", ")] == points, row[:200]
    shot = tmp_path / "shot.png"
    subprocess.run([chromium, *flags, "--window-size=1200,3000", f"--screenshot={shot}",
                    (reports / "report.html").as_uri()],
                   capture_output=True, timeout=120)
    img = imread(shot)
    assert img.shape[0] > 1000 and img[..., :3].std() > 0.05     # not a blank page


def test_report_verdicts_are_computed_from_the_results(repo, tmp_path):
    dst, _ = repo
    res = tmp_path / "results"
    shutil.copytree(dst / "results", res)
    before = build_report(res, dst / "reports" / "figures", dst / "params", dst / "DEVIATIONS.md")
    df = pd.read_csv(res / "fig3.csv")
    # make IRS-M beat IRS-G everywhere at D_m = 20: claim 3e must now fail
    sel = (df["label"] == "proposed@irs_m") & (df["jammer_radius_m"] == 20)
    df.loc[sel, "rate_per_slot_worst_bps_hz"] = 99.0
    df.to_csv(res / "fig3.csv", index=False)
    after = build_report(res, dst / "reports" / "figures", dst / "params", dst / "DEVIATIONS.md")
    verdict = re.search(r'<tr id="claim-3e">.*?<td class="verdict"[^>]*>([^<]*)</td>', after, re.S).group(1)
    assert verdict == "does not hold"
    assert before != after


def _defaults(nb) -> dict:
    """The values the parameters cell of a notebook assigns (literals)."""
    (cell,) = [c for c in nb.cells if "parameters" in c.metadata.get("tags", [])]
    return {t.id: ast.literal_eval(node.value) for node in ast.parse(cell.source).body for t in node.targets}


def test_every_notebook_runs_top_to_bottom_with_its_defaults(repo):
    """What `make lab` users do, a notebook run top to bottom with its default parameters from the repository's
    root, is what the pipeline's papermill stage did: every parameter that stage passes (dvc.lock's command)
    equals the notebook's default, and its executed copy ran every code cell without an error."""
    dst, _ = repo
    stages = yaml.safe_load((dst / "dvc.yaml").read_text())["stages"]
    names = {f"{name}@{key}" if "foreach" in st else name for name, st in stages.items()
             for key in (st.get("foreach") or [None])}
    lock = yaml.safe_load((dst / "dvc.lock").read_text())["stages"]
    runs = {}
    for name, stage in lock.items():
        if name not in names or " papermill " not in f" {stage['cmd']} ":
            continue
        words = shlex.split(stage["cmd"].split("&&")[-1])
        assert words[:5] == ["papermill", "--cwd", ".", "-k", "irs-lib"], words
        source, executed = (w for w in words if w.endswith(".ipynb"))
        runs[source] = (executed, {words[i + 1]: words[i + 2] for i, w in enumerate(words) if w == "-p"})
    assert set(runs) == {f"notebooks/{f.name}" for f in (dst / "notebooks").glob("*.ipynb")}
    for source, (executed, passed) in sorted(runs.items()):
        defaults = _defaults(nbformat.read(dst / source, as_version=4))
        assert passed and {k: defaults.get(k) for k in passed} == passed, (source, passed, defaults)
        nb = nbformat.read(dst / executed, as_version=4)
        code = [c for c in nb.cells if c.cell_type == "code"]
        assert any("injected-parameters" in c.metadata.get("tags", []) for c in code), executed
        assert all(c.execution_count is not None for c in code), executed
        errors = [o for c in code for o in c.get("outputs", []) if o.get("output_type") == "error"]
        assert not errors, (executed, errors[:1])
