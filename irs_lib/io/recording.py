"""rerun recordings of a design run (``run.rrd``; open one with ``python -m irs_lib view RUN_DIR``).

Timelines
- ``ao_iteration`` (sequence): 0 is the initial design, k the state after Algorithm-2 iteration k;
- ``flight_time`` (duration, seconds): slot n (0-based) at (n + 1) dt, when the UAV reaches q[n + 1].
There is no wall clock in the file (no ``log_time`` timeline, no start-time property): the
recording holds only these two timelines, and the same run records the same content.

Entity tree (positions in metres, z up; rates in bit/s/Hz, SINR and gains in dB, power in W)
- ``world/scene/{gn, irs, jammer/center, jammer/uncertainty, start, end, ground}`` (static): ground
  node, IRS, nominal jammer centre and its uncertainty hemisphere (mesh), q[0], q[N] and a ground
  grid (50 m squares) sized to the scene;
- ``world/trajectory/iterations/<k>`` (static): the accepted trajectory after iteration k, coloured on
  a ramp from blue (iteration 0) to red (the last), all visible at once (an iteration P3 failed or
  whose step was rejected repeats the previous path); ``world/trajectory/final`` (static): the final
  trajectory, highlighted (gold, thicker);
- ``world/trajectory/accepted`` and ``world/trajectory/proposed`` on ``ao_iteration``: the accepted
  trajectory at the time cursor's iteration (white) and the one P3 proposed in it (grey);
- ``world/uav`` on ``flight_time``: the UAV along the final trajectory;
- ``plots/rates/{objective, nominal, static_worst, mc_mean}`` on ``ao_iteration`` (bit/s/Hz): the best
  evaluated objective so far (per-slot worst case) and the evaluator's rates after each iteration;
- ``plots/sinr_db/{nominal, worst}`` on ``flight_time`` (dB): each slot's SINR with the jammer at its
  nominal centre and at the slot's worst admissible position;
- ``plots/gain_db/{signal, jamming_nominal, jamming_worst}`` on ``flight_time`` (dB): the power gains
  of the GN link and of the jamming link (nominal centre, worst position);
- ``plots/power_w/{p, p_avg, p_max}`` on ``flight_time`` (W): the transmit power and its two limits.
Every series' legend name ends with its unit in parentheses.

Blueprint (:func:`build_blueprint`): the 3-D scene, framed by a default camera computed from every
vertex it draws (:func:`eye_for`: aimed at their bounding box's centre, far enough back that none is
cut off), beside one time-series view per quantity, each in one unit. A time-series view
plots against the active timeline only (rerun 0.41 has no per-view timeline, and a view's time range
does not change that), so the blueprint makes ``ao_iteration`` the active timeline: the rates per
iteration show when the recording opens, and the trajectories of every iteration are static, so the
scene is complete on either timeline. The per-slot views sit in tabs below, named with their
timeline; selecting ``flight_time`` in the time panel fills them and flies the UAV.

Live (:class:`LiveRecording`, ``python -m irs_lib solve ... --spawn`` or ``--connect URL``): one recording
stream with two sinks, a running viewer (gRPC) and the file. The scene's points, the hemisphere and the
series' names go out at the start; each Algorithm-2 iteration's entities on ``ao_iteration`` (the
accepted and the proposed trajectory, the four rates) as the iteration finishes, through the
``on_iteration`` hook of :func:`irs_lib.design.ao.run_design`; the rest at the end (the ground grid and
the static trajectories, whose colours and framing need the last iteration, the per-slot series and the
final blueprint). The file then holds the same entities and values as :func:`record_run` writes for the
same run (in another order: ``rerun rrd compare --unordered`` finds them equal).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from irs_lib.config.schema import Params
from irs_lib.core.errors import IrsLibError
from irs_lib.core.units import linear_to_db
from irs_lib.io.viewer_address import DEFAULT_VIEWER_URL, VIEWER_BIND, viewer_address, viewer_listening
from irs_lib.model.rate import sinr_from_rate
from irs_lib.model.system import System

APP_ID = "irs_uav_jamming"
AO_TIMELINE = "ao_iteration"
FLIGHT_TIMELINE = "flight_time"
GRID_STEP_M = 50.0
SPAWN_WAIT_S = 10.0         # how long --spawn waits for the viewer it started to listen
FLUSH_TIMEOUT_S = 5.0
"""How long a live stream waits for the viewer to take one iteration's data before it goes on without it."""
FOV_Y_DEG = 55.0
"""The 3-D view's vertical field of view (rerun's default eye); the framing assumes the view is at
least as wide as tall."""

