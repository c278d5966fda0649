"""Sweeps: the points of each figure, per-point reuse, failures recorded, local and Dask runs agree."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from irs_lib.config.loading import load_params, params_from_dict
from irs_lib.config.resolve import resolve
from irs_lib.core.errors import ConfigError, SweepLockedError
from irs_lib.model.channel_model import with_channel_model
from irs_lib.pipeline import sweeps
from irs_lib.pipeline.cost import expected_cost
from irs_lib.pipeline.locks import SWEEP_LOCK_FILE, sweep_lock
from irs_lib.pipeline.resources import PeakMemory
from irs_lib.pipeline.reuse import code_fingerprint
from irs_lib.pipeline.sweeps import damaged_files, point_key, run_sweep, sweep_points, write_summary
from tests.conftest import PARAMS


def test_figure_sweeps_have_the_expected_points():
    counts = {}
    for fig in ("fig2", "fig3", "fig4", "robustness"):
        pts = sweep_points(load_params(PARAMS / f"{fig}.yaml"))
        ids = [p.point_id for p in pts]
        assert len(ids) == len(set(ids))
        counts[fig] = len(pts)
    p3 = load_params(PARAMS / "fig3.yaml").sweep
    assert counts["fig2"] == 3 * 2
    assert counts["fig3"] == 3 * 2 * len(p3.jammer_power_dbm)
    # w/o IRS does not depend on L: one point per radius, not one per array size
    n_el = len(load_params(PARAMS / "fig4.yaml").sweep.irs_elements)
    assert counts["fig4"] == 2 * 2 * n_el + 2


def test_points_carry_their_axis_values():
    pts = sweep_points(load_params(PARAMS / "fig4.yaml"))
    g = [p for p in pts if p.label == "proposed@irs_g" and p.params["scenario"]["jammer_radius_m"] == 20.0]
    assert [p.row()["n_elements"] for p in g] == [4, 16, 36, 64, 100]
    assert all(p.params["scenario"]["irs"]["position_m"] == [201.0, 100.0, 5.0] for p in g)
    nirs = [p for p in pts if p.scheme == "no_irs"]
    assert all(p.params["scenario"]["irs"] is None for p in nirs)
    assert "sweep" not in pts[0].params


def test_the_phase_bits_axis_names_its_points_and_leaves_the_other_sweeps_alone():
    """b-bit phases' sweep: one point per b (``_b1``, ``_bc`` for continuous) for the design, the b values
    only for the quantised scheme, one continuous point per D_m without IRS; L comes from the profile."""
    params = load_params(PARAMS / "phase_bits.yaml")
    pts = sweep_points(params)
    ids = [p.point_id for p in pts]
    assert len(ids) == len(set(ids)) == 2 * 2 * 4 + 2 * 2 * 3 + 2
    assert [p.point_id for p in pts[:4]] == [f"proposed-irs_g_D0_pm15_L10x10_{b}" for b in ("b1", "b2", "b3", "bc")]
    assert "quantised-irs_m_D20_pm15_L10x10_b3" in ids and not any(i.startswith("quantised") and i.endswith("_bc")
                                                                    for i in ids)
    assert [i for i in ids if i.startswith("no_irs")] == ["no_irs_D0_pm15_L0", "no_irs_D20_pm15_L0"]
    for p in pts:
        bits = p.params["design"]["phase_bits"]
        assert p.row()["phase_bits"] == bits
        assert bits == (None if p.point_id.endswith("_bc") or p.scheme == "no_irs" else int(p.point_id[-1]))
    assert {p.row()["n_elements"] for p in pts if p.scheme != "no_irs"} == {100}     # the paper profile's 10 x 10
    # a sweep without the axis: no phase_bits column, the ids of the other axes only
    fig4 = sweep_points(load_params(PARAMS / "fig4.yaml"))
    assert "phase_bits" not in fig4[0].row() and fig4[0].point_id == "proposed-irs_g_D0_pm15_L2x2"


@pytest.mark.parametrize("override, word", [
    ("sweep.phase_bits=[]", "empty"),
    ("sweep.phase_bits=[1, 1]", "duplicate"),
    ("sweep.phase_bits=[0]", "greater than or equal to 1"),
    ("sweep.phase_bits=[9]", "less than or equal to 8"),
    ("sweep.phase_bits=[null]", "quantised needs a b value"),
])
def test_bad_phase_bits_axes_are_rejected(override, word):
    with pytest.raises(ConfigError, match=word):
        load_params(PARAMS / "phase_bits.yaml", [override])


def test_the_n_jammers_axis_takes_the_first_k_jammers_and_names_its_points():
    """K jammers' sweep: each point the first K of scenario.jammers, its id ending in ``_K<K>`` (w/o IRS too: it
    is jammed), an ``n_jammers`` column; IRS-M near the strongest jammer (jammer 0: the others are weaker)."""
    params = load_params(PARAMS / "jammers.yaml")
    pts = sweep_points(params)
    ids = [p.point_id for p in pts]
    assert ids == [f"{s}_D20_pm30_{el}_K{k}" for s, el in (("proposed-irs_g", "L10x10"), ("proposed-irs_m", "L10x10"),
                                                           ("no_irs", "L0")) for k in (1, 2, 3)]
    listed = params.model_dump(mode="json")["scenario"]["jammers"]
    for p in pts:
        k = p.row()["n_jammers"]
        assert p.params["scenario"]["jammers"] == listed[:k] and p.point_id.endswith(f"_K{k}")
        if p.label == "proposed@irs_m":
            assert p.params["scenario"]["irs"]["position_m"] == [251.0, 50.0, 5.0]
    # the axes vary jammer 0 in every K; near_jammer follows the point's own jammers (here the D_m axis
    # leaves jammer 0 the strongest); a sweep without the axis has no n_jammers column
    louder = load_params(PARAMS / "jammers.yaml", ["sweep.jammer_power_dbm=[20.0]"])
    m3 = [p for p in sweep_points(louder) if p.point_id == "proposed-irs_m_D20_pm20_L10x10_K3"][0]
    assert m3.params["scenario"]["jammers"][0]["power_dbm"] == 20.0
    assert m3.params["scenario"]["irs"]["position_m"] == [101.0, 80.0, 5.0]     # jammer 1 (27 dBm): the strongest
    k1 = [p for p in sweep_points(louder) if p.point_id == "proposed-irs_m_D20_pm20_L10x10_K1"][0]
    assert k1.params["scenario"]["irs"]["position_m"] == [251.0, 50.0, 5.0]
    assert "n_jammers" not in sweep_points(load_params(PARAMS / "fig3.yaml"))[0].row()


@pytest.mark.parametrize("override, word", [
    ("sweep.n_jammers=[]", "empty"),
    ("sweep.n_jammers=[1, 1]", "duplicate"),
    ("sweep.n_jammers=[0]", "greater than or equal to 1"),
    ("sweep.n_jammers=[4]", "needs at least that many scenario.jammers"),
])
def test_bad_n_jammers_axes_are_rejected(override, word):
    with pytest.raises(ConfigError, match=word):
        load_params(PARAMS / "jammers.yaml", [override])


def test_the_longest_points_are_submitted_first(monkeypatch):
    """Every point of Fig. 2 goes to the pool once, ordered by expected_cost (IRS points with a jammer region
    first, the one-position no-IRS point last), a point copied from its twin after them all; the results come
    back under their own ids."""
    points = sweep_points(load_params(PARAMS / "fig2.yaml"))
    order, by_dir = [], {}

    class Pool:
        def submit(self, fn, params, out_dir, *rest):
            order.append(os.path.basename(out_dir))
            by_dir[order[-1]] = params["name"]
            return order[-1]

    monkeypatch.setattr(sweeps, "make_executor",
                        lambda w, s, fresh=False: (Pool(), Pool().submit, lambda fut: by_dir[fut]))
    monkeypatch.setattr(sweeps, "close_executor", lambda ex, cancel=False: None)

    class Bar:
        def update(self, n):
            pass

    twinned = max(points, key=lambda p: expected_cost(p.params)).point_id    # the longest, but copied from its twin
    done = sweeps._compute([(p, "k", None, "/twin" if p.point_id == twinned else None) for p in points],
                           Path("/nonexistent"), False, None, 1, None, Bar(), ("f", "e"))
    assert sorted(order) == sorted(p.point_id for p in points) and done == {pid: pid for pid in order}
    costs = [expected_cost(next(p for p in points if p.point_id == pid).params) for pid in order[:-1]]
    assert costs == sorted(costs, reverse=True) and order[-1] == twinned
    assert order[0].startswith("proposed-irs_") and "_D20_" in order[0] and order[-2] == "no_irs_D0_pm30_L0"


@pytest.mark.parametrize("override, word", [
    ("sweep.jammer_power_dbm=[]", "empty"),
    ("sweep.jammer_radius_m=[0, 20, 0]", "duplicate"),
    ("sweep.schemes=[proposed@nowhere]", "deployment"),
    ("sweep.schemes=[magic]", "scheme"),
])
def test_bad_sweeps_are_rejected(override, word):
    with pytest.raises(ConfigError, match=word):
        load_params(PARAMS / "fig3.yaml", [override])


def _tiny(tmp_path, pm_values, radius_m: float = 20.0):
    yaml_text = (PARAMS / "fig2.yaml").read_text().replace("extends: paper.yaml", f"extends: {PARAMS / 'smoke.yaml'}")
    yaml_text += f"  jammer_power_dbm: {pm_values}\n"
    f = tmp_path / "tiny.yaml"
    f.write_text(yaml_text.replace("schemes: [proposed@irs_g, proposed@irs_m, no_irs]",
                                   "schemes: [proposed@irs_g, no_irs]")
                 .replace("jammer_radius_m: [0.0, 20.0]", f"jammer_radius_m: [{radius_m}]"))
    return load_params(f, ["design.max_ao_iterations=2"])


@pytest.mark.slow
def test_reuse_recomputes_only_new_points(tmp_path):
    out = tmp_path / "pts"
    first = run_sweep(_tiny(tmp_path, "[30.0]"), out, workers=2, rrd=False, progress=False)
    assert [r["status"] for r in first.rows] == ["ok", "ok"]
    assert (first.computed, first.reused, first.damaged, first.retried) == (2, 0, [], [])
    timings = [json.loads((d / "timing.json").read_text()) for d in out.iterdir()]
    assert all(t["peak_rss_gb"] > 0 and t["peak_rss_scope"] == "run" for t in timings)
    assert first.peak_rss_gb == max(t["peak_rss_gb"] for t in timings)
    assert not any("peak_rss_gb" in r for r in first.rows)          # not in the summary: it is not reproducible
    assert not list(out.glob("*/.attempts")) and not (out / SWEEP_LOCK_FILE).exists()
    stamps = {d.name: (d / "solution.npz").stat().st_mtime_ns for d in out.iterdir()}
    second = run_sweep(_tiny(tmp_path, "[30.0, 10.0]"), out, workers=2, rrd=False, progress=False)
    rows2 = second.rows
    assert len(rows2) == 4 and (second.computed, second.reused, second.damaged) == (2, 2, [])
    for d in out.iterdir():
        if d.name in stamps:
            assert (d / "solution.npz").stat().st_mtime_ns == stamps[d.name]      # reused, not rewritten
    assert {r["point"] for r in rows2} == {d.name for d in out.iterdir()}
    # removing a value removes its directory
    run_sweep(_tiny(tmp_path, "[10.0]"), out, workers=2, rrd=False, progress=False)
    assert len(list(out.iterdir())) == 2


def test_a_failing_point_is_recorded_and_the_others_finish(tmp_path, monkeypatch):
    real = sweeps.run_scheme

    def flaky(params, **kw):
        if params.design.scheme == "no_irs":
            raise RuntimeError("injected failure")
        return real(params, **kw)

    monkeypatch.setattr(sweeps, "run_scheme", flaky)
    params = _tiny(tmp_path, "[30.0]")
    out = tmp_path / "pts"
    rows = []
    for p in sweep_points(params):   # in-process, so the patch applies
        rows.append(sweeps.run_point(p.params, str(out / p.point_id), point_key(p, code_fingerprint()), False).row)
    status = {r.get("status") for r in rows}
    assert status == {"ok", "failed"}
    failed = next(r for r in rows if r["status"] == "failed")
    assert "injected failure" in failed["failure"]
    assert any((d / "failure.json").is_file() for d in out.iterdir())


@pytest.mark.slow
def test_dask_cluster_gives_identical_results(tmp_path):
    distributed = pytest.importorskip("distributed")
    params = _tiny(tmp_path, "[30.0]")
    local = run_sweep(params, tmp_path / "local", workers=2, rrd=False, progress=False).rows
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        remote = run_sweep(params, tmp_path / "dask", scheduler=cluster.scheduler_address, rrd=False,
                           progress=False).rows
    assert local == remote
    for r in local:
        a = (tmp_path / "local" / r["point"] / "solution.npz").read_bytes()
        b = (tmp_path / "dask" / r["point"] / "solution.npz").read_bytes()
        assert a == b
        ma = json.loads((tmp_path / "local" / r["point"] / "metrics.json").read_text())
        mb = json.loads((tmp_path / "dask" / r["point"] / "metrics.json").read_text())
        assert ma == mb


def test_a_changed_environment_invalidates_every_point(tmp_path):
    """The point key includes the hash of environment.lock: another lock, another key for every point."""
    params = _tiny(tmp_path, "[30.0, 10.0]")
    fp = code_fingerprint()
    keys_a = [point_key(p, fp, "lock-a") for p in sweep_points(params)]
    keys_b = [point_key(p, fp, "lock-b") for p in sweep_points(params)]
    assert all(a != b for a, b in zip(keys_a, keys_b))
    assert keys_a == [point_key(p, fp, "lock-a") for p in sweep_points(params)]


@pytest.mark.slow
def test_reuse_checks_the_recorded_file_hashes(tmp_path):
    out = tmp_path / "pts"
    run_sweep(_tiny(tmp_path, "[30.0]"), out, workers=1, rrd=False, progress=False)
    point = sorted(d for d in out.iterdir() if d.is_dir())[0]
    assert damaged_files(point) == []
    (point / "history.csv").write_text((point / "history.csv").read_text() + " ")
    assert damaged_files(point) == ["history.csv (content differs from the hash recorded when it was written)"]
    (point / "history.csv").unlink()
    assert damaged_files(point) == ["history.csv (missing)"]
    stamps = {d.name: (d / "solution.npz").stat().st_mtime_ns for d in out.iterdir()}
    run = run_sweep(_tiny(tmp_path, "[30.0]"), out, workers=1, rrd=False, progress=False)
    assert (run.computed, run.reused, run.damaged) == (1, 1, [point.name])
    assert (point / "solution.npz").stat().st_mtime_ns != stamps[point.name]        # recomputed
    others = [d for d in out.iterdir() if d != point]
    assert all((d / "solution.npz").stat().st_mtime_ns == stamps[d.name] for d in others)   # reused
    assert damaged_files(point) == []


@pytest.mark.slow
def test_min_distance_reevaluation_recomputes_only_where_the_region_changes(tmp_path, monkeypatch):
    """IRS-G lies 70 m from the hemisphere and w/o IRS has no ball: their rows are the points' own
    certified metrics; IRS-M's region shrinks with the exclusion radius, so its worst case falls."""
    text = (PARAMS / "robustness.yaml").read_text().replace("extends: paper.yaml", f"extends: {PARAMS / 'smoke.yaml'}")
    text = text.replace("schemes: [proposed@irs_g, proposed@irs_m, no_irs, non_robust@irs_g, non_robust@irs_m, "
                        "straight_line@irs_g, random_phases@irs_g]",
                        "schemes: [proposed@irs_g, proposed@irs_m, no_irs]")
    text = text.replace("min_irs_distance_m: [0.25, 0.5, 1.0, 2.0, 5.0]", "min_irs_distance_m: [1.0, 2.0, 5.0]")
    f = tmp_path / "rb.yaml"
    f.write_text(text)
    params = load_params(f, ["design.max_ao_iterations=1"])
    out = tmp_path / "pts"
    run_sweep(params, out, workers=1, rrd=False, progress=False)
    calls = []
    real = sweeps.evaluate
    monkeypatch.setattr(sweeps, "evaluate", lambda sol, system,
                        settings: calls.append(system.irs_m) or real(sol, system, settings))
    rows = sweeps.reevaluate_min_distance(params, out)
    assert len(calls) == 2 and all(list(c) == [251.0, 50.0, 5.0] for c in calls)      # IRS-M at 1 m and 5 m only
    by = {(r["label"], r["min_irs_distance_m"]): r for r in rows}
    own = {p.label: json.loads((out / p.point_id / "metrics.json").read_text()) for p in sweep_points(params)}
    for label in ("proposed@irs_g", "no_irs"):
        for dist in (1.0, 2.0, 5.0):
            assert by[(label, dist)]["rate_per_slot_worst_bps_hz"] == own[label]["rate_per_slot_worst_bps_hz"]
    m = [by[("proposed@irs_m", d)]["rate_per_slot_worst_lower_bound_bps_hz"] for d in (1.0, 2.0, 5.0)]
    assert m[0] < m[2] and m[0] <= m[1] + 1e-12 and m[1] <= m[2] + 1e-12
    worst = "rate_per_slot_worst_bps_hz"
    assert by[("proposed@irs_m", 2.0)][worst] == own["proposed@irs_m"][worst]


