"""rerun recordings of a design run (``run.rrd``, open with ``rerun run.rrd``).

Entity tree
- ``world/scene/...`` (static): ground node, IRS, jammer centre and its uncertainty hemisphere (mesh),
  start and end points, a ground grid;
- ``world/trajectory/accepted`` and ``world/trajectory/proposed`` on the timeline ``ao_iteration``: the
  accepted trajectory after each Algorithm-2 iteration and the one P3 proposed;
- ``world/uav`` on the timeline ``flight_time``: the UAV along the final trajectory; ``world/trajectory/final``
  (static) the final path;
- ``plots/slot/{power_w, sinr_nominal_db, sinr_worst_db, jamming_gain_nominal_db, jamming_gain_worst_db}``
  on ``flight_time``;
- ``plots/ao/{objective, nominal, static_worst, mc_mean}`` on ``ao_iteration`` (bit/s/Hz).
A blueprint opens the 3-D scene beside the two plot panels.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from irs_lib.core.units import linear_to_db
from irs_lib.model.rate import sinr_from_rate

APP_ID = "irs_uav_jamming"

COLORS = {
    "gn": (40, 160, 40),
    "irs": (30, 90, 220),
    "jammer": (220, 40, 40),
    "start": (120, 120, 120),
    "end": (0, 0, 0),
    "accepted": (255, 140, 0),
    "proposed": (180, 180, 180),
    "uav": (250, 200, 0),
}


def hemisphere_mesh(center_m: np.ndarray, radius_m: float, n_lat: int = 8, n_lon: int = 24):
    """Vertices (V, 3) and triangles (F, 3) of a closed upper hemisphere (cap and base disc)."""
    verts = [np.asarray(center_m, dtype=float)]  # base centre, index 0
    for i in range(n_lat + 1):
        polar = 0.5 * np.pi * i / n_lat            # 0 at the top ... pi/2 at the rim
        for j in range(n_lon):
            az = 2 * np.pi * j / n_lon
            verts.append(center_m + radius_m * np.array([np.sin(polar) * np.cos(az), np.sin(polar) * np.sin(az), np.cos(polar)]))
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


def _db(x):
    """dB of a linear ratio, with 1e-300 as the floor so a zero logs as a finite value."""
    return linear_to_db(np.maximum(np.asarray(x, dtype=float), 1e-300))


def record_run(path: str | Path, run) -> Path:
    """Write the recording of a :class:`irs_lib.design.schemes.SchemeRun` to ``path`` (atomically)."""


    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o644)
    system, result, ev = run.system, run.result, run.evaluation
    rec = rr.RecordingStream(APP_ID, recording_id=f"{run.params.name}-{run.params.design.scheme}")
    try:
        rec.save(tmp)
        rec.send_blueprint(rrb.Blueprint(
            rrb.Horizontal(
                rrb.Spatial3DView(origin="world", name="scene"),
                rrb.Vertical(
                    rrb.TimeSeriesView(origin="plots/ao", name="rates per AO iteration (bit/s/Hz)"),
                    rrb.TimeSeriesView(origin="plots/slot", name="per slot along the flight"),
                ),
                column_shares=[2, 1],
            ),
            collapse_panels=False,
        ))
        _log_scene(rec, rr, system)
        _log_iterations(rec, rr, result)
        _log_flight(rec, rr, system, result.solution, ev)
    finally:
        rec.flush()
        rec.disconnect()
    os.replace(tmp, path)
    return path


def _log_scene(rec, rr, system) -> None:
    rec.reset_time()
    rec.log("world/scene/gn", rr.Points3D([system.gn_m], colors=[COLORS["gn"]], radii=[3.0], labels=["GN"]), static=True)
    rec.log("world/scene/jammer/center", rr.Points3D([system.jammer_center_m], colors=[COLORS["jammer"]], radii=[3.0], labels=["jammer"]), static=True)
    if system.jammer_radius_m > 0:
        v, t = hemisphere_mesh(system.jammer_center_m, system.jammer_radius_m)
        rec.log("world/scene/jammer/uncertainty", rr.Mesh3D(vertex_positions=v, triangle_indices=t,
                                                            albedo_factor=(220, 40, 40, 90)), static=True)
    if system.irs_m is not None:
        rec.log("world/scene/irs", rr.Points3D([system.irs_m], colors=[COLORS["irs"]], radii=[3.0],
                                               labels=[f"IRS {system.irs_lx}x{system.irs_lz}"]), static=True)
    rec.log("world/scene/start", rr.Points3D([system.q_start_m], colors=[COLORS["start"]], radii=[3.0], labels=["q0"]), static=True)
    rec.log("world/scene/end", rr.Points3D([system.q_end_m], colors=[COLORS["end"]], radii=[3.0], labels=["qN"]), static=True)
    lines = [[[x, -50.0, 0.0], [x, 250.0, 0.0]] for x in range(-50, 451, 50)]
    lines += [[[-50.0, y, 0.0], [450.0, y, 0.0]] for y in range(-50, 251, 50)]
    rec.log("world/scene/ground", rr.LineStrips3D(lines, colors=[(200, 200, 200)], radii=[0.3]), static=True)


def _log_iterations(rec, rr, result) -> None:
    rec.log("plots/ao/objective", rr.SeriesLines(names=["objective (per-slot worst)"], colors=[COLORS["accepted"]]), static=True)
    for name in ("nominal", "static_worst", "mc_mean"):
        rec.log(f"plots/ao/{name}", rr.SeriesLines(names=[name.replace("_", " ")]), static=True)
    for row, q, cand in zip(result.history, result.trajectories, result.candidate_trajectories):
        rec.set_time("ao_iteration", sequence=int(row["iteration"]))
        rec.log("world/trajectory/accepted", rr.LineStrips3D([q], colors=[COLORS["accepted"]], radii=[1.0]))
        if cand is not None:
            rec.log("world/trajectory/proposed", rr.LineStrips3D([cand], colors=[COLORS["proposed"]], radii=[0.5]))
        rec.log("plots/ao/objective", rr.Scalars([row["best_objective_bps_hz"]]))
        rec.log("plots/ao/nominal", rr.Scalars([row["rate_nominal_bps_hz"]]))
        rec.log("plots/ao/static_worst", rr.Scalars([row["rate_static_worst_bps_hz"]]))
        rec.log("plots/ao/mc_mean", rr.Scalars([row["rate_mc_mean_bps_hz"]]))
    rec.reset_time()


def _log_flight(rec, rr, system, sol, ev) -> None:
    rec.reset_time()
    rec.log("world/trajectory/final", rr.LineStrips3D([sol.q_m], colors=[COLORS["uav"]], radii=[0.8]), static=True)
    sinr_nom = sinr_from_rate(ev.slot_nominal_rate_bps_hz)
    sinr_worst = sinr_from_rate(ev.slot_worst_rate_bps_hz)
    for name in ("power_w", "sinr_nominal_db", "sinr_worst_db", "jamming_gain_nominal_db", "jamming_gain_worst_db"):
        rec.log(f"plots/slot/{name}", rr.SeriesLines(names=[name]), static=True)
    for n in range(system.n_slots):
        rec.set_time("flight_time", duration=(n + 1) * system.dt_s)
        rec.log("world/uav", rr.Points3D([sol.q_m[n + 1]], colors=[COLORS["uav"]], radii=[4.0], labels=["UAV"]))
        rec.log("plots/slot/power_w", rr.Scalars([sol.p_w[n]]))
        rec.log("plots/slot/sinr_nominal_db", rr.Scalars([_db(sinr_nom[n])]))
        rec.log("plots/slot/sinr_worst_db", rr.Scalars([_db(sinr_worst[n])]))
        rec.log("plots/slot/jamming_gain_nominal_db", rr.Scalars([_db(ev.slot_nominal_jamming_gain[n])]))
        rec.log("plots/slot/jamming_gain_worst_db", rr.Scalars([_db(ev.slot_worst_jamming_gain[n])]))
    rec.reset_time()
