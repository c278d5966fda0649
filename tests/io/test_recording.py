"""The rerun recording of a run reads back with the documented entities and timelines, and its blueprint
frames the scene, keeps one unit per time-series view and shows the rates per iteration on open."""

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from irs_lib.design.schemes import run_scheme
from irs_lib.io import recording
from irs_lib.io.run import RECORDING_FILE, write_run
from tests.conftest import system_for


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    params, _ = system_for("smoke.yaml")
    run = run_scheme(params)
    out = tmp_path_factory.mktemp("rec")
    write_run(out, run, 0.0, rrd=True)
    return out / RECORDING_FILE, run


def read_back(path) -> tuple[list, dict]:
    """(the stores of the file, entity path -> {"timelines": set, "rows": {timeline or None: rows},
    "columns": {name: values}})."""
    import rerun as rr

    reader = rr.chunk.RrdReader(str(path))
    stores = reader.recordings()
    entities: dict[str, dict] = {}
    for store in stores:
        for chunk in reader.store(store=store).stream().to_chunks():
            batch = chunk.to_record_batch()
            e = entities.setdefault(str(chunk.entity_path), {"timelines": set(), "rows": {}, "columns": {}})
            timelines = [n for n in batch.schema.names if ":" not in n and not n.startswith("rerun.")]
            e["timelines"].update(timelines)
            for t in timelines or [None]:
                e["rows"][t] = e["rows"].get(t, 0) + batch.num_rows
            for name in batch.schema.names:
                if ":" in name:
                    e["columns"].setdefault(name, []).extend(batch.column(name).to_pylist())
    return stores, entities


@pytest.fixture(scope="module")
def contents(recorded):
    path, _ = recorded
    return read_back(path)


@pytest.fixture(scope="module")
def blueprint(recorded):
    """The blueprint record_run sends with this run (the same functions, the same geometry)."""
    _, run = recorded
    geometry = recording.scene_geometry(run.system, run.result)
    return recording.build_blueprint(*recording.eye_for(recording.geometry_points(geometry)))


def _views(container, only_visible=False):
    """Every view below a container; with only_visible, the ones on screen when the layout opens (the
    active tab only)."""
    import rerun.blueprint as rrb

    items = container.contents
    if only_visible and container.kind == rrb.components.ContainerKind.Tabs:
        items = [items[container.active_tab or 0]]
    for item in items:
        if hasattr(item, "class_identifier"):
            yield item
        else:
            yield from _views(item, only_visible)


def _in_view(view, entity: str) -> bool:
    """Whether a view's contents (its query expressions, $origin resolved) include an entity path."""
    included = False
    origin = str(view.origin).strip("/")
    exprs = [view.contents] if isinstance(view.contents, str) else list(view.contents)
    for expr in exprs:
        sign, _, pattern = expr.strip().rpartition(" ")
        pattern = pattern.replace("$origin", origin).strip("/")
        target = entity.strip("/")
        hit = ((target == pattern[:-3] or target.startswith(pattern[:-2])) if pattern.endswith("/**")
               else target == pattern)
        if hit:
            included = sign != "-"
    return included


def test_entities_timelines_and_rows(recorded, contents):
    _, run = recorded
    stores, entities = contents
    assert len(stores) == 1
    iterations = [f"/world/trajectory/iterations/{k}" for k in range(len(run.result.history))]
    assert set(entities) == {
        "/__properties",
        "/world/scene/gn", "/world/scene/irs", "/world/scene/jammer/center", "/world/scene/jammer/uncertainty",
        "/world/scene/start", "/world/scene/end", "/world/scene/ground",
        *iterations, "/world/trajectory/final", "/world/trajectory/accepted", "/world/trajectory/proposed",
        "/world/uav",
        "/plots/rates/objective", "/plots/rates/nominal", "/plots/rates/static_worst", "/plots/rates/mc_mean",
        "/plots/sinr_db/nominal", "/plots/sinr_db/worst",
        "/plots/gain_db/signal", "/plots/gain_db/jamming_nominal", "/plots/gain_db/jamming_worst",
        "/plots/power_w/p", "/plots/power_w/p_avg", "/plots/power_w/p_max",
    }
    # the two timelines, nothing else (no wall clock); each entity on the documented one
    assert set().union(*(e["timelines"] for e in entities.values())) == {"ao_iteration", "flight_time"}
    n_iter, n_slots = len(run.result.history), run.system.n_slots
    for path, e in entities.items():
        if path.startswith("/plots/rates/") or path in ("/world/trajectory/accepted", "/world/trajectory/proposed"):
            assert e["timelines"] == {"ao_iteration"}, path
        elif path.startswith("/plots/") or path == "/world/uav":
            assert e["timelines"] == {"flight_time"}, path
            assert e["rows"]["flight_time"] == n_slots, path
        else:
            assert e["timelines"] == set(), path            # the scene and the iterations' paths are static
    assert entities["/world/trajectory/accepted"]["rows"]["ao_iteration"] == n_iter
    assert entities["/plots/rates/objective"]["rows"]["ao_iteration"] == n_iter
    np.testing.assert_allclose([v[0] for v in entities["/plots/power_w/p"]["columns"]["Scalars:scalars"]],
                               run.result.solution.p_w, rtol=1e-12)
    np.testing.assert_allclose([v[0] for v in entities["/plots/rates/objective"]["columns"]["Scalars:scalars"]],
                               [r["best_objective_bps_hz"] for r in run.result.history], rtol=1e-12)


