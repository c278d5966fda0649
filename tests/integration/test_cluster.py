"""Sweeps on a Dask cluster run as users run it: ``dask scheduler`` and ``dask worker`` as separate
processes of this environment on 127.0.0.1, the sweep through ``python -m irs_lib sweep --scheduler``;
its point files are byte-identical to a local run's. Fault injection (a worker or the scheduler
killed) is in ``test_faults.py``."""

from __future__ import annotations

import subprocess

import pytest

from tests.helpers.cluster import (
    Cluster,
    assert_same_points,
    env,
    free_port,
    run_sweep_cli,
    summary_line,
    sweep_argv,
)

pytestmark = pytest.mark.slow
distributed = pytest.importorskip("distributed")


@pytest.mark.parametrize("workers", [
    pytest.param([["--no-nanny", "--nthreads", "1"], ["--no-nanny", "--nthreads", "1"]], id="two-worker-processes"),
    pytest.param([["--nworkers", "2", "--nthreads", "1"]], id="nworkers-2-nthreads-1"),
])
def test_a_sweep_on_a_real_cluster_gives_the_local_bytes(tmp_path, procs, reference, workers):
    """Workers started in a directory outside the repository (their working and local directory)."""
    (tmp_path / "cluster").mkdir()
    cluster = Cluster(procs, tmp_path / "cluster")
    for options in workers:
        cluster.add_workers(*options)
    cluster.wait_for_workers(2)
    r = run_sweep_cli(tmp_path / "run", "--scheduler", cluster.address)
    assert r.returncode == 0, r.stderr[-3000:]
    line = summary_line(r.stdout)
    assert "6 points (6 computed, 0 reused; 0 damaged; 0 failed; 0 retried)" in line, line
    assert_same_points(tmp_path / "run" / "pts", reference)
    assert (tmp_path / "run" / "summary.csv").read_bytes() == (reference.parent / "summary.csv").read_bytes()
    # the points' paths are absolute: nothing was written relative to the workers' own directories
    assert not list((tmp_path / "cluster").rglob("metrics.json"))
    assert not (tmp_path / "run" / "pts" / ".sweep.lock").exists()           # the sweep's lock is released


def test_an_absent_scheduler_is_one_line_naming_it(tmp_path):
    address = f"tcp://127.0.0.1:{free_port()}"            # nothing listens there
    # the connection is refused at once; Dask retries it until its connect timeout, here 1 s
    r = subprocess.run(sweep_argv(tmp_path, "--scheduler", address), capture_output=True, text=True, timeout=120,
                       env={**env(), "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "1s"})
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and address in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert not list((tmp_path / "pts").glob("*/key.json"))