PLOTS = {
    # entity root: (view title, unit, timeline); the per-slot titles are short enough for their tabs
    "plots/rates": ("rates per AO iteration", "bit/s/Hz", AO_TIMELINE),
    "plots/sinr_db": ("SINR", "dB", FLIGHT_TIMELINE),
    "plots/gain_db": ("link gains", "dB", FLIGHT_TIMELINE),
    "plots/power_w": ("power", "W", FLIGHT_TIMELINE),
}

COLORS = {
    "gn": (40, 160, 40),
    "irs": (30, 90, 220),
    "jammer": (220, 40, 40),
    "start": (160, 160, 160),
    "end": (230, 230, 230),
    "ramp_first": (70, 150, 255),
    "ramp_last": (255, 60, 90),
    "final": (255, 200, 0),
    "accepted": (255, 255, 255),
    "proposed": (150, 150, 150),
    "uav": (250, 200, 0),
    "ground": (90, 90, 90),
}

SERIES = {
    # entity path: (legend name, colour); the unit is appended from PLOTS
    "plots/rates/objective": ("objective: per-slot worst, best so far", (255, 140, 0)),
    "plots/rates/nominal": ("nominal jammer", (80, 200, 120)),
    "plots/rates/static_worst": ("static worst jammer", (230, 60, 60)),
    "plots/rates/mc_mean": ("Monte-Carlo mean", (90, 150, 255)),
    "plots/sinr_db/nominal": ("SINR, nominal jammer", (80, 200, 120)),
    "plots/sinr_db/worst": ("SINR, worst jammer of the slot", (230, 60, 60)),
    "plots/gain_db/signal": ("GN link gain", (80, 200, 120)),
    "plots/gain_db/jamming_nominal": ("jamming gain, nominal jammer", (255, 140, 0)),
    "plots/gain_db/jamming_worst": ("jamming gain, worst jammer of the slot", (230, 60, 60)),
    "plots/power_w/p": ("transmit power p", (250, 200, 0)),
    "plots/power_w/p_avg": ("average-power limit", (150, 150, 150)),
    "plots/power_w/p_max": ("peak-power limit", (230, 60, 60)),
}


def series_name(path: str) -> str:
    """The legend name of a plotted series: its label followed by the unit of its plot, e.g. ``"... (dB)"``."""
    root = path.rsplit("/", 1)[0]
    return f"{SERIES[path][0]} ({PLOTS[root][1]})"


def hemisphere_mesh(center_m: np.ndarray, radius_m: float, n_lat: int = 8, n_lon: int = 24):
    """Vertices (V, 3) and triangles (F, 3) of a closed upper hemisphere (cap and base disc)."""
    verts = [np.asarray(center_m, dtype=float)]  # base centre, index 0
    for i in range(n_lat + 1):
        polar = 0.5 * np.pi * i / n_lat            # 0 at the top ... pi/2 at the rim
        for j in range(n_lon):
            az = 2 * np.pi * j / n_lon
            verts.append(center_m + radius_m * np.array([np.sin(polar) * np.cos(az), np.sin(polar) * np.sin(az),
                                                         np.cos(polar)]))
    verts = np.array(verts)
    idx = lambda i, j: 1 + i * n_lon + (j % n_lon)  # noqa: E731
    tris = []
    for i in range(n_lat):
        for j in range(n_lon):
            tris.append((idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)))
            tris.append((idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)))
    for j in range(n_lon):                       # base disc
        tris.append((0, idx(n_lat, j + 1), idx(n_lat, j)))
    return verts, np.array(tris, dtype=np.uint32)


def ramp_colors(n: int) -> list[tuple[int, int, int]]:
    """n colours from ``COLORS["ramp_first"]`` (iteration 0) to ``COLORS["ramp_last"]`` (iteration n - 1)."""
    a, b = np.array(COLORS["ramp_first"], dtype=float), np.array(COLORS["ramp_last"], dtype=float)
    t = np.linspace(0.0, 1.0, n) if n > 1 else np.zeros(1)
    return [tuple(int(round(c)) for c in a + (b - a) * ti) for ti in t]


