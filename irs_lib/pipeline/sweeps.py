"""Sweeps: every combination of a figure's axes is one design run (a point) with its own directory.

``run_sweep`` computes the points a figure needs, in parallel (local processes by default, or a Dask
distributed cluster when a scheduler address is given), and reuses a point whose directory already
holds a result for exactly the same resolved parameters, algorithm code and environment (its
``key.json``; the fingerprints and the executor are :mod:`irs_lib.pipeline.reuse`'s). DVC decides
when a figure's sweep stage must run; the key decides which of its points must be recomputed, so
adding or changing one axis value computes only the new points. A point that fails is recorded with
status ``failed`` and its reason; the others complete.

Each point runs single-threaded (BLAS threads pinned to 1), so its numbers do not depend on where it runs.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
import traceback
from dataclasses import dataclass, replace
from itertools import product
from pathlib import Path

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits
from tqdm.auto import tqdm

from irs_lib.config.loading import params_from_dict
from irs_lib.config.schema import Params
from irs_lib.core.errors import ConfigError
from irs_lib.design.schemes import run_scheme
from irs_lib.evaluation.evaluate import evaluate
from irs_lib.io import atomic
from irs_lib.io.results import SUMMARY_COLUMNS_FIRST
from irs_lib.io.run import write_run
from irs_lib.io.solution import METRICS_FILE, load_solution
from irs_lib.model.jammer import same_admissible_region
from irs_lib.pipeline.reuse import (
    KEY_FILE,
    SCHEDULER_ENV,
    close_executor,
    code_fingerprint,
    environment_fingerprint,
    make_executor,
)


@dataclass(frozen=True)
class SweepRun:
    """What :func:`run_sweep` did: the summary rows in point order, how many points it computed and
    reused, and the ids of the points it found damaged (and recomputed)."""

    rows: list[dict]
    computed: int
    reused: int
    damaged: list[str]


@dataclass(frozen=True)
class Point:
    """One run of a sweep: its id, labels and the full parameter mapping (sweep removed)."""

    point_id: str
    label: str
    scheme: str
    deployment: str | None
    params: dict

    def row(self) -> dict:
        sc = self.params["scenario"]
        irs = sc.get("irs")
        return {
            "point": self.point_id,
            "label": self.label,
            "scheme": self.scheme,
            "deployment": self.deployment or "",
            "jammer_radius_m": sc["jammer_radius_m"],
            "jammer_power_dbm": self.params["radio"]["jammer_power_dbm"],
            "irs_lx": irs["lx"] if irs else 0,
            "irs_lz": irs["lz"] if irs else 0,
            "n_elements": irs["lx"] * irs["lz"] if irs else 0,
        }


def _num(x: float) -> str:
    return f"{x:g}".replace("-", "m").replace(".", "p")


def sweep_points(params: Params) -> list[Point]:
    """The points of a parameter file's sweep (validated), in a fixed order, without duplicates."""
    if params.sweep is None:
        raise ConfigError(f"{params.name}: the parameter file has no sweep section")
    sw = params.sweep
    base = params.model_dump(mode="json")
    base.pop("sweep")
    pms = sw.jammer_power_dbm or [params.radio.jammer_power_dbm]
    elements = sw.irs_elements or [None]
    out: dict[str, Point] = {}
    for label, radius, pm, el in product(sw.schemes, sw.jammer_radius_m, pms, elements):
        scheme, _, dep = label.partition("@")
        d = json.loads(json.dumps(base))
        d["design"]["scheme"] = scheme
        d["scenario"]["jammer_radius_m"] = radius
        d["radio"]["jammer_power_dbm"] = pm
        if scheme == "no_irs":
            d["scenario"]["irs"] = None
            el_id = "L0"
        else:
            irs = d["scenario"]["irs"] or {"lx": 1, "lz": 1}
            if dep:
                irs["position_m"] = list(sw.deployments[dep])
            if el is not None:
                irs["lx"], irs["lz"] = int(el[0]), int(el[1])
            irs["n_elements"] = None
            d["scenario"]["irs"] = irs
            el_id = f"L{irs['lx']}x{irs['lz']}"
        pid = f"{label.replace('@', '-')}_D{_num(radius)}_pm{_num(pm)}_{el_id}"
        d["name"] = pid
        params_from_dict(d)  # validate every point before any work
        out.setdefault(pid, Point(pid, label, scheme, dep or None, d))
    return list(out.values())


