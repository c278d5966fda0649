"""A run directory: the solution files of :mod:`irs_lib.io.solution` plus the run's history, timings
and recording.

Files: ``solution.npz`` and ``config.json`` (the solution format), ``history.csv`` (one row per
Algorithm-2 iteration, no timings), ``timing.json`` (wall time, the SDR check's time and the
per-iteration times: these are not reproducible), ``run.rrd`` (optional rerun recording) and,
written last, ``metrics.json``. A directory without ``metrics.json`` is incomplete.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from irs_lib.design.schemes import SchemeRun
from irs_lib.io import atomic
from irs_lib.io.recording import record_run
from irs_lib.io.solution import METRICS_FILE, save_solution

HISTORY_FILE = "history.csv"
TIMING_FILE = "timing.json"
RECORDING_FILE = "run.rrd"


def write_run(out_dir: str | Path, run: SchemeRun, wall_s: float, rrd: bool = True) -> Path:
    """Write solution.npz, config.json, history.csv, timing.json, run.rrd (optional) and, last, metrics.json."""
    out = Path(out_dir)
    atomic.remove_stale_temporaries(out)
    (out / METRICS_FILE).unlink(missing_ok=True)        # the directory is complete only once metrics.json is back
    save_solution(out, run.result.solution, run.params, run.system)
    hist = pd.DataFrame(run.result.history)
    time_columns = [c for c in hist.columns if c.startswith("time_")]
    atomic.write_text(out / HISTORY_FILE, hist.drop(columns=time_columns).to_csv(index=False, float_format="%.12g"))
    timing = {"wall_s": wall_s, "sdr_check_s": run.result.time_sdr_check_s,
              "per_iteration": hist[["iteration"] + time_columns].to_dict("records")}
    atomic.write_json(out / TIMING_FILE, timing)
    if rrd:
        record_run(out / RECORDING_FILE, run)
    atomic.write_json(out / METRICS_FILE, run.metrics())
    return out
