"""What per-point reuse rests on, shared by the sweeps (:mod:`irs_lib.pipeline.sweeps`) and the
channel-model cache (:mod:`irs_lib.pipeline.channel_model_cache`): the fingerprint of the code that
computes designs and rates, the fingerprint of the environment, the name of a point's key file, and the
executor that runs the points (local spawned processes, or a Dask distributed cluster).
"""

from __future__ import annotations

import hashlib
import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor
from importlib import metadata
from pathlib import Path

SCHEDULER_ENV = "IRS_LIB_DASK_SCHEDULER"
KEY_FILE = "key.json"
LOCK_FILE = "environment.lock"
# Code that changes no number of a design run (orchestration, reading result files, analysis, figures,
# the command line), named by path relative to the package: a folder excludes everything under it.
# Every other module of the package, in any subpackage, is in the fingerprint, so a moved or new file
# can never be left out.
FINGERPRINT_EXCLUDED = ("pipeline/", "analysis/", "figures/", "io/recording.py", "io/results.py", "cli.py",
                        "__main__.py")
PACKAGE_DIR = Path(__file__).resolve().parents[1]


def fingerprinted_modules() -> list[Path]:
    """The package's source files that compute designs and rates (all but FINGERPRINT_EXCLUDED), sorted."""
    out = []
    for f in sorted(PACKAGE_DIR.rglob("*.py")):
        rel = f.relative_to(PACKAGE_DIR).as_posix()
        if not any(rel == ex or (ex.endswith("/") and rel.startswith(ex)) for ex in FINGERPRINT_EXCLUDED):
            out.append(f)
    return out


def code_fingerprint() -> str:
    """sha256 over the relative path and source of every fingerprinted module."""
    h = hashlib.sha256()
    for f in fingerprinted_modules():
        h.update(f.relative_to(PACKAGE_DIR).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def environment_fingerprint() -> str:
    """sha256 of the repository's ``environment.lock`` (the exact packages every number was computed
    with); where the package runs without the repository, of the installed distributions and versions."""
    lock = PACKAGE_DIR.parent / LOCK_FILE
    if lock.is_file():
        return hashlib.sha256(lock.read_bytes()).hexdigest()
    installed = sorted(f"{d.metadata['Name']}=={d.version}" for d in metadata.distributions())
    return hashlib.sha256("\n".join(installed).encode()).hexdigest()


def make_executor(workers: int | None, scheduler: str | None):
    """(executor, submit(fn, *args) -> future, result(future)): ``workers`` local spawned processes
    (default: all cores) or, with a Dask scheduler address (argument or IRS_LIB_DASK_SCHEDULER), that cluster."""
    scheduler = scheduler or os.environ.get(SCHEDULER_ENV)
    if scheduler:
        from distributed import Client  # optional: only with a Dask scheduler

        client = Client(scheduler)
        return client, lambda fn, *a: client.submit(fn, *a, pure=False), lambda fut: fut.result()

    n = workers or os.cpu_count() or 1
    pool = ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("spawn"))
    return pool, pool.submit, lambda fut: fut.result()


def close_executor(ex) -> None:
    """Close what :func:`make_executor` returned (a Dask client or a process pool)."""
    ex.close() if hasattr(ex, "scheduler_info") else ex.shutdown()