def test_no_time_series_view_mixes_units(contents, blueprint):
    """Each time-series view shows series of one unit (read from the legend names in the file) and one
    quantity, names that unit, and every plotted series is in exactly one view."""
    _, entities = contents
    unit = re.compile(r"\(([^()]+)\)$")
    series = {p: e for p, e in entities.items() if "Scalars:scalars" in e["columns"]}
    assert series
    shown = {p: 0 for p in series}
    views = [v for v in _views(blueprint.root_container) if v.class_identifier == "TimeSeries"]
    assert len(views) == 4
    for view in views:
        paths = [p for p in series if _in_view(view, p)]
        assert paths, view.name
        units = {unit.search(series[p]["columns"]["SeriesLines:names"][0][0]).group(1) for p in paths}
        quantities = {p.rsplit("/", 1)[0] for p in paths}
        assert len(units) == 1 and len(quantities) == 1, (view.name, units, quantities)
        assert f"({units.pop()})" in str(view.name), view.name
        for p in paths:
            shown[p] += 1
    assert set(shown.values()) == {1}, shown


def test_rates_per_iteration_show_when_the_recording_opens(contents, blueprint):
    """The active timeline is ao_iteration, and a view on screen at opening holds the rates, all on that timeline."""
    _, entities = contents
    assert blueprint.time_panel.timeline == "ao_iteration"
    rates = [p for p in entities if p.startswith("/plots/rates/")]
    assert len(rates) == 4
    on_screen = [v for v in _views(blueprint.root_container, only_visible=True) if v.class_identifier == "TimeSeries"]
    view = next(v for v in on_screen if all(_in_view(v, p) for p in rates))
    assert all(entities[p]["timelines"] == {"ao_iteration"}
               for p in entities if _in_view(view, p) and entities[p]["timelines"])


def _vertices(entities, prefix):
    """Every 3-D position logged under an entity prefix (points, line strips, mesh vertices), metres."""
    out = []
    for path, e in entities.items():
        if path.startswith(prefix):
            for name in ("Points3D:positions", "Mesh3D:vertex_positions"):
                for row in e["columns"].get(name, []):
                    out.extend(row)
            for row in e["columns"].get("LineStrips3D:strips", []):
                for strip in row:
                    out.extend(strip)
    return np.array(out, dtype=float)


