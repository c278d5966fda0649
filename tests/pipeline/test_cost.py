"""The expected cost of a point (irs_lib.pipeline.cost): it ranks the points that a paper run measured longest
first, so the pools start them first."""

from __future__ import annotations

import pytest

from irs_lib.config.loading import load_params
from irs_lib.pipeline.cost import expected_cost
from irs_lib.pipeline.sweeps import sweep_points
from tests.conftest import PARAMS


@pytest.mark.parametrize("sweep, longest", [
    ("robustness", "random_phases-irs_g_D20_pm30_L10x10"),     # its static search runs to its box budget
    ("exact_fig2", "proposed-irs_m_D20_pm30_L10x10"),          # exact channel, IRS inside the jammer's reach
    ("ablation_maxmin_L", "proposed-irs_m_D20_pm15_L10x10"),
])
def test_the_measured_longest_point_is_expected_longest(sweep, longest):
    """The point that took longest in a paper run of the sweep has the largest expected_cost, so it starts
    first (a pool that starts it last ends with one worker on it while the other idles)."""
    points = sweep_points(load_params(PARAMS / f"{sweep}.yaml"))
    assert max(points, key=lambda p: expected_cost(p.params)).point_id == longest
