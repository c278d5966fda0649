"""Shared fixtures (the paper's and the smoke profile's systems, seeded generators) and the test order."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from irs_lib.config.loading import load_params
from irs_lib.config.resolve import resolve

ROOT = Path(__file__).resolve().parents[1]
PARAMS = ROOT / "params"
IRS_G = [201.0, 100.0, 5.0]
IRS_M = [251.0, 50.0, 5.0]


def system_for(profile: str = "paper.yaml", *overrides: str):
    params = load_params(PARAMS / profile, list(overrides))
    return params, resolve(params)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture
def paper():
    return system_for("paper.yaml")


@pytest.fixture
def smoke():
    return system_for("smoke.yaml")


def pytest_collection_modifyitems(items):
    """The pipeline tests first, then the other slow ones (a stable sort): the longest first. With pytest-xdist
    (``make test``: ``--dist loadscope --no-loadscope-reorder``, which hands out the modules in this order) a
    worker that starts the pipeline module first finishes with the other instead of after it, and the short
    modules fill both workers at the end."""
    items.sort(key=lambda item: (item.get_closest_marker("pipeline") is None, item.get_closest_marker("slow") is None))