def test_the_sweep_lock_refuses_a_second_holder_and_takes_over_a_dead_ones(tmp_path):
    lines = []
    with sweep_lock(tmp_path, announce=lines.append) as lock:
        with pytest.raises(SweepLockedError, match=rf"{lock}: another sweep is writing this directory \(pid "
                                                     rf"{os.getpid()} on "):
            with sweep_lock(tmp_path):
                pass
    assert not lock.exists() and lines == []
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)                                             # a process that has exited
    lock.write_text(json.dumps({"pid": pid, "host": "elsewhere", "since": "then"}))
    with sweep_lock(tmp_path, announce=lines.append):
        assert json.loads(lock.read_text())["pid"] != pid
    assert lines == [f"{lock}: taking over the lock of a sweep that is gone (pid {pid} on elsewhere, since then)"]


def test_peak_memory_is_the_runs_own():
    """A 0.25 GiB array raises the peak of the run that holds it; the next run's peak starts from the
    current resident size again (VmHWM reset). 0.01 GiB: the interpreter's own allocations meanwhile."""
    first = PeakMemory().start()
    if first.scope != "run":
        pytest.skip("no per-run peak here (Linux /proc/self/clear_refs)")
    a = np.ones(2**25)
    held = first.gb()
    del a
    second = PeakMemory().start()
    assert held >= second.gb() + 0.25 - 0.01


