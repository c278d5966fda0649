"""Sweeps: every combination of a figure's axes is one design run (a point) with its own directory.

``run_sweep`` computes the points a figure needs, in parallel (local processes by default, or a Dask
distributed cluster when a scheduler address is given), and reuses a point whose directory already
holds a result for exactly the same resolved parameters, algorithm code and environment (its
``key.json``; the fingerprints and the executor are :mod:`irs_lib.pipeline.reuse`'s). DVC decides
when a figure's sweep stage must run; the key decides which of its points must be recomputed, so
adding or changing one axis value computes only the new points. A point that another sweep beside it
has computed already (same parameters up to their assumptions, same code and environment:
:func:`point_twin`) is copied from there instead of computed again. A point that fails is recorded
with status ``failed`` and its reason; the others complete.

Each point runs single-threaded (BLAS threads pinned to 1), so its numbers do not depend on where it runs.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import socket
import time
import traceback
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field, replace
from itertools import product
from pathlib import Path

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits
from tqdm.auto import tqdm

from irs_lib.config.loading import params_from_dict
from irs_lib.config.resolve import resolve
from irs_lib.config.schema import Params, near_jammer_position
from irs_lib.core.errors import ClusterError, ConfigError, DiskFullError, IrsLibError, MemoryLimitError
from irs_lib.design.schemes import FarFieldDesign, run_scheme
from irs_lib.evaluation.evaluate import evaluate
from irs_lib.io import atomic
from irs_lib.io.results import SUMMARY_COLUMNS_FIRST
from irs_lib.io.run import HISTORY_FILE, RECORDING_FILE, TIMING_FILE, write_run
from irs_lib.io.solution import METRICS_FILE, SOLUTION_FILE, load_solution, save_config
from irs_lib.model.jammer import same_admissible_region
from irs_lib.pipeline.cost import expected_cost
from irs_lib.pipeline.limits import check_memory_limit
from irs_lib.pipeline.locks import sweep_lock
from irs_lib.pipeline.resources import PeakMemory, hit_memory_limit, memory_event, memory_limit
from irs_lib.pipeline.reuse import (
    KEY_FILE,
    SCHEDULER_ENV,
    PointLost,
    close_executor,
    code_fingerprint,
    environment_fingerprint,
    make_executor,
)

ATTEMPTS_FILE = ".attempts"      # one line per attempt at a point (pid@host); removed once the point is written
FAILURE_FILE = "failure.json"
MAX_ATTEMPTS = 3                 # attempts at a point whose worker process dies while computing it


@dataclass(frozen=True)
class SweepRun:
    """What :func:`run_sweep` did: the summary rows in point order, how many points it computed and
    reused, the ids of the points it found damaged (and recomputed) and of those it computed again
    after their worker died, the largest peak resident memory of a computed point (GiB) and the ids of
    the computed points whose files it copied from another sweep's point (:func:`point_twin`; they count
    as computed: they are this sweep's new points, with their own keys)."""

    rows: list[dict]
    computed: int
    reused: int
    damaged: list[str]
    retried: list[str] = field(default_factory=list)
    peak_rss_gb: float | None = None
    from_twins: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class Point:
    """One run of a sweep: its id, labels and the full parameter mapping (sweep removed); phase_bits_axis:
    its sweep varies design.phase_bits (the row then has a ``phase_bits`` column, empty for continuous phases);
    jammers_axis: its sweep varies the number of jammers K (the row then has an ``n_jammers`` column)."""

    point_id: str
    label: str
    scheme: str
    deployment: str | None
    params: dict
    phase_bits_axis: bool = False
    jammers_axis: bool = False

    def row(self) -> dict:
        sc = self.params["scenario"]
        irs = sc.get("irs")
        bits = {"phase_bits": self.params["design"]["phase_bits"]} if self.phase_bits_axis else {}
        k = {"n_jammers": len(sc["jammers"])} if self.jammers_axis else {}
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
            **bits,
            **k,
        }


def _num(x: float) -> str:
    return f"{x:g}".replace("-", "m").replace(".", "p")