def point_key(point: Point, fingerprint: str, environment: str | None = None) -> str:
    """The key a point's result is reused under: its resolved parameters, the algorithm code and the environment."""
    env = environment_fingerprint() if environment is None else environment
    blob = json.dumps({"params": point.params, "code": fingerprint, "environment": env}, sort_keys=True).encode()
    return hashlib.sha256(blob).hexdigest()


def _file_hashes(folder: Path) -> dict[str, str]:
    """sha256 of every file of a point directory (key.json itself excepted), by name."""
    return {f.name: hashlib.sha256(f.read_bytes()).hexdigest() for f in sorted(folder.iterdir())
            if f.is_file() and f.name != KEY_FILE and not f.name.startswith(".")}


def damaged_files(folder: Path) -> list[str]:
    """Files of a point whose content no longer matches the hashes recorded when it was written
    (missing, truncated or edited), with the reason; empty when the point is intact."""
    try:
        recorded = json.loads((folder / KEY_FILE).read_text())["files"]
    except (FileNotFoundError, KeyError, TypeError, json.JSONDecodeError):
        return [f"{KEY_FILE} (missing or unreadable)"]
    out = []
    for name, digest in recorded.items():
        f = folder / name
        if not f.is_file():
            out.append(f"{name} (missing)")
        elif hashlib.sha256(f.read_bytes()).hexdigest() != digest:
            out.append(f"{name} (content differs from the hash recorded when it was written)")
    return out


def run_point(point_params: dict, out_dir: str, key: str, rrd: bool = True) -> dict:
    """Design, evaluate and write one point; returns its summary row. Never raises: failures are reported."""
    threadpool_limits(1)

    out = Path(out_dir)
    t0 = time.perf_counter()
    try:
        params = params_from_dict(point_params)
        run = run_scheme(params)
        write_run(out, run, time.perf_counter() - t0, rrd=rrd)
        atomic.write_json(out / KEY_FILE, {"key": key, "files": _file_hashes(out)})      # last: the point is complete
        return {"status": run.result.status, **_metric_columns(run.metrics())}
    except Exception as exc:  # noqa: BLE001 - a failing point must not stop the sweep
        reason = f"{type(exc).__name__}: {exc}"
        atomic.write_json(out / "failure.json", {"reason": reason, "traceback": traceback.format_exc()})
        return {"status": "failed", "failure": reason}


def _metric_columns(m: dict) -> dict:
    """The scalar entries of metrics.json (lists of strings, e.g. events, joined with ' | ')."""
    out = {}
    for k, v in m.items():
        if isinstance(v, (int, float, str)) or v is None:
            out[k] = v
        elif isinstance(v, list) and all(isinstance(x, str) for x in v):
            out[k] = " | ".join(v)
    return out


def _cached_row(out: Path, key: str) -> tuple[dict | None, list[str]]:
    """(summary row, []) of a point that can be reused: same key and every file intact; else
    (None, the damaged files by name; empty when the point is simply absent or stale)."""
    try:
        if json.loads((out / KEY_FILE).read_text())["key"] != key:
            return None, []
    except (FileNotFoundError, KeyError, TypeError, json.JSONDecodeError):
        return None, []
    damaged = damaged_files(out)
    if damaged:
        return None, damaged
    m = json.loads((out / METRICS_FILE).read_text())
    return {"status": m.get("status", "ok"), **_metric_columns(m)}, []