CAPPED = """
import json, numpy as np
from irs_lib.pipeline.resources import memory_limit
out = {}
try:
    with memory_limit(0.1):
        np.ones(2**28)                  # 2 GiB past a 0.1 GiB cap
except MemoryError as exc:
    out["capped"] = str(exc)
out["after"] = float(np.ones(2**26).sum())  # 0.5 GiB once the cap is lifted
print(json.dumps(out))
"""


def test_memory_limit_turns_an_allocation_past_it_into_a_memory_error_and_is_lifted_after():
    r = subprocess.run([sys.executable, "-c", CAPPED], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    got = json.loads(r.stdout)
    assert got["after"] == float(2**26) and "2.00 GiB" in got["capped"], got


def test_a_worker_with_other_code_or_environment_fails_the_point_by_name(tmp_path):
    """The key says which code and environment computed a point: a worker whose fingerprints differ from
    the sweep's records a failure instead of a result filed under the wrong key."""
    p = sweep_points(_tiny(tmp_path, "[30.0]"))[0]
    fp = code_fingerprint()
    r = sweeps.run_point(p.params, str(tmp_path / p.point_id), point_key(p, fp), False, None, (fp, "another lock"))
    assert r.row["status"] == "failed" and r.row["failure"].startswith(f"EnvironmentMismatch: the worker computing "
                                                                       f"{p.point_id} runs other code")
    assert not (tmp_path / p.point_id / "key.json").exists()


@pytest.mark.slow
def test_an_exact_sweep_starts_from_its_far_field_sweeps_designs_to_the_same_bytes(tmp_path):
    """A warm-started (exact) point beside the far-field sweep of the same axes reads its far-field design from
    that sweep's point instead of designing it again: every result file is byte-identical to the exact sweep run
    alone, and timing.json names where the design came from. A twin with other parameters (another assumption
    text is not one) or a damaged file is not used."""
    far = _tiny(tmp_path, "[30.0]", radius_m=0.0)      # D_m = 0: a twin is one at any radius, and one position is quick
    d = far.model_dump(mode="json")
    d["scenario"]["channel_model"], d["design"]["warm_start"], d["name"] = "exact", "far_field", "exact_tiny"
    d["assumptions"]["scenario.channel_model"] = "another text: changes no number"
    exact = params_from_dict(d)
    alone = run_sweep(exact, tmp_path / "alone" / "exact", workers=1, rrd=False, progress=False)
    run_sweep(far, tmp_path / "res" / "far", workers=1, rrd=False, progress=False)
    beside = run_sweep(exact, tmp_path / "res" / "exact", workers=1, rrd=False, progress=False)
    assert [r["status"] for r in beside.rows] == ["ok", "ok"] and beside.rows == alone.rows
    irs = "proposed-irs_g_D0_pm30_L2x2"
    for name in ("solution.npz", "config.json", "history.csv", "metrics.json"):
        for pid in (irs, "no_irs_D0_pm30_L0"):
            assert (tmp_path / "res" / "exact" / pid / name).read_bytes() == \
                (tmp_path / "alone" / "exact" / pid / name).read_bytes(), (pid, name)
    timing = json.loads((tmp_path / "res" / "exact" / irs / "timing.json").read_text())
    assert timing["far_field_design_from"] == os.path.join("..", "..", "far", irs)
    assert "far_field_design_from" not in json.loads((tmp_path / "alone" / "exact" / irs / "timing.json").read_text())
    fp, env = code_fingerprint(), sweeps.environment_fingerprint()
    point = next(p for p in sweep_points(exact) if p.point_id == irs)
    assert sweeps.far_field_twin(tmp_path / "res" / "exact", point, fp, env) == tmp_path / "res" / "far" / irs
    assert sweeps.far_field_twin(tmp_path / "res" / "exact", point, fp, "another lock") is None
    (tmp_path / "res" / "far" / irs / "history.csv").write_text("damaged\n")
    assert sweeps.far_field_twin(tmp_path / "res" / "exact", point, fp, env) is None
    no_irs = next(p for p in sweep_points(exact) if p.point_id == "no_irs_D0_pm30_L0")
    assert sweeps.far_field_twin(tmp_path / "res" / "exact", no_irs, fp, env) is None     # no warm start


@pytest.mark.parametrize("exclusion", [None, "every_element"])
def test_the_far_field_twins_parameters_resolve_to_the_warm_starts_own_system(exclusion):
    """The far-field design a warm-started point starts from is designed on with_channel_model(system,
    "far_field") (run_scheme): the twin's parameters resolve to exactly that system, also where the point names
    its own admissible region (the warm start then still uses the far-field model's)."""
    overrides = [] if exclusion is None else [f"evaluation.jammer_exclusion={exclusion}"]
    for p in sweep_points(load_params(PARAMS / "exact_fig3.yaml", overrides, base=PARAMS / "smoke.yaml")):
        twin = sweeps.far_field_params(p.params)
        if p.scheme == "no_irs":
            assert twin is None
            continue
        warm_start_system = with_channel_model(resolve(params_from_dict(p.params)), "far_field")
        assert resolve(params_from_dict(twin)).resolved_dict() == warm_start_system.resolved_dict(), p.point_id


TWIN = "proposed-irs_g_D0_pm30_L2x2"


def _edited(params, edit):
    """``params`` after ``edit`` (a function of their JSON mapping) has changed them."""
    d = params.model_dump(mode="json")
    edit(d)
    return params_from_dict(d)


@pytest.fixture(scope="module")
def twin_sweeps(tmp_path_factory):
    """results/first: a one-point sweep (TWIN, with its recording), and the parameters of a second sweep of
    two points, TWIN among them, whose assumption texts differ from the first's (they change no number)."""
    tmp = tmp_path_factory.mktemp("twins")
    second = _tiny(tmp, "[30.0]", radius_m=0.0)          # D_m = 0: one position, quick

    def as_first(d):
        d["name"], d["sweep"]["schemes"] = "first", ["proposed@irs_g"]
        d["assumptions"]["scenario.channel_model"] = "another text: changes no number"

    run_sweep(_edited(second, as_first), tmp / "results" / "first", workers=1, rrd=True, progress=False)
    return tmp / "results", second


def test_a_point_another_sweep_has_computed_is_copied_from_it_to_the_bytes_computed_alone(tmp_path, twin_sweeps):
    """A point of a second sweep that a first sweep beside it has computed (the same design key; the assumption
    texts differ) is copied from there: solution.npz, history.csv and metrics.json byte-identical to the point
    computed alone, its own config.json (its own assumptions), the twin's timing.json naming the twin, no recording
    in a --no-rrd point, the same summary row and a key that a rerun reuses. The sweep's other point is computed."""
    shutil.copytree(twin_sweeps[0], tmp_path / "results")
    second = twin_sweeps[1]
    twin, copy = tmp_path / "results" / "first" / TWIN, tmp_path / "results" / "second" / TWIN
    run = run_sweep(second, tmp_path / "results" / "second", workers=1, rrd=False, progress=False)
    assert (run.computed, run.reused, run.from_twins) == (2, 0, [TWIN])
    point = next(p for p in sweep_points(second) if p.point_id == TWIN)
    fp = code_fingerprint()
    alone = sweeps.run_point(point.params, str(tmp_path / "alone" / TWIN), point_key(point, fp), False)
    assert not alone.from_twin
    for name in ("solution.npz", "history.csv", "metrics.json", "config.json"):
        assert (copy / name).read_bytes() == (tmp_path / "alone" / TWIN / name).read_bytes(), name
    assert (copy / "config.json").read_bytes() != (twin / "config.json").read_bytes()      # its own assumptions
    assert (twin / "run.rrd").is_file() and not (copy / "run.rrd").exists()
    timing = json.loads((copy / "timing.json").read_text())
    assert timing.pop("computed_in") == os.path.join("..", "..", "first", TWIN)
    assert timing == json.loads((twin / "timing.json").read_text())
    assert "computed_in" not in json.loads((tmp_path / "alone" / TWIN / "timing.json").read_text())
    assert "computed_in" not in json.loads((copy.parent / "no_irs_D0_pm30_L0" / "timing.json").read_text())
    row = next(r for r in run.rows if r["point"] == TWIN)
    assert write_summary([row], tmp_path / "copy.csv").read_bytes() == \
        write_summary([{**point.row(), **alone.row}], tmp_path / "alone.csv").read_bytes()
    assert damaged_files(copy) == [] and json.loads((copy / "key.json").read_text())["key"] == point_key(point, fp)
    again = run_sweep(second, tmp_path / "results" / "second", workers=1, rrd=False, progress=False)
    assert (again.computed, again.reused, again.from_twins) == (0, 2, [])


def test_a_damaged_twin_another_design_or_a_twin_without_the_recording_is_not_taken(tmp_path, twin_sweeps):
    """The point is computed (no computed_in) beside a twin with an edited file, one of another design (another
    parameter, another environment) and, for a --rrd point, one without run.rrd; a --rrd point takes the twin's
    recording with its files when the twin has one."""
    results, second = twin_sweeps
    one = _edited(second, lambda d: d["sweep"].update(schemes=["proposed@irs_g"]))           # TWIN alone
    point = sweep_points(one)[0]
    fp, env = code_fingerprint(), sweeps.environment_fingerprint()

    def beside(case: str, rrd: bool, edit=None):
        shutil.copytree(results, tmp_path / case)
        if edit is not None:
            edit(tmp_path / case / "first" / TWIN)
        out = tmp_path / case / "second"
        found = sweeps.point_twin(out, point, fp, env, rrd)
        run = run_sweep(one, out, workers=1, rrd=rrd, progress=False)
        return found, run, json.loads((out / TWIN / "timing.json").read_text())

    found, run, timing = beside("recorded", True)                # the twin's recording comes with its files
    assert found == tmp_path / "recorded" / "first" / TWIN and run.from_twins == [TWIN] and "computed_in" in timing
    assert (found / "run.rrd").read_bytes() == (tmp_path / "recorded" / "second" / TWIN / "run.rrd").read_bytes()

    def edit_history(twin):
        (twin / "history.csv").write_text((twin / "history.csv").read_text() + " ")

    found, run, timing = beside("damaged", False, edit_history)
    assert found is None and run.from_twins == [] and "computed_in" not in timing and run.rows[0]["status"] == "ok"
    damaged = tmp_path / "damaged" / "first" / TWIN                         # nor does a worker handed it
    own_key = sweeps.design_key(point.params, fp, env)
    assert sweeps._copy_twin(tmp_path / "nowhere", damaged, point.params, own_key, False) is None
    assert not (tmp_path / "nowhere").exists()

    def drop_recording(twin):                    # what a --no-rrd point holds: no run.rrd, its key.json without it
        (twin / "run.rrd").unlink()
        key = json.loads((twin / "key.json").read_text())
        (twin / "key.json").write_text(json.dumps({**key, "files": sweeps._file_hashes(twin)}))

    found, run, timing = beside("unrecorded", True, drop_recording)
    assert found is None and run.from_twins == [] and "computed_in" not in timing
    assert (tmp_path / "unrecorded" / "second" / TWIN / "run.rrd").is_file()                   # its own
    assert sweeps.point_twin(tmp_path / "unrecorded" / "other", point, fp, env) is not None    # --no-rrd: taken

    other = sweep_points(_edited(one, lambda d: d["design"].update(max_ao_iterations=1)))[0]     # another design
    assert other.point_id == TWIN and sweeps.point_twin(tmp_path / "recorded" / "other", other, fp, env) is None
    assert sweeps.point_twin(tmp_path / "recorded" / "other", point, fp, "another lock") is None
    twin = str(tmp_path / "recorded" / "first" / TWIN)                        # nor does a worker handed it
    r = sweeps.run_point(other.params, str(tmp_path / "other" / TWIN), point_key(other, fp), False, twin_dir=twin)
    assert not r.from_twin and "computed_in" not in json.loads((tmp_path / "other" / TWIN / "timing.json").read_text())