def bits_id(bits: int | None) -> str:
    """The point-id part of design.phase_bits on a sweep's phase_bits axis: ``b3``, ``bc`` for continuous."""
    return "bc" if bits is None else f"b{int(bits)}"


def jammers_id(k: int) -> str:
    """The point-id part of the number of jammers on a sweep's n_jammers axis: ``K2``."""
    return f"K{int(k)}"


def _point_jammers(d: dict) -> list[tuple]:
    """The jammers of a point's parameter mapping as Params.jammer_list gives them (centre, radius m, power dBm)."""
    sc = d["scenario"]
    if not sc.get("jammers"):
        return [(tuple(sc["jammer_center_m"]), float(sc["jammer_radius_m"]), float(d["radio"]["jammer_power_dbm"]))]
    return [(tuple(j["center_m"]), float(j["radius_m"]), float(j["power_dbm"])) for j in sc["jammers"]]


def sweep_points(params: Params) -> list[Point]:
    """The points of a parameter file's sweep (validated), in a fixed order, without duplicates.

    With ``sweep.phase_bits`` each point's id ends in ``_b<bits>`` (``_bc``: continuous phases); a
    ``quantised`` scheme takes only the b values (it needs bits), ``no_irs`` has no phases: one point per
    D_m and p_m, continuous, without the suffix. With ``sweep.n_jammers`` each point takes the first K jammers
    of ``scenario.jammers`` and its id ends in ``_K<K>`` (every scheme: no_irs is jammed too); a ``near_jammer``
    deployment is then placed among those K. Without these axes the ids are those of the other axes.
    ``no_irs`` points are designed without ``design.warm_start`` (it has no IRS channel, so the far-field and
    the exact model are the same problem: a sweep on the exact channel designs them once)."""
    if params.sweep is None:
        raise ConfigError(f"{params.name}: the parameter file has no sweep section")
    sw = params.sweep
    base = params.model_dump(mode="json")
    base.pop("sweep")
    pms = sw.jammer_power_dbm or [params.radio.jammer_power_dbm]
    elements = sw.irs_elements or [None]
    bits_axis = sw.phase_bits is not None
    all_bits = sw.phase_bits if bits_axis else [None]
    jammers_axis = sw.n_jammers is not None
    all_k = sw.n_jammers if jammers_axis else [None]
    out: dict[str, Point] = {}
    for label, radius, pm, el, bits, k in product(sw.schemes, sw.jammer_radius_m, pms, elements, all_bits, all_k):
        scheme, _, dep = label.partition("@")
        if bits_axis and scheme == "quantised" and bits is None:
            continue            # rounding to continuous phases is the proposed design itself
        d = json.loads(json.dumps(base))
        d["design"]["scheme"] = scheme
        d["scenario"]["jammer_radius_m"] = radius
        d["radio"]["jammer_power_dbm"] = pm
        if d["scenario"].get("jammers"):           # the axes vary jammer 0, the single keys' jammer
            d["scenario"]["jammers"][0].update(radius_m=radius, power_dbm=pm)
        if jammers_axis:
            d["scenario"]["jammers"] = d["scenario"]["jammers"][:k]
        if scheme == "no_irs":
            d["scenario"]["irs"] = None
            # no IRS, no IRS channel: both channel models are the same link, so there is no far-field design
            # to start from (a warm start would run Algorithm 2 twice on the same problem)
            d["design"]["warm_start"] = "none"
            el_id = "L0"
        else:
            irs = d["scenario"]["irs"] or {"lx": 1, "lz": 1}
            if dep:
                where = sw.deployments[dep]
                jammers = _point_jammers(d) if jammers_axis else params.jammer_list()
                irs["position_m"] = (near_jammer_position(jammers, where, f"sweep.deployments.{dep}")
                                     if isinstance(where, str) else list(where))
            if el is not None:
                irs["lx"], irs["lz"] = int(el[0]), int(el[1])
            irs["n_elements"] = None
            d["scenario"]["irs"] = irs
            el_id = f"L{irs['lx']}x{irs['lz']}"
        pid = f"{label.replace('@', '-')}_D{_num(radius)}_pm{_num(pm)}_{el_id}"
        if bits_axis:
            d["design"]["phase_bits"] = None if scheme == "no_irs" else bits
            pid += "" if scheme == "no_irs" else f"_{bits_id(bits)}"
        if jammers_axis:
            pid += f"_{jammers_id(k)}"
        d["name"] = pid
        params_from_dict(d)  # validate every point before any work
        out.setdefault(pid, Point(pid, label, scheme, dep or None, d, bits_axis, jammers_axis))
    return list(out.values())