def ground_grid(lo_m: np.ndarray, hi_m: np.ndarray, step_m: float = GRID_STEP_M) -> list[np.ndarray]:
    """Line segments (each (2, 3), metres, z = 0) of a grid with ``step_m`` squares covering [lo, hi] in x and y
    with at least half a square of margin."""
    x0, y0 = np.floor((np.asarray(lo_m[:2]) - step_m / 2) / step_m) * step_m
    x1, y1 = np.ceil((np.asarray(hi_m[:2]) + step_m / 2) / step_m) * step_m
    xs, ys = np.arange(x0, x1 + step_m / 2, step_m), np.arange(y0, y1 + step_m / 2, step_m)
    return ([np.array([[x, y0, 0.0], [x, y1, 0.0]]) for x in xs]
            + [np.array([[x0, y, 0.0], [x1, y, 0.0]]) for y in ys])


def scene_points(system) -> tuple[dict, tuple[np.ndarray, np.ndarray] | None]:
    """The fixed scene (metres): the points (name -> (3,): GN, jammer centre, q0, qN, the IRS if any) and the
    hemisphere mesh ((V, 3), (F, 3); None without uncertainty)."""
    points = {"gn": system.gn_m, "jammer": system.jammer_center_m, "start": system.q_start_m, "end": system.q_end_m}
    if system.irs_m is not None:
        points["irs"] = system.irs_m
    hemisphere = hemisphere_mesh(system.jammer_center_m, system.jammer_radius_m) if system.jammer_radius_m > 0 else None
    return points, hemisphere


def scene_geometry(system, result) -> dict:
    """Everything the 3-D view draws, in metres: the scene points, the hemisphere mesh, every trajectory and the grid.

    Keys: ``points`` (name -> (3,)), ``hemisphere`` ((V, 3), (F, 3)) or None without uncertainty,
    ``trajectories`` (the accepted (N+1, 3) path after each iteration), ``candidates`` (each
    iteration's P3 proposal or None), ``final`` ((N+1, 3)), ``grid`` (line segments (2, 3)).
    """
    points, hemisphere = scene_points(system)
    trajectories = [np.asarray(q, dtype=float) for q in result.trajectories]
    candidates = [None if c is None else np.asarray(c, dtype=float) for c in result.candidate_trajectories]
    geometry = {"points": points, "hemisphere": hemisphere, "trajectories": trajectories, "candidates": candidates,
                "final": np.asarray(result.solution.q_m, dtype=float)}
    pts = geometry_points(geometry)
    geometry["grid"] = ground_grid(pts.min(axis=0), pts.max(axis=0))
    return geometry


def geometry_points(geometry: dict) -> np.ndarray:
    """All vertices of :func:`scene_geometry` (the grid's too, once it has one) as one (K, 3) array (metres)."""
    parts = [np.array(list(geometry["points"].values()), dtype=float), geometry["final"], *geometry["trajectories"],
             *(c for c in geometry["candidates"] if c is not None), *geometry.get("grid", [])]
    if geometry["hemisphere"] is not None:
        parts.append(geometry["hemisphere"][0])
    return np.vstack(parts)


def eye_for(points_m: np.ndarray, direction=(-0.45, -1.0, 0.75), fov_y_deg: float = FOV_Y_DEG,
            margin: float = 1.05) -> tuple[np.ndarray, np.ndarray]:
    """A camera (eye position, look target; metres) that sees every point, looking at their bounding box's centre.

    The eye sits along ``direction`` from the target (south-west of the scene and above it) at the
    smallest distance that puts every point inside a ``fov_y_deg`` frustum, vertically and (for a
    view at least as wide as tall) horizontally, times ``margin``.
    """
    pts = np.asarray(points_m, dtype=float)
    target = (pts.min(axis=0) + pts.max(axis=0)) / 2
    u = np.asarray(direction, dtype=float)
    u = u / np.linalg.norm(u)                     # from the target to the eye; the eye looks along -u
    right = np.cross(-u, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, -u)
    v = pts - target
    # v is inside when |v.right| and |v.up| <= tan(fov/2) * (d - v.u), its depth in front of the eye
    need = v @ u + np.maximum(np.abs(v @ right), np.abs(v @ up)) / np.tan(np.radians(fov_y_deg) / 2)
    return target + margin * float(need.max()) * u, target


