"""Reading the pipeline's result files, with a clear error when one is damaged.

Every reader of ``results/`` (the figures of :mod:`irs_lib.figures`, the analysis of
:mod:`irs_lib.analysis`, the notebooks, the report) goes through these functions, so a missing,
truncated or edited file is reported as a :class:`~irs_lib.core.errors.ResultFileError` that names
the file and the command that rebuilds it, never as a traceback from deep inside numpy or pandas.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from irs_lib.core.errors import IrsLibError, ResultFileError
from irs_lib.io.solution import load_solution

# the columns every sweep summary starts with (irs_lib.pipeline.sweeps.write_summary writes them first)
SUMMARY_COLUMNS_FIRST = ["point", "label", "scheme", "deployment", "jammer_radius_m", "jammer_power_dbm", "irs_lx",
                         "irs_lz", "n_elements", "status"]


def lower_bound_column(metric: str) -> str:
    """The summary column of a rate's certified lower bound: rate_X_bps_hz -> rate_X_lower_bound_bps_hz."""
    return metric.replace("_bps_hz", "_lower_bound_bps_hz")


def rebuild_command(path: str | Path) -> str:
    """The command that rebuilds a result file: the DVC stage of the sweep it belongs to."""
    parts = Path(path).parts
    if "results" in parts and parts.index("results") + 1 < len(parts):
        sweep = Path(parts[parts.index("results") + 1]).stem
        return f"dvc repro sweep@{sweep} (or make reproduce)"
    return "make reproduce"


def _damaged(path: Path, exc: Exception) -> ResultFileError:
    return ResultFileError(f"{path} is missing or damaged ({type(exc).__name__}: {exc}); rebuild it with: "
                           f"{rebuild_command(path)}")


def read_csv(path: str | Path, required_columns=()) -> pd.DataFrame:
    """A result CSV that must hold at least ``required_columns``."""
    path = Path(path)
    try:
        df = pd.read_csv(path)
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise _damaged(path, exc) from None
    missing = [c for c in required_columns if c not in df.columns]
    if missing:
        raise _damaged(path, ValueError(f"columns {missing} are missing"))
    return df


def read_summary(path: str | Path) -> pd.DataFrame:
    """A sweep's summary CSV (one row per point, starting with the columns :data:`SUMMARY_COLUMNS_FIRST`)."""
    return read_csv(path, SUMMARY_COLUMNS_FIRST)


def read_json(path: str | Path) -> dict:
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise _damaged(path, exc) from None


def read_point(folder: str | Path):
    """(Solution, Params, System) of one point directory."""
    folder = Path(folder)
    try:
        return load_solution(folder)
    except (IrsLibError, OSError, ValueError) as exc:
        raise _damaged(folder, exc) from None