def point_key(point: Point, fingerprint: str, environment: str | None = None) -> str:
    """The key a point's result is reused under: its resolved parameters, the algorithm code and the environment."""
    env = environment_fingerprint() if environment is None else environment
    blob = json.dumps({"params": point.params, "code": fingerprint, "environment": env}, sort_keys=True).encode()
    return hashlib.sha256(blob).hexdigest()


def design_key(point_params: dict, fingerprint: str, environment: str) -> str:
    """The key of what a point computes: its parameters without ``assumptions`` (their prose changes no number),
    the algorithm code and the environment. Recorded in every point's key.json, so that another sweep can find
    the same computation (:func:`point_twin`, :func:`far_field_twin`)."""
    params = {k: v for k, v in point_params.items() if k != "assumptions"}
    blob = json.dumps({"params": params, "code": fingerprint, "environment": environment}, sort_keys=True).encode()
    return hashlib.sha256(blob).hexdigest()


def far_field_params(point_params: dict) -> dict | None:
    """The parameters of the far-field design that a ``design.warm_start: far_field`` point starts from: its own
    with ``scenario.channel_model: far_field``, the far-field model's own admissible region
    (``evaluation.jammer_exclusion: null``, whatever the point's: the warm start designs on
    ``with_channel_model(system, "far_field")``) and no warm start, what :func:`irs_lib.design.schemes.run_scheme`
    designs first; None for a point without a warm start."""
    if point_params["design"].get("warm_start") != "far_field":
        return None
    d = json.loads(json.dumps(point_params))
    d["scenario"]["channel_model"] = "far_field"
    d["evaluation"]["jammer_exclusion"] = None
    d["design"]["warm_start"] = "none"
    return d


def _sibling_point(out: Path, point_id: str, want: str, needs: tuple[str, ...] = ()) -> Path | None:
    """The first (in sorted order) complete, intact point ``<point_id>`` of another sweep beside ``out``
    (``out/../*/<point_id>``, ``out``'s own excepted) whose key.json's design key is ``want`` and whose
    recorded files include ``needs``; candidates that cannot be read or have a damaged file are skipped."""
    for candidate in sorted(out.parent.glob(f"*/{point_id}")):
        if candidate.parent == out:
            continue
        try:
            recorded = json.loads((candidate / KEY_FILE).read_text())
            if recorded.get("design_key") != want or not set(needs) <= set(recorded["files"]):
                continue
        except (OSError, ValueError, AttributeError, KeyError, TypeError):
            continue
        if not damaged_files(candidate):
            return candidate
    return None


def far_field_twin(out: Path, point: Point, fingerprint: str, environment: str) -> Path | None:
    """A complete, intact point of another sweep beside ``out`` (``out/../*/<point id>``) that computed the
    far-field design ``point`` starts from: its key.json's design key is that of :func:`far_field_params`
    (same parameters up to their assumptions, same code, same environment) and no file is damaged. None
    when there is none (or the point has no warm start); the point then designs it itself, to the same bytes."""
    twin_params = far_field_params(point.params)
    if twin_params is None:
        return None
    return _sibling_point(out, point.point_id, design_key(twin_params, fingerprint, environment))