def run_sweep(params: Params, out_dir: str | Path, *, workers: int | None = None, scheduler: str | None = None,
              rrd: bool = True, progress: bool = True) -> SweepRun:
    """Compute (or reuse) every point of the sweep under out_dir; returns the summary rows in point order
    with the counts of computed, reused and damaged points (:class:`SweepRun`).

    Directories of points no longer in the sweep are removed. ``workers`` local processes (default: all
    cores) or, when ``scheduler`` (or the environment variable IRS_LIB_DASK_SCHEDULER) names a Dask
    scheduler address, that cluster's workers (they must see the same file system).
    """
    points = sweep_points(params)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    wanted = {p.point_id for p in points}
    for d in out.iterdir():
        if d.is_dir() and d.name not in wanted:
            shutil.rmtree(d)
    fp, env = code_fingerprint(), environment_fingerprint()
    rows: dict[str, dict] = {}
    todo = []
    damaged_points = []
    for p in points:
        key = point_key(p, fp, env)
        cached, damaged = _cached_row(out / p.point_id, key)
        if damaged:
            damaged_points.append(p.point_id)
            print(f"point {p.point_id}: damaged ({'; '.join(damaged)}); recomputing", flush=True)
        if cached is not None:
            rows[p.point_id] = cached
        else:
            if (out / p.point_id).exists():
                shutil.rmtree(out / p.point_id)
            todo.append((p, key))
    if todo:
        os.environ.setdefault("OMP_NUM_THREADS", "1")
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
        if len(todo) == 1 and not (scheduler or os.environ.get(SCHEDULER_ENV)):
            p, key = todo[0]
            rows[p.point_id] = run_point(p.params, str(out / p.point_id), key, rrd)
        else:
            ex, submit, result = make_executor(workers, scheduler)
            try:
                futs = {p.point_id: submit(run_point, p.params, str(out / p.point_id), key, rrd) for p, key in todo}
                bar = None
                if progress:

                    bar = tqdm(total=len(futs), desc=f"sweep {params.name}", leave=False)
                for pid, fut in futs.items():
                    rows[pid] = result(fut)
                    if bar is not None:
                        bar.update(1)
                if bar is not None:
                    bar.close()
            finally:
                close_executor(ex)
    summary = []
    for p in points:
        summary.append({**p.row(), **rows[p.point_id]})
    return SweepRun(summary, len(todo), len(points) - len(todo), damaged_points)


def write_summary(rows: list[dict], path: str | Path) -> Path:
    """The sweep's summary CSV (one row per point; numbers only from the points' metrics.json).

    Columns: SUMMARY_COLUMNS_FIRST, then the rest by name, so that a reused point (read back from its
    metrics.json) and a freshly computed one give the same file."""
    df = pd.DataFrame(rows)
    cols = SUMMARY_COLUMNS_FIRST + sorted(c for c in df.columns if c not in SUMMARY_COLUMNS_FIRST)
    df = df.reindex(columns=cols)
    return atomic.write_text(path, df.to_csv(index=False, float_format="%.12g"))


def reevaluate_min_distance(params: Params, out_dir: str | Path) -> list[dict]:
    """Re-evaluate every finished point for each admissible jammer-IRS distance of sweep.min_irs_distance_m.

    Returns rows (point, label, jammer_radius_m, min_irs_distance_m, the point's metrics with the
    evaluator's rates for that distance). The designs are not recomputed: only the evaluator's
    admissible region changes. Where it does not change (no IRS, or an exclusion ball that does not
    reach the hemisphere at either distance, or the point's own distance) the point's own certified
    metrics are the answer and nothing is recomputed.
    """
    distances = params.sweep.min_irs_distance_m if params.sweep else None
    if not distances:
        return []
    rows = []
    for p in sweep_points(params):
        d = Path(out_dir) / p.point_id
        if not (d / METRICS_FILE).is_file():
            continue
        sol, pp, system = load_solution(d)
        own = json.loads((d / METRICS_FILE).read_text())
        for dist in distances:
            if system.irs_m is not None and dist > float(np.linalg.norm(system.irs_m - system.jammer_center_m)):
                continue  # the nominal centre would be inadmissible
            unchanged = same_admissible_region(system, dist)
            metrics = own if unchanged else evaluate(sol, replace(system, jammer_irs_min_distance_m=float(dist)),
                                                     pp.evaluation).metrics()
            rows.append({**p.row(), "min_irs_distance_m": dist, **own, **metrics})
    return rows
