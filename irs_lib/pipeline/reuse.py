"""What per-point reuse rests on, shared by the sweeps (:mod:`irs_lib.pipeline.sweeps`) and the
channel-model cache (:mod:`irs_lib.pipeline.channel_model_cache`): the fingerprint of the code that
computes designs and rates, the fingerprint of the environment, the name of a point's key file, and the
executor that runs the points (local worker processes, or a Dask distributed cluster).
"""

from __future__ import annotations

import hashlib
import logging
import multiprocessing as mp
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from importlib import metadata
from pathlib import Path

from irs_lib.core.errors import ClusterError, IrsLibError

SCHEDULER_ENV = "IRS_LIB_DASK_SCHEDULER"
# the number of local worker processes when a command does not give --workers (default: every core), e.g. to
# leave cores to other work on a shared machine
WORKERS_ENV = "IRS_LIB_WORKERS"
KEY_FILE = "key.json"
LOCK_FILE = "environment.lock"
# Code that changes no number of a design run (orchestration, reading result files, analysis, figures,
# the command line), named by path relative to the package: a folder excludes everything under it.
# Every other module of the package, in any subpackage, is in the fingerprint, so a moved or new file
# can never be left out.
FINGERPRINT_EXCLUDED = ("pipeline/", "analysis/", "figures/", "io/recording.py", "io/results.py",
                        "io/viewer_address.py", "cli/", "__main__.py")
PACKAGE_DIR = Path(__file__).resolve().parents[1]
# How local worker processes start. Forked on Linux: a worker inherits the code its parent imported (a
# spawned one imports numpy, cvxpy, rerun, pandas and the package again, about 2.5 s of CPU per worker per
# sweep, measured) and nothing a point reads: each point takes its parameters, seeds and output folder as
# arguments, and the sweep lock's descriptor is closed in the child (irs_lib.pipeline.locks). Spawned
# elsewhere (macOS's system libraries are not safe to use after a fork), and under a memory cap: a forked
# worker shares its parent's heap, where a point's allocations can land without growing the address space
# that the cap counts (measured: the smoke IRS-G point at D_m = 20 m met a 1 MB cap in a forked worker; it
# needs 30-50 MB more than a fresh worker holds), so a capped point runs in a fresh, spawned worker.
LOCAL_START_METHOD = "fork" if sys.platform.startswith("linux") else "spawn"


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


class PointLost(RuntimeError):
    """A point whose Dask workers died while computing it more often than the scheduler allows
    (distributed's KilledWorker); the sweep records it as failed and goes on."""


class _DaskExecutor:
    """A Dask client whose lost scheduler is one :class:`~irs_lib.core.errors.ClusterError`, not a traceback.

    While it is open, the library's own loggers (``distributed.*``) are quiet below CRITICAL in this
    process: a lost scheduler is reported once, by the error, instead of by pages of reconnection tracebacks."""

    def __init__(self, address: str):
        from distributed import Client  # optional: only with a Dask scheduler

        self.address = address
        # distributed configures some of its loggers (distributed.client, ...) with levels of their own
        names = ["distributed", *(n for n in logging.root.manager.loggerDict if n.startswith("distributed."))]
        self._levels = {name: logging.getLogger(name).level for name in names}
        for name in self._levels:
            logging.getLogger(name).setLevel(logging.CRITICAL)
        try:
            self.client = Client(address)
        except (OSError, TimeoutError, ValueError) as exc:
            self._restore_logging()
            raise ClusterError(f"cannot reach the Dask scheduler at {address} ({type(exc).__name__}: {exc})") from None

    def _restore_logging(self) -> None:
        for name, level in self._levels.items():
            logging.getLogger(name).setLevel(level)

    def submit(self, fn, *args):
        return self.client.submit(fn, *args, pure=False)

    def result(self, fut):
        from distributed import KilledWorker
        from distributed.client import FutureCancelledError
        from distributed.comm.core import CommClosedError

        try:
            return fut.result()
        except FutureCancelledError as exc:
            if getattr(exc, "reason", None) == "scheduler-connection-lost" or self.client.status != "running":
                raise ClusterError(f"lost the Dask scheduler at {self.address} "
                                   f"({getattr(exc, 'reason', None) or 'the client was closed'})") from None
            raise
        except IrsLibError:                 # the point's own error (a full disk), raised again on this side
            raise
        except (CommClosedError, OSError) as exc:   # lost while fetching a finished point's row, or reconnecting
            raise ClusterError(f"lost the Dask scheduler at {self.address} ({type(exc).__name__})") from None
        except KilledWorker as exc:
            raise PointLost(f"KilledWorker: the workers computing it died ({exc})") from None

    def close(self, cancel: bool = False) -> None:
        try:
            self.client.close()
        finally:
            self._restore_logging()


def make_executor(workers: int | None, scheduler: str | None, fresh: bool = False):
    """(executor, submit(fn, *args) -> future, result(future)): ``workers`` local processes
    (default: :func:`default_workers`; started by :data:`LOCAL_START_METHOD`, spawned with ``fresh``: each
    worker begins with nothing of its parent's, as a memory cap needs) or, with a Dask scheduler address
    (argument or IRS_LIB_DASK_SCHEDULER), that cluster.

    With Dask, ``result`` raises ClusterError naming the scheduler when the scheduler is lost (and
    ``make_executor`` when it cannot be reached), and PointLost for a point whose workers kept dying."""
    scheduler = scheduler or os.environ.get(SCHEDULER_ENV)
    if scheduler:
        ex = _DaskExecutor(scheduler)
        return ex, ex.submit, ex.result

    n = workers or default_workers()
    pool = ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("spawn" if fresh else LOCAL_START_METHOD))
    return pool, pool.submit, lambda fut: fut.result()


def default_workers() -> int:
    """Local worker processes without ``--workers``: IRS_LIB_WORKERS (a whole number >= 1) or every core."""
    value = os.environ.get(WORKERS_ENV, "").strip()
    if not value:
        return os.cpu_count() or 1
    if not value.isdigit() or int(value) < 1:
        raise IrsLibError(f"{WORKERS_ENV}={value!r}: the number of local worker processes must be a whole number "
                          ">= 1 (or unset for every core)")
    return int(value)


def close_executor(ex, cancel: bool = False) -> None:
    """Close what :func:`make_executor` returned (a Dask client or a process pool); ``cancel``: drop the
    points not started yet instead of waiting for them (a local pool)."""
    if isinstance(ex, ProcessPoolExecutor):
        ex.shutdown(wait=True, cancel_futures=cancel)
    else:
        ex.close(cancel)
