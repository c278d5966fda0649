"""Fixtures of the cluster and fault tests (test_cluster.py, test_faults.py)."""

from __future__ import annotations

import pytest

from tests.helpers.cluster import Processes, reference_sweep


@pytest.fixture
def procs(tmp_path):
    """The processes a test starts (Dask scheduler and workers, sweeps), their logs in tmp_path/logs; killed
    at the end of the test, whatever happened."""
    (tmp_path / "logs").mkdir()
    p = Processes(tmp_path / "logs")
    yield p
    p.kill_all()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The undisturbed local smoke Fig. 2 sweep the cluster and fault runs are compared with, once a module."""
    return reference_sweep(tmp_path_factory)