def test_scene_view_contains_and_frames_the_whole_scene(contents, blueprint):
    """The 3-D view's contents include the scene and every trajectory, and its default camera sees every
    logged vertex (rerun's 55 degree vertical field of view, a view at least as wide as tall) while the
    scene fills a good part of the frame."""
    _, entities = contents
    (view,) = [v for v in _views(blueprint.root_container) if v.class_identifier == "3D"]
    world = [p for p in entities if p.startswith("/world/")]
    assert any(p.startswith("/world/scene/") for p in world) and any(p.startswith("/world/trajectory/") for p in world)
    assert all(_in_view(view, p) for p in world), [p for p in world if not _in_view(view, p)]
    eye = view.properties["EyeControls3D"]
    position = np.array(eye.position.as_arrow_array().to_pylist()[0])
    target = np.array(eye.look_target.as_arrow_array().to_pylist()[0])
    np.testing.assert_allclose(eye.eye_up.as_arrow_array().to_pylist()[0], [0, 0, 1])
    pts = _vertices(entities, "/world/")
    assert len(pts) > 100
    fwd = (target - position) / np.linalg.norm(target - position)
    right = np.cross(fwd, [0, 0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    rel = pts - position
    depth = rel @ fwd
    assert depth.min() > 0
    spread = np.maximum(np.abs(rel @ right), np.abs(rel @ up)) / depth
    tan_half = np.tan(np.radians(55.0) / 2)
    assert spread.max() <= tan_half, spread.max() / tan_half
    assert spread.max() >= 0.7 * tan_half, spread.max() / tan_half       # not a camera far away


def test_each_iteration_is_distinguishable_and_the_final_one_highlighted(recorded, contents):
    _, run = recorded
    _, entities = contents
    its = [entities[f"/world/trajectory/iterations/{k}"] for k in range(len(run.result.history))]
    colors = [e["columns"]["LineStrips3D:colors"][0][0] for e in its]
    assert len(set(colors)) == len(its)
    for e, q in zip(its, run.result.trajectories):
        np.testing.assert_allclose(e["columns"]["LineStrips3D:strips"][0][0], q, atol=1e-4)
    final = entities["/world/trajectory/final"]["columns"]
    np.testing.assert_allclose(final["LineStrips3D:strips"][0][0], run.result.solution.q_m, atol=1e-4)
    assert final["LineStrips3D:colors"][0][0] not in colors
    # radii in UI points are stored negative: the final path is the thickest
    assert -final["LineStrips3D:radii"][0][0] > max(-e["columns"]["LineStrips3D:radii"][0][0] for e in its)


def test_ramp_runs_from_first_to_last_colour():
    ramp = recording.ramp_colors(5)
    assert ramp[0] == recording.COLORS["ramp_first"] and ramp[-1] == recording.COLORS["ramp_last"]
    assert len(set(ramp)) == 5 and recording.ramp_colors(1) == [recording.COLORS["ramp_first"]]


def test_same_run_records_the_same_content(recorded, contents, tmp_path):
    """Recording twice gives the same recording id and the same data (row and chunk ids aside)."""
    _, run = recorded
    stores, entities = contents
    again = recording.record_run(tmp_path / "again.rrd", run)
    stores2, entities2 = read_back(again)
    assert [s.recording_id for s in stores2] == [s.recording_id for s in stores] == ["smoke-proposed"]
    assert entities2 == entities


def test_write_is_atomic(recorded, tmp_path, monkeypatch):
    """A failed write leaves the previous file and no temporary; a good one leaves no temporary either."""
    _, run = recorded
    path = tmp_path / "run.rrd"
    path.write_bytes(b"previous")

    def broken(*args, **kwargs):
        raise RuntimeError("interrupted")

    monkeypatch.setattr(recording, "_log_flight", broken)
    with pytest.raises(RuntimeError, match="interrupted"):
        recording.record_run(path, run)
    assert path.read_bytes() == b"previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.rrd"]
    monkeypatch.undo()
    recording.record_run(path, run)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.rrd"] and path.read_bytes() != b"previous"


def test_rrd_verify_passes(recorded):
    path, _ = recorded
    rerun_cli = Path(sys.executable).parent / "rerun"
    r = subprocess.run([str(rerun_cli), "rrd", "verify", str(path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def _threads() -> int:
    return int(re.search(r"^Threads:\s+(\d+)", Path("/proc/self/status").read_text(), re.MULTILINE).group(1))


@pytest.mark.skipif(not Path("/proc/self/status").is_file(), reason="counts threads through /proc")
def test_recordings_leave_no_thread_behind(recorded, tmp_path):
    """A process writing one recording per run (a sweep's worker) ends each with the threads it had: rerun's
    own send_blueprint left two per call, and every stream two more until the orphan sweep."""
    _, run = recorded
    recording.record_run(tmp_path / "warm.rrd", run)         # rerun's runtime threads start with the first
    before = _threads()
    for i in range(3):
        recording.record_run(tmp_path / f"{i}.rrd", run)
    assert _threads() == before


def test_the_blueprint_sender_records_what_rerun_s_own_does(recorded, tmp_path, monkeypatch):
    """send_blueprint (which disconnects its blueprint stream) and RecordingStream.send_blueprint give
    recordings equal in content (rerun's own comparison, order of chunks aside)."""
    _, run = recorded
    ours = recording.record_run(tmp_path / "ours.rrd", run)
    monkeypatch.setattr(recording, "send_blueprint", lambda rec, blueprint: rec.send_blueprint(blueprint))
    theirs = recording.record_run(tmp_path / "theirs.rrd", run)
    rerun_cli = Path(sys.executable).parent / "rerun"
    r = subprocess.run([str(rerun_cli), "rrd", "compare", "--unordered", str(ours), str(theirs)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
