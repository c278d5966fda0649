"""The solution format that every part writes and reads.

A solution directory holds
- ``solution.npz``: ``q`` float64 (N+1, 3) metres (q[0] the start, q[N] the end), ``p`` float64 (N,)
  watts (p[n-1] is used at q[n]), ``theta`` float64 (N, L) radians ((N, 0) without an IRS);
- ``config.json``: ``params`` (the validated parameter file, fully merged) and ``resolved`` (the
  :class:`~irs_lib.model.system.System` in SI units, one key per field, :meth:`System.resolved_dict`);
- ``metrics.json``: the evaluator's rates (bit/s/Hz) under stable names, written last.
Every file is written atomically (:mod:`irs_lib.io.atomic`). The variables themselves are
:class:`irs_lib.model.solution.Solution`.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from irs_lib.config.loading import params_from_dict
from irs_lib.config.schema import Params
from irs_lib.core.errors import SolutionError
from irs_lib.io import atomic
from irs_lib.model.solution import Solution
from irs_lib.model.system import System

SOLUTION_FILE = "solution.npz"
CONFIG_FILE = "config.json"
METRICS_FILE = "metrics.json"


def config_dict(params: Params, system: System) -> dict:
    """The content of config.json."""
    return {"params": params.model_dump(mode="json"), "resolved": system.resolved_dict()}


def save_config(out_dir: str | Path, params: Params, system: System) -> Path:
    """Write config.json (:func:`config_dict`) into out_dir."""
    return atomic.write_json(Path(out_dir) / CONFIG_FILE, config_dict(params, system))


def save_solution(out_dir: str | Path, solution: Solution, params: Params, system: System,
                  metrics: dict | None = None) -> Path:
    """Write solution.npz and config.json (and metrics.json, last, when given) into out_dir."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    solution.validate(system)
    atomic.write_npz(out / SOLUTION_FILE, {k: np.asarray(v, dtype=np.float64) for k, v in solution.arrays().items()})
    save_config(out, params, system)
    if metrics is not None:
        atomic.write_json(out / METRICS_FILE, metrics)
    return out


def load_solution(sol_dir: str | Path) -> tuple[Solution, Params, System]:
    """Read a solution directory; validates shapes against its own config."""
    d = Path(sol_dir)
    for name in (SOLUTION_FILE, CONFIG_FILE):
        if not (d / name).is_file():
            raise SolutionError(f"{d}: missing {name}")
    try:
        cfg = json.loads((d / CONFIG_FILE).read_text())
        params = params_from_dict(cfg["params"])
        system = System.from_resolved_dict(cfg["resolved"])
    except (KeyError, json.JSONDecodeError) as exc:
        raise SolutionError(f"{d / CONFIG_FILE}: unreadable ({exc})") from None
    try:
        with np.load(d / SOLUTION_FILE, allow_pickle=False) as z:
            missing = {"q", "p", "theta"} - set(z.files)
            if missing:
                raise SolutionError(f"{d / SOLUTION_FILE}: missing arrays {sorted(missing)}")
            sol = Solution(q_m=z["q"], p_w=z["p"], theta=z["theta"])
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:     # truncated or not an npz file
        raise SolutionError(f"{d / SOLUTION_FILE}: unreadable ({type(exc).__name__}: {exc})") from None
    return sol.validate(system), params, system
