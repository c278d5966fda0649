"""P3 with two jammers: the frozen model bounds every sampled interference, the surrogate (one S-procedure block per
jammer) is tight at the expansion point and a lower bound of the frozen rate elsewhere, and the SCA chain is
monotone."""

from __future__ import annotations

import numpy as np
import pytest

from irs_lib.config.loading import load_params
from irs_lib.config.resolve import resolve
from irs_lib.design.initial_trajectory import initial_trajectory
from irs_lib.model.gains import channel_gain
from irs_lib.model.jammer import design_sample_groups
from irs_lib.solvers.trajectory.bounds import expand, surrogate_bps_hz
from irs_lib.solvers.trajectory.frozen import frozen_coefficients, frozen_gains, frozen_rate_bps_hz
from irs_lib.solvers.trajectory.sca import solve_p3
from tests.solvers.trajectory.test_p3 import (
    assert_feasible,
    assert_sca_chain,
    assert_surrogate_tight_and_below,
    gn_phases,
    powers,
    random_trajectories,
)

SECOND = {"robust": "{center_m: [120.0, 160.0, 0.0], radius_m: 15.0, power_dbm: 27.0}",
          "known": "{center_m: [120.0, 160.0, 0.0], radius_m: 0.0, power_dbm: 27.0}"}


def two_jammer_system(case):
    first = "{center_m: [250.0, 50.0, 0.0], radius_m: 20.0, power_dbm: 30.0}"
    return resolve(load_params("params/smoke.yaml", [f"scenario.jammers=[{first}, {SECOND[case]}]"]))


@pytest.fixture(scope="module", params=["robust", "known"])
def case(request):
    system = two_jammer_system(request.param)
    q0 = initial_trajectory(system, "via_gn")
    groups = design_sample_groups(system, 40, 5)
    model = frozen_coefficients(system, q0, gn_phases(system, q0), groups)
    return system, q0, groups, model


def test_frozen_interference_bounds_every_sample_pair(case):
    system, q0, groups, model = case
    assert model.n_jammers == 2 and model.b4.shape == (2, system.n_slots)
    theta = gn_phases(system, q0)
    _, gm = frozen_gains(system, model, q0)
    interference = system.jammer_power_w * gm
    worst = sum(p_k * channel_gain(system, q0[1:], theta, g).max(axis=1)
                for p_k, g in zip(system.jammer_powers_w, groups))
    assert np.all(interference >= worst * (1 - 1e-12))


def test_surrogate_is_tight_at_q0_and_a_lower_bound_elsewhere(case):
    system, q0, _, model = case
    rng = np.random.default_rng(12)
    p = powers(system, rng, n_silent=2)
    exp = expand(system, model, q0, p)
    assert len(exp.jammers) == 2
    assert_surrogate_tight_and_below(system, model, exp, q0, p, rng)


def test_sum_of_blocks_is_below_each_single_jammer_surrogate(case):
    """Adding the second jammer's block can only lower the surrogate (more interference)."""
    system, q0, groups, model = case
    rng = np.random.default_rng(13)
    p = powers(system, rng)
    one = system.jammer_views()[0]
    model_one = frozen_coefficients(one, q0, gn_phases(system, q0), groups[0])
    exp, exp_one = expand(system, model, q0, p), expand(one, model_one, q0, p)
    for q in random_trajectories(system, q0, rng, 20, 5.0):
        assert surrogate_bps_hz(exp, q) <= surrogate_bps_hz(exp_one, q) + 1e-12


def test_p3_two_jammers_is_feasible_and_monotone(case):
    system, q0, _, model = case
    rng = np.random.default_rng(14)
    p = powers(system, rng, n_silent=2)
    result = solve_p3(system, q0, p, model, max_sca_iterations=2, trust_region_m=20.0)
    assert result.status == "optimal"
    assert_feasible(system, result.q)
    assert_sca_chain(result)
    assert result.frozen_rate_bps_hz >= frozen_rate_bps_hz(system, model, q0, p) - 1e-7