def build_blueprint(eye_position_m, look_target_m) -> rrb.Blueprint:
    """The layout a recording opens with: the 3-D scene (camera at ``eye_position_m`` looking at
    ``look_target_m``, z up) beside the rates per AO iteration and, in tabs, the per-slot SINR, gains and
    power; one unit per time-series view; ``ao_iteration`` the active timeline (see the module docstring)."""
    scene = rrb.Spatial3DView(
        origin="world", name="scene (m)",
        contents=["+ world/scene/**", "+ world/trajectory/**", "+ world/uav"],
        eye_controls=rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=[float(v) for v in eye_position_m],
                                       look_target=[float(v) for v in look_target_m], eye_up=[0.0, 0.0, 1.0]),
        line_grid=rrb.LineGrid3D(visible=False),           # the logged ground grid (50 m squares) instead
    )
    views = {root: rrb.TimeSeriesView(origin=root, name=f"{title} ({unit}) · {timeline}",
                                      plot_legend=rrb.PlotLegend(rrb.Corner2D.RightBottom))
             for root, (title, unit, timeline) in PLOTS.items()}
    per_slot = [views[root] for root, (_, _, timeline) in PLOTS.items() if timeline == FLIGHT_TIMELINE]
    return rrb.Blueprint(
        rrb.Horizontal(
            scene,
            rrb.Vertical(views["plots/rates"], rrb.Tabs(*per_slot, name="per slot (timeline flight_time)")),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline=AO_TIMELINE, fps=2.0),
        collapse_panels=False,
    )


def _db(x):
    """dB of a linear ratio, with 1e-300 as the floor so a zero logs as a finite value."""
    return linear_to_db(np.maximum(np.asarray(x, dtype=float), 1e-300))