def point_twin(out: Path, point: Point, fingerprint: str, environment: str, rrd: bool = False) -> Path | None:
    """A complete, intact point of another sweep beside ``out`` (``out/../*/<point id>``) that computed ``point``
    itself: its key.json's design key is the point's own (same parameters up to their assumptions, same code,
    same environment) and no file is damaged; with ``rrd`` (the point writes a recording) only one that holds
    run.rrd. The first in sorted order; None when there is none: the point is then computed.

    Its files are the point's (:func:`run_point` copies them): Algorithm 2 and the evaluator are deterministic
    and seeded by the parameters, so equal design keys give the same bytes (a test compares them with the
    point computed alone). The reuse is content-addressed, not ordered: it is correct whatever order DVC runs
    the sweep stages in, and a twin that does not exist yet (or is damaged) only means the point is computed."""
    return _sibling_point(out, point.point_id, design_key(point.params, fingerprint, environment),
                          (RECORDING_FILE,) if rrd else ())


def _far_field_design(twin: Path) -> FarFieldDesign | None:
    """The far-field design a twin point holds; None when this process cannot read it (e.g. a cluster worker
    that does not see the directory): the point then designs it itself."""
    try:
        solution, _, _ = load_solution(twin)
        iterations = len(pd.read_csv(twin / HISTORY_FILE)) - 1
    except (OSError, ValueError, IrsLibError):
        return None
    return FarFieldDesign(solution, iterations)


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


@dataclass(frozen=True)
class PointResult:
    """What :func:`run_point` returns: the point's summary row, which attempt wrote it (1 = the first; more
    when a worker died while computing it), its peak resident memory (GiB, :mod:`irs_lib.pipeline.resources`;
    None for a point copied from its twin) and whether its files were copied from its twin (:func:`point_twin`)."""

    row: dict
    attempt: int
    peak_rss_gb: float | None
    from_twin: bool = False


def _start_attempt(out: Path) -> int:
    """Record an attempt at the point in out/.attempts (one line per attempt: pid@host) and return its
    number; what an earlier attempt left (its worker died mid-point) is removed first."""
    out.mkdir(parents=True, exist_ok=True)
    marker = out / ATTEMPTS_FILE
    previous = marker.read_text().splitlines() if marker.is_file() else []
    for f in out.iterdir() if previous else ():
        if f.name != ATTEMPTS_FILE:
            shutil.rmtree(f) if f.is_dir() else f.unlink()
    atomic.write_text(marker, "".join(f"{line}\n" for line in [*previous, f"{os.getpid()}@{socket.gethostname()}"]))
    return len(previous) + 1


def _record_failure(out: Path, attempt: int, reason: str, trace: str, peak_gb: float | None) -> PointResult:
    atomic.write_json(out / FAILURE_FILE, {"reason": reason, "traceback": trace})
    (out / ATTEMPTS_FILE).unlink(missing_ok=True)
    return PointResult({"status": "failed", "failure": reason}, attempt, peak_gb)


def _copy_twin(out: Path, twin: Path, point_params: dict, want: str, rrd: bool) -> dict | None:
    """Write the point from its twin (:func:`point_twin`): the twin's solution.npz, history.csv, metrics.json
    (last, as :func:`irs_lib.io.run.write_run` writes it) and, with ``rrd``, run.rrd, copied; its own config.json
    (its own parameters, assumptions included: :func:`irs_lib.io.solution.save_config`, as computing it writes
    it); the twin's timing.json with ``computed_in``, the twin's directory relative to the point. Returns the
    metrics; None, with nothing written, when this process cannot read the twin (e.g. a cluster worker that does
    not see it) or the twin no longer holds the point's design (design key ``want``) with the files its key.json
    recorded (every copied byte is checked against them): the point is then computed."""
    copied = [SOLUTION_FILE, HISTORY_FILE, *([RECORDING_FILE] if rrd else [])]
    try:
        recorded = json.loads((twin / KEY_FILE).read_text())
        data = {name: (twin / name).read_bytes() for name in [*copied, TIMING_FILE, METRICS_FILE]}
        if recorded["design_key"] != want or any(hashlib.sha256(b).hexdigest() != recorded["files"][name]
                                                 for name, b in data.items()):
            return None
        timing = {**json.loads(data.pop(TIMING_FILE)), "computed_in": os.path.relpath(twin, out)}
        metrics = json.loads(data[METRICS_FILE])
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None
    params = params_from_dict(point_params)
    for name in copied:
        atomic.write_bytes(out / name, data[name])
    save_config(out, params, resolve(params))
    atomic.write_json(out / TIMING_FILE, timing)
    atomic.write_bytes(out / METRICS_FILE, data[METRICS_FILE])         # last: the directory is complete
    return metrics


