"""Real processes for the cluster and fault tests: a Dask scheduler and workers started with this
environment's ``dask`` command on 127.0.0.1, sweeps run as users run them (``python -m irs_lib sweep``),
each in its own process group so that a finalizer can always kill it and everything it started.

Every wait is bounded. A sweep's deterministic files (everything but timings and key.json, whose hashes
include timing.json) are compared byte for byte with a reference sweep computed once per session.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from tests.conftest import PARAMS

BIN = Path(sys.executable).parent
# the files of a point that the same parameters always write with the same bytes (run.rrd is left out:
# two solves of the same parameters wrote recordings that differ from byte 32 on)
DETERMINISTIC = ("solution.npz", "config.json", "metrics.json", "history.csv")
SMOKE_FIG2 = [str(PARAMS / "fig2.yaml"), "--base", str(PARAMS / "smoke.yaml")]


def env() -> dict:
    """One BLAS thread, no analytics, a short Dask connect timeout (an absent scheduler fails in seconds)."""
    return {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
            "MPLBACKEND": "Agg", "RERUN_ANALYTICS": "0", "DVC_NO_ANALYTICS": "1",
            "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "5s"}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(condition, timeout: float, what: str, every: float = 0.02):
    """Poll ``condition()`` until it is truthy (returns it) or ``timeout`` seconds pass (AssertionError)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(every)
    raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")


class Processes:
    """Processes started in their own process group; :meth:`kill_all` (a fixture's finalizer) SIGKILLs
    every group still alive and reaps it."""

    def __init__(self, logs: Path):
        self.logs = logs
        self.started: list[subprocess.Popen] = []

    def start(self, name: str, argv: list[str], cwd: Path | None = None) -> subprocess.Popen:
        """Start ``argv``; its stdout goes to ``proc.log`` (LOGS/NAME.log), its stderr to ``proc.err``."""
        with open(self.logs / f"{name}.log", "w") as out, open(self.logs / f"{name}.err", "w") as err:
            proc = subprocess.Popen(argv, cwd=cwd, env=env(), stdout=out, stderr=err, start_new_session=True)
        proc.log, proc.err = self.logs / f"{name}.log", self.logs / f"{name}.err"
        self.started.append(proc)
        return proc

    @staticmethod
    def kill(proc: subprocess.Popen, timeout: float = 30) -> None:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait(timeout=timeout)

    def kill_all(self) -> None:
        for proc in reversed(self.started):
            self.kill(proc)


class Cluster:
    """A ``dask scheduler`` on 127.0.0.1:PORT (no dashboard) and its workers, real processes."""

    def __init__(self, procs: Processes, workdir: Path):
        self.procs, self.workdir = procs, workdir
        self.port = free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.scheduler = procs.start("scheduler", [str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port",
                                                   str(self.port), "--no-dashboard"], cwd=workdir)
        self.workers: list[subprocess.Popen] = []
        wait_for(self._listening, 60, f"the scheduler on {self.address}", every=0.2)

    def _listening(self) -> bool:
        if self.scheduler.poll() is not None:
            raise AssertionError(f"the scheduler exited:\n{self.scheduler.err.read_text()[-3000:]}")
        with socket.socket() as s:
            return s.connect_ex(("127.0.0.1", self.port)) == 0

    def add_workers(self, *options: str) -> subprocess.Popen:
        """``dask worker ADDRESS --host 127.0.0.1 --no-dashboard OPTIONS`` with its working and local
        directories in ``workdir`` (not the repository)."""
        name = f"worker{len(self.workers)}"
        (self.workdir / name).mkdir()
        proc = self.procs.start(name, [str(BIN / "dask"), "worker", self.address, "--host", "127.0.0.1",
                                       "--no-dashboard", "--local-directory", str(self.workdir / name), *options],
                                cwd=self.workdir / name)
        self.workers.append(proc)
        return proc

    def wait_for_workers(self, n: int, timeout: float = 120) -> None:
        from distributed import Client

        with Client(self.address, timeout=30) as client:
            client.wait_for_workers(n, timeout=timeout)


def sweep_argv(out: Path, *extra: str, params=SMOKE_FIG2) -> list[str]:
    """``python -m irs_lib sweep`` of the smoke Fig. 2 points into ``out/pts`` (summary ``out/summary.csv``)."""
    return [sys.executable, "-m", "irs_lib", "sweep", *params, "--out", str(out / "pts"), "--summary",
            str(out / "summary.csv"), *extra]


def run_sweep_cli(out: Path, *extra: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run(sweep_argv(out, *extra), env=env(), capture_output=True, text=True, timeout=timeout)


_REFERENCE: dict[str, Path] = {}


def reference_sweep(tmp_path_factory) -> Path:
    """The points directory of an undisturbed local run of the smoke Fig. 2 sweep (computed once a session)."""
    if "fig2" not in _REFERENCE:
        out = tmp_path_factory.mktemp("reference")
        r = run_sweep_cli(out, "--workers", "2")
        assert r.returncode == 0, r.stderr[-3000:]
        _REFERENCE["fig2"] = out / "pts"
    return _REFERENCE["fig2"]


def assert_same_points(got: Path, reference: Path, names: list[str] | None = None) -> None:
    """``got`` holds exactly the points of ``reference`` (or ``names``), with byte-identical deterministic files."""
    names = sorted(names or (d.name for d in reference.iterdir() if d.is_dir()))
    assert sorted(d.name for d in got.iterdir() if d.is_dir()) == names
    for name in names:
        for f in DETERMINISTIC:
            assert (got / name / f).read_bytes() == (reference / name / f).read_bytes(), f"{name}/{f}"


def summary_line(stdout: str) -> str:
    """The line ``python -m irs_lib sweep`` prints at the end."""
    return stdout.strip().splitlines()[-1]