def _temporary(path: Path) -> str:
    """A new empty temporary file beside ``path`` (its folder created), for an atomic rename into place."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o644)
    return tmp


def _stream(params: Params) -> rr.RecordingStream:
    """The recording stream of a run: its id from the parameters' name and scheme, no wall clock anywhere
    (no log_time timeline, no start-time property), so the same run records the same content."""
    rec = rr.RecordingStream(APP_ID, recording_id=f"{params.name}-{params.design.scheme}", send_properties=False)
    rec.set_log_time_enabled(False)
    return rec


def send_blueprint(rec: rr.RecordingStream, blueprint: rrb.Blueprint) -> None:
    """Send ``blueprint`` to ``rec`` (active and default for its application), as ``rec.send_blueprint``
    does, but with the temporary blueprint stream that carries it disconnected afterwards.

    rerun 0.41's ``send_blueprint`` builds a blueprint stream with an in-memory sink per call and never
    disconnects it: its two threads outlive every reference (the orphan sweep does not see it), two more per
    recording. The same four steps here, then ``disconnect()``, which ends them; the recorded bytes are the
    same (``tests/io/test_recording.py`` compares the two)."""
    stream = rr.RecordingStream._from_native(rr.bindings.new_blueprint(
        application_id=rec.get_application_id(), make_default=False, make_thread_default=False,
        default_enabled=True))
    try:
        stream.set_time("blueprint", sequence=0)
        blueprint._log_to_stream(stream)
        rr.bindings.send_blueprint(stream.memory_recording().storage, True, True, recording=rec.to_native())
    finally:
        stream.disconnect()


def release_streams() -> None:
    """Stop the threads of every recording stream that nothing references any more.

    A rerun 0.41 stream keeps two threads (its batcher and its forwarder) after ``disconnect()`` and after
    its last reference is gone, until the SDK's orphan sweep joins them; a process that writes one
    recording per run (a sweep's worker, the soak) would otherwise gain two threads, and their buffers,
    per run. Call it after dropping a stream."""
    rr.bindings.flush_and_cleanup_orphaned_recordings()


def _recording_name(params: Params) -> str:
    return f"{params.name} {params.design.scheme}"


def record_run(path: str | Path, run) -> Path:
    """Write the recording of a :class:`irs_lib.design.schemes.SchemeRun` to ``path`` (atomically:
    a temporary name in the same folder, renamed into place; removed if writing fails)."""
    path = Path(path)
    tmp = _temporary(path)
    system, result, ev = run.system, run.result, run.evaluation
    geometry = scene_geometry(system, result)
    rec = _stream(run.params)
    try:
        rec.save(tmp)
        rec.send_recording_name(_recording_name(run.params))
        send_blueprint(rec, build_blueprint(*eye_for(geometry_points(geometry))))
        _log_scene(rec, system, geometry)
        _log_iterations(rec, result, geometry)
        _log_flight(rec, system, result.solution, ev)
        rec.flush()
        rec.disconnect()
        os.replace(tmp, path)
    except BaseException:
        rec.disconnect()
        Path(tmp).unlink(missing_ok=True)
        raise
    finally:
        del rec
        release_streams()
    return path


def _log_scene(rec, system, geometry) -> None:
    """The static scene and the legend name and colour of every plotted series."""
    _log_scene_points(rec, system, geometry["points"], geometry["hemisphere"])
    _log_ground(rec, geometry["grid"])
    _log_series_styles(rec)


def _log_scene_points(rec, system, pts: dict, hemisphere) -> None:
    """The static points of the scene and the jammer's hemisphere (:func:`scene_points`)."""
    rec.reset_time()
    radius = rr.components.Radius.ui_points(6.0)
    rec.log("world/scene/gn", rr.Points3D([pts["gn"]], colors=[COLORS["gn"]], radii=radius, labels=["GN"]),
            static=True)
    rec.log("world/scene/jammer/center", rr.Points3D([pts["jammer"]], colors=[COLORS["jammer"]], radii=radius,
                                                     labels=[f"jammer (D = {system.jammer_radius_m:g} m)"]),
            static=True)
    if hemisphere is not None:
        v, t = hemisphere
        rec.log("world/scene/jammer/uncertainty", rr.Mesh3D(vertex_positions=v, triangle_indices=t,
                                                            albedo_factor=(220, 40, 40, 90)), static=True)
    if "irs" in pts:
        rec.log("world/scene/irs", rr.Points3D([pts["irs"]], colors=[COLORS["irs"]], radii=radius,
                                               labels=[f"IRS {system.irs_lx}x{system.irs_lz}"]), static=True)
    rec.log("world/scene/start", rr.Points3D([pts["start"]], colors=[COLORS["start"]], radii=radius, labels=["q0"]),
            static=True)
    rec.log("world/scene/end", rr.Points3D([pts["end"]], colors=[COLORS["end"]], radii=radius, labels=["qN"]),
            static=True)


def _log_ground(rec, grid: list[np.ndarray]) -> None:
    rec.reset_time()
    rec.log("world/scene/ground", rr.LineStrips3D(grid, colors=[COLORS["ground"]],
                                                  radii=rr.components.Radius.ui_points(0.5)), static=True)


def _log_series_styles(rec) -> None:
    rec.reset_time()
    for path, (_, color) in SERIES.items():
        rec.log(path, rr.SeriesLines(names=[series_name(path)], colors=[color], widths=[2.0]), static=True)


def _log_iterations(rec, result, geometry) -> None:
    _log_iteration_paths(rec, geometry)
    for row, q, cand in zip(result.history, geometry["trajectories"], geometry["candidates"]):
        _log_iteration(rec, row, q, cand)
    rec.reset_time()


def _log_iteration_paths(rec, geometry) -> None:
    """The static trajectory of every iteration (on the colour ramp) and the final one."""
    trajectories = geometry["trajectories"]
    width = len(str(len(trajectories) - 1))
    for k, (q, color) in enumerate(zip(trajectories, ramp_colors(len(trajectories)))):
        rec.log(f"world/trajectory/iterations/{k:0{width}d}",
                rr.LineStrips3D([q], colors=[color], radii=rr.components.Radius.ui_points(1.0),
                                labels=[f"iteration {k}"], show_labels=False), static=True)
    rec.log("world/trajectory/final", rr.LineStrips3D([geometry["final"]], colors=[COLORS["final"]],
                                                      radii=rr.components.Radius.ui_points(2.5), labels=["final"]),
            static=True)


def _log_iteration(rec, row: dict, q_m: np.ndarray, candidate_m: np.ndarray | None) -> None:
    """One iteration on ``ao_iteration``: its accepted trajectory q_m ((N+1, 3), m), P3's proposal (None where
    P3 failed) and the rates of its history row (bit/s/Hz)."""
    rec.set_time(AO_TIMELINE, sequence=int(row["iteration"]))
    rec.log("world/trajectory/accepted", rr.LineStrips3D([q_m], colors=[COLORS["accepted"]],
                                                         radii=rr.components.Radius.ui_points(1.5)))
    if candidate_m is not None:
        rec.log("world/trajectory/proposed", rr.LineStrips3D([candidate_m], colors=[COLORS["proposed"]],
                                                             radii=rr.components.Radius.ui_points(1.0)))
    rec.log("plots/rates/objective", rr.Scalars([row["best_objective_bps_hz"]]))
    rec.log("plots/rates/nominal", rr.Scalars([row["rate_nominal_bps_hz"]]))
    rec.log("plots/rates/static_worst", rr.Scalars([row["rate_static_worst_bps_hz"]]))
    rec.log("plots/rates/mc_mean", rr.Scalars([row["rate_mc_mean_bps_hz"]]))


def _log_flight(rec, system, sol, ev) -> None:
    rec.reset_time()
    values = {
        "plots/sinr_db/nominal": _db(sinr_from_rate(ev.slot_nominal_rate_bps_hz)),
        "plots/sinr_db/worst": _db(sinr_from_rate(ev.slot_worst_rate_bps_hz)),
        "plots/gain_db/signal": _db(ev.slot_signal_gain),
        "plots/gain_db/jamming_nominal": _db(ev.slot_nominal_jamming_gain),
        "plots/gain_db/jamming_worst": _db(ev.slot_worst_jamming_gain),
        "plots/power_w/p": np.asarray(sol.p_w, dtype=float),
        "plots/power_w/p_avg": np.full(system.n_slots, system.p_avg_w),
        "plots/power_w/p_max": np.full(system.n_slots, system.p_max_w),
    }
    for n in range(system.n_slots):
        rec.set_time(FLIGHT_TIMELINE, duration=(n + 1) * system.dt_s)
        rec.log("world/uav", rr.Points3D([sol.q_m[n + 1]], colors=[COLORS["uav"]],
                                         radii=rr.components.Radius.ui_points(8.0), labels=["UAV"]))
        for path, v in values.items():
            rec.log(path, rr.Scalars([v[n]]))
    rec.reset_time()


def spawn_argv(port: int, bind: str = VIEWER_BIND) -> list[str]:
    """The command line of the native viewer that ``--spawn`` starts: this environment's ``rerun`` with its
    gRPC server on ``port`` of ``bind`` only (rerun's own default, and that of ``rr.spawn``, is 0.0.0.0)."""
    return [str(Path(sys.executable).parent / "rerun"), "--port", str(port), "--bind", bind]


def spawn_viewer(port: int, bind: str = VIEWER_BIND, wait_s: float = SPAWN_WAIT_S) -> str:
    """Start this environment's rerun viewer (:func:`spawn_argv`) listening on ``port`` of ``bind`` (loopback
    unless asked), unless one listens there already, and return its address. The viewer outlives the run
    (its own session). Raises IrsLibError when it does not start within ``wait_s`` (e.g. no display)."""
    url = f"rerun+http://127.0.0.1:{port}/proxy"
    if viewer_listening(url):
        return url
    viewer = subprocess.Popen(spawn_argv(port, bind), stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + wait_s
    while not viewer_listening(url, timeout_s=0.2):
        if viewer.poll() is not None or time.monotonic() > deadline:
            display = "" if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") else \
                " (DISPLAY and WAYLAND_DISPLAY are unset: the native viewer needs a display)"
            if viewer.poll() is None:
                viewer.terminate()
            raise IrsLibError(f"--spawn: the rerun viewer did not start on port {port}{display}; start one where "
                              "there is a display and use --connect, or open run.rrd later with `python -m irs_lib "
                              "view`")
        time.sleep(0.1)
    return url


def _start_frame(points: dict, hemisphere) -> np.ndarray:
    """What the live view frames before the first trajectory exists: the scene's points, the hemisphere and
    the ground grid they would get (K, 3), metres; the final blueprint frames the whole run."""
    geometry = {"points": points, "hemisphere": hemisphere, "trajectories": [], "candidates": [],
                "final": np.empty((0, 3))}
    pts = geometry_points(geometry)
    geometry["grid"] = ground_grid(pts.min(axis=0), pts.max(axis=0))
    return geometry_points(geometry)


class LiveRecording:
    """A run's recording streamed to a running rerun viewer while Algorithm 2 runs, and saved to ``path``.

    One recording stream with two sinks: the viewer at ``url`` (gRPC) and, unless ``path`` is None, the
    file (written to a temporary name, renamed into place by :meth:`finish`). ``spawn``: start a viewer on
    the port of ``url`` first, listening on ``bind`` (:func:`spawn_viewer`). What goes out when: see the
    module docstring. Use::

        live = LiveRecording(params, system, url, out / "run.rrd")
        run = run_scheme(params, on_iteration=live.on_iteration)
        live.finish(run)          # or live.close() when the run fails: the temporary file is removed

    Raises IrsLibError, before any work, when nothing listens at ``url``. A viewer that goes away during the
    run is reported once on stderr; the run and the file go on.
    """

    def __init__(self, params: Params, system: System, url: str = DEFAULT_VIEWER_URL, path: str | Path | None = None,
                 *, spawn: bool = False, bind: str = VIEWER_BIND):
        _, port = viewer_address(url)
        self.url = spawn_viewer(port, bind) if spawn else url
        self.rec = _stream(params)
        if not viewer_listening(self.url):
            raise IrsLibError(f"viewer {self.url}: nothing is listening there; start a viewer first (`rerun`, or "
                              "`rerun --serve-web` without a display) or use --spawn")
        self.path = None if path is None else Path(path)
        self._tmp = None if self.path is None else _temporary(self.path)
        self.viewer_lost = False
        try:
            self.rec.set_sinks(rr.GrpcSink(self.url), *([] if self._tmp is None else [rr.FileSink(self._tmp)]))
            self.rec.send_recording_name(_recording_name(params))
            points, hemisphere = scene_points(system)
            send_blueprint(self.rec, build_blueprint(*eye_for(_start_frame(points, hemisphere))))
            _log_scene_points(self.rec, system, points, hemisphere)
            _log_series_styles(self.rec)
            self._flush()
        except BaseException:
            self.close()
            raise

    def on_iteration(self, iteration: int, row: dict, q_m: np.ndarray, candidate_m: np.ndarray | None) -> None:
        """The hook of :func:`irs_lib.design.ao.run_design`: one finished iteration's entities, sent at once."""
        _log_iteration(self.rec, row, q_m, candidate_m)
        self.rec.reset_time()
        self._flush()

    def finish(self, run) -> Path | None:
        """The rest of the recording of the finished :class:`irs_lib.design.schemes.SchemeRun` (see the module
        docstring), then the file renamed into place; returns its path (None without a file)."""
        try:
            geometry = scene_geometry(run.system, run.result)
            send_blueprint(self.rec, build_blueprint(*eye_for(geometry_points(geometry))))
            _log_ground(self.rec, geometry["grid"])
            _log_iteration_paths(self.rec, geometry)
            _log_flight(self.rec, run.system, run.result.solution, run.evaluation)
            self._flush()
            self._drop_stream()
            if self._tmp is not None:
                os.replace(self._tmp, self.path)
                self._tmp = None
        except BaseException:
            self.close()
            raise
        return self.path

    def close(self) -> None:
        """Stop streaming and remove the temporary file, if the recording was not finished."""
        self._drop_stream()
        if self._tmp is not None:
            Path(self._tmp).unlink(missing_ok=True)
            self._tmp = None

    def _drop_stream(self) -> None:
        """Disconnect the stream, drop it and stop its threads (:func:`release_streams`); idempotent."""
        if self.rec is not None:
            self.rec.disconnect()
            self.rec = None
            release_streams()

    def _flush(self) -> None:
        """Wait until the viewer has what was logged (at most FLUSH_TIMEOUT_S); once it has stopped taking the
        stream, say so once and go on without waiting (the file sink keeps everything)."""
        if self.viewer_lost:
            return
        try:
            self.rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
        except RuntimeError as exc:
            self.viewer_lost = True
            print(f"warning: the viewer at {self.url} stopped taking the stream ({exc}); the run goes on"
                  + ("" if self.path is None else f" and {self.path} is still written"), file=sys.stderr, flush=True)