def run_point(point_params: dict, out_dir: str, key: str, rrd: bool = True,
              max_memory_gb: float | None = None, fingerprints: tuple[str, str] | None = None,
              far_field_dir: str | None = None, twin_dir: str | None = None) -> PointResult:
    """Design, evaluate and write one point (its row, attempt and peak memory: :class:`PointResult`).

    far_field_dir: a point of another sweep holding the far-field design this (warm-started) point starts
    from (:func:`far_field_twin`): read instead of designed again; the point's files are the same bytes
    either way, and its timing.json names the directory (``far_field_design_from``).

    twin_dir: a point of another sweep that computed this very point (:func:`point_twin`): its files are
    copied instead of computed again (:func:`_copy_twin`: the same bytes, its own config.json, the twin's
    timing.json naming it, ``computed_in``), then key.json is written as for a computed point. The copy
    happens here, in the worker, rather than in the sweep's own process, so that a copied point goes through
    the same attempts, failure record, full-disk clean-up and key.json as a computed one; a worker that
    cannot read the twin, or finds it changed since the sweep chose it, computes the point.

    A failure of the point is recorded (failure.json, status ``failed``) and returned, never raised; so
    is a point that needs more than ``max_memory_gb`` GiB (:func:`irs_lib.pipeline.resources.memory_limit`),
    one whose workers died in MAX_ATTEMPTS attempts, and one on a worker whose code or environment
    fingerprint differs from ``fingerprints`` (the sweep's own: its key says they computed it). A full
    disk is not the point's failure: its partial files are removed and DiskFullError stops the sweep."""
    threadpool_limits(1)

    out = Path(out_dir)
    try:
        attempt = _start_attempt(out)
        if fingerprints is not None and (code_fingerprint(), environment_fingerprint()) != tuple(fingerprints):
            return _record_failure(out, attempt, f"EnvironmentMismatch: the worker computing {out.name} runs "
                                   "other code or another environment.lock than the sweep (their fingerprints "
                                   "differ); start every worker from the same checkout and .venv", "", None)
        if attempt > MAX_ATTEMPTS:
            cap = "" if max_memory_gb is None else (f"; under --max-memory-gb {max_memory_gb:g} a library that "
                                                     "cannot allocate may abort its process")
            return _record_failure(out, attempt, f"WorkerLost: the worker process computing {out.name} died in "
                                   f"each of {MAX_ATTEMPTS} attempts (killed, or out of memory{cap})", "", None)
        fp, env = fingerprints or (code_fingerprint(), environment_fingerprint())
        own_design_key = design_key(point_params, fp, env)
        peak = PeakMemory().start()
        t0 = time.perf_counter()
        try:
            metrics = None if twin_dir is None else _copy_twin(out, Path(twin_dir), point_params, own_design_key, rrd)
            copied = metrics is not None
            if not copied:
                with memory_limit(max_memory_gb):           # the design and its evaluation; the files are small
                    params = params_from_dict(point_params)
                    far_field = None if far_field_dir is None else _far_field_design(Path(far_field_dir))
                    if far_field is None:
                        far_field_dir = None
                    run = run_scheme(params, far_field=far_field)
                if max_memory_gb is not None and memory_event(run.result.events):
                    raise MemoryError(memory_event(run.result.events))
                provenance = {} if far_field_dir is None else {
                    "far_field_design_from": os.path.relpath(far_field_dir, out)}
                recorded: dict = {}          # the peak timing.json records is the one the point reports

                def resources() -> dict:
                    recorded.update(peak.record(), **provenance)
                    return recorded
                write_run(out, run, time.perf_counter() - t0, rrd=rrd, resources=resources)
                metrics = run.metrics()
            atomic.write_json(out / KEY_FILE, {"key": key, "design_key": own_design_key,
                                               "files": _file_hashes(out)})   # last: the point is complete
            (out / ATTEMPTS_FILE).unlink(missing_ok=True)
            return PointResult(_metrics_row(metrics), attempt, None if copied else recorded["peak_rss_gb"],
                               from_twin=copied)
        except DiskFullError:
            raise
        except Exception as exc:  # noqa: BLE001 - a failing point must not stop the sweep
            if max_memory_gb is not None and hit_memory_limit(exc):
                exc = MemoryLimitError(f"{out.name} needs more memory than --max-memory-gb {max_memory_gb:g} "
                                       f"allows ({type(exc).__name__}: {exc})")
            return _record_failure(out, attempt, f"{type(exc).__name__}: {exc}", traceback.format_exc(), peak.gb())
    except Exception as exc:
        if atomic.is_disk_full(exc):
            shutil.rmtree(out, ignore_errors=True)        # nothing partly written stays behind
            raise exc if isinstance(exc, DiskFullError) else atomic.disk_full(out) from None
        raise


