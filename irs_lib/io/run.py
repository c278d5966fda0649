"""A run directory: the solution files of :mod:`irs_lib.io.solution` plus the run's history, timings
and recording.

Files: ``solution.npz`` and ``config.json`` (the solution format), ``history.csv`` (one row per
Algorithm-2 iteration, no timings), ``run.rrd`` (optional rerun recording), ``timing.json`` (wall time,
the SDR check's time, the per-iteration times and, from a sweep point or ``solve``, the run's peak
resident memory: these are not reproducible) and, written last, ``metrics.json``. A directory without
``metrics.json`` is incomplete.

The recording is written in a temporary directory first and copied into place by the atomic writer:
rerun's own file writer, meeting a full disk, raised in one try and hung in the next (measured on a
300 kB tmpfs), while the atomic writer removes its temporary and names the file
(:class:`~irs_lib.core.errors.DiskFullError`). rerun-sdk 0.41 keeps the threads of a dropped recording
stream until it sweeps its orphaned recordings (``rr.init`` does, for the same reason): measured, 4
threads and 1.6 MB of resident memory more per recording in a process that writes many (a sweep's
worker, the soak). write_run runs that sweep after each recording, which reclaims the recording's own
stream; the blueprint's in-memory stream still keeps its 2 threads (1.1 MB per recording, measured:
about 50 MB and 100 threads for a worker that writes 50 points; docs/cluster.md).
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import rerun as rr

from irs_lib.design.schemes import SchemeRun
from irs_lib.io import atomic
from irs_lib.io.recording import record_run
from irs_lib.io.solution import METRICS_FILE, save_solution

HISTORY_FILE = "history.csv"
TIMING_FILE = "timing.json"
RECORDING_FILE = "run.rrd"


def write_run(out_dir: str | Path, run: SchemeRun, wall_s: float, rrd: bool = True,
              resources: Callable[[], dict] | None = None) -> Path:
    """Write solution.npz, config.json, history.csv, run.rrd (optional), timing.json and, last, metrics.json.

    ``resources``, if given, is called once the recording is written and its entries are added to
    timing.json (e.g. the run's peak memory, :func:`irs_lib.pipeline.resources.PeakMemory.record`)."""
    out = Path(out_dir)
    atomic.remove_stale_temporaries(out)
    (out / METRICS_FILE).unlink(missing_ok=True)        # the directory is complete only once metrics.json is back
    save_solution(out, run.result.solution, run.params, run.system)
    hist = pd.DataFrame(run.result.history)
    time_columns = [c for c in hist.columns if c.startswith("time_")]
    atomic.write_text(out / HISTORY_FILE, hist.drop(columns=time_columns).to_csv(index=False, float_format="%.12g"))
    if rrd:
        with tempfile.TemporaryDirectory(prefix="irs_lib-rrd-") as tmp:
            atomic.write_bytes(out / RECORDING_FILE, record_run(Path(tmp) / RECORDING_FILE, run).read_bytes())
        rr.bindings.flush_and_cleanup_orphaned_recordings()     # else the recording's threads stay (see above)
    timing = {"wall_s": wall_s, "sdr_check_s": run.result.time_sdr_check_s,
              "per_iteration": hist[["iteration"] + time_columns].to_dict("records")}
    if resources is not None:
        timing.update(resources())
    atomic.write_json(out / TIMING_FILE, timing)
    atomic.write_json(out / METRICS_FILE, run.metrics())
    return out