def _metric_columns(m: dict) -> dict:
    """The scalar entries of metrics.json (lists of strings, e.g. events, joined with ' | ')."""
    out = {}
    for k, v in m.items():
        if isinstance(v, (int, float, str)) or v is None:
            out[k] = v
        elif isinstance(v, list) and all(isinstance(x, str) for x in v):
            out[k] = " | ".join(v)
    return out


def _metrics_row(m: dict) -> dict:
    """A point's summary row from its metrics (metrics.json): its status and scalar entries."""
    return {"status": m.get("status", "ok"), **_metric_columns(m)}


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
    return _metrics_row(json.loads((out / METRICS_FILE).read_text())), []


def _lost_point(out: Path, reason: str) -> PointResult:
    """The failure of a point whose workers kept dying (the Dask scheduler gave up on it)."""
    out.mkdir(parents=True, exist_ok=True)
    marker = out / ATTEMPTS_FILE
    attempts = len(marker.read_text().splitlines()) if marker.is_file() else 1
    return _record_failure(out, attempts, reason, "", None)


def _compute(todo: list[tuple[Point, str, str | None, str | None]], out: Path, rrd: bool, max_memory_gb: float | None,
             workers: int | None, scheduler: str | None, bar, fingerprints: tuple[str, str]) -> dict[str, PointResult]:
    """Run every point of ``todo`` on the executor; returns their results by point id.

    A local worker process that dies (SIGKILL, the kernel's OOM killer, a native abort under a memory
    cap) breaks the whole process pool: the finished points are kept, the pool is made again and the
    others are resubmitted (each point's own attempts are bounded by MAX_ATTEMPTS, see run_point). A Dask
    cluster reschedules a lost worker's point itself."""
    done: dict[str, PointResult] = {}
    restarts = 0
    while len(done) < len(todo):
        # the longest first, the points copied from a twin last (a stable sort: equal costs keep the file order)
        pending = sorted((t for t in todo if t[0].point_id not in done),
                         key=lambda t: (t[3] is not None, -expected_cost(t[0].params)))
        # under a memory cap each worker starts fresh (irs_lib.pipeline.reuse.LOCAL_START_METHOD)
        ex, submit, result = make_executor(workers, scheduler, fresh=max_memory_gb is not None)
        cancel, futs = True, {}
        try:
            futs = {p.point_id: submit(run_point, p.params, str(out / p.point_id), key, rrd, max_memory_gb,
                                       fingerprints, far, twin) for p, key, far, twin in pending}
            for pid, fut in futs.items():
                try:
                    done[pid] = result(fut)
                except PointLost as exc:
                    done[pid] = _lost_point(out / pid, str(exc))
                bar.update(1)
            cancel = False
        except BrokenProcessPool:
            for pid, fut in futs.items():
                if pid not in done and fut.done() and fut.exception() is None:
                    done[pid] = fut.result()
                    bar.update(1)
            restarts += 1
            if restarts > MAX_ATTEMPTS * len(todo):
                raise IrsLibError(f"{out}: the local worker processes keep dying ({restarts} times), "
                                  "even between points; see the system log (out of memory?)") from None
        finally:
            close_executor(ex, cancel=cancel)
    return done


def run_sweep(params: Params, out_dir: str | Path, *, workers: int | None = None, scheduler: str | None = None,
              rrd: bool = True, progress: bool = True, max_memory_gb: float | None = None,
              announce=print) -> SweepRun:
    """Compute (or reuse) every point of the sweep under out_dir; returns the summary rows in point order
    with the counts of computed, reused and damaged points, the retried points, the largest peak
    memory of a computed point and the points copied from their twins (:class:`SweepRun`).

    A point to be computed that another sweep beside out_dir has computed already (:func:`point_twin`,
    found here, in the sweep's own process) is copied from there by its worker (:func:`run_point`);
    a warm-started one whose far-field design another sweep holds (:func:`far_field_twin`) starts from it.

    Directories of points no longer in the sweep are removed. ``workers`` local processes (default:
    IRS_LIB_WORKERS, else all cores) or, when ``scheduler`` (or the environment variable IRS_LIB_DASK_SCHEDULER)
    names a Dask scheduler address, that cluster's workers (they must see the same file system).
    ``max_memory_gb`` caps each point's memory (:func:`irs_lib.pipeline.resources.memory_limit`; a point past it
    fails with its name). The directory is locked for the whole sweep
    (:func:`irs_lib.pipeline.locks.sweep_lock`: a second sweep of it is refused); ``announce`` prints the lines
    about damaged points and a stale lock.

    A full disk (DiskFullError) or a lost Dask scheduler (ClusterError) stops the sweep with one error
    that says how many points are complete: those are kept, with their keys, and a rerun computes only the
    rest.
    """
    points = sweep_points(params)
    max_memory_gb = check_memory_limit(max_memory_gb)
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        if atomic.is_disk_full(exc):
            raise atomic.disk_full(out) from None
        raise
    with sweep_lock(out, announce=announce):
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
                announce(f"point {p.point_id}: damaged ({'; '.join(damaged)}); recomputing")
            if cached is not None:
                rows[p.point_id] = cached
            else:
                if (out / p.point_id).exists():
                    shutil.rmtree(out / p.point_id)
                far, twin = far_field_twin(out, p, fp, env), point_twin(out, p, fp, env, rrd)
                todo.append((p, key, None if far is None else str(far.resolve()),
                             None if twin is None else str(twin.resolve())))
        results: dict[str, PointResult] = {}
        if todo:
            os.environ.setdefault("OMP_NUM_THREADS", "1")
            os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
            dask = scheduler or os.environ.get(SCHEDULER_ENV)
            try:
                if len(todo) == 1 and not dask and max_memory_gb is None:
                    p, key, far, twin = todo[0]
                    results[p.point_id] = run_point(p.params, str(out / p.point_id), key, rrd, None, (fp, env),
                                                    far, twin)
                else:
                    with tqdm(total=len(todo), desc=f"sweep {params.name}", leave=False,
                              disable=None if progress else True) as bar:
                        results = _compute(todo, out, rrd, max_memory_gb, workers, scheduler, bar, (fp, env))
            except (DiskFullError, ClusterError) as exc:
                complete = sum(_cached_row(out / p.point_id, point_key(p, fp, env))[0] is not None for p in points)
                raise type(exc)(f"{exc}; {complete} of {len(points)} points are complete and kept in {out}, "
                                "a rerun computes only the rest") from None
        rows.update({pid: r.row for pid, r in results.items()})
        summary = [{**p.row(), **rows[p.point_id]} for p in points]
        retried = [p.point_id for p, *_ in todo if results[p.point_id].attempt > 1]
        peaks = [r.peak_rss_gb for r in results.values() if r.peak_rss_gb is not None]
        from_twins = [p.point_id for p, *_ in todo if results[p.point_id].from_twin]
        return SweepRun(summary, len(todo), len(points) - len(todo), damaged_points, retried,
                        max(peaks) if peaks else None, from_twins)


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
