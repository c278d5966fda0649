"""Tests of (P1): capped water-filling against cvxpy, KKT conditions and feasibility."""

import numpy as np
import pytest

from irs_lib.core.errors import ConfigError
from irs_lib.solvers.power import (
    kkt_residuals,
    p1_objective_bps_hz,
    power_cvxpy,
    water_filling,
)

P_AVG_W = 1.0
P_MAX_W = 1.5


def _gains(rng, n_slots, scale_per_w=1.0 / P_AVG_W, n_zero=0):
    """Log-uniform SINR-per-watt over four decades around scale_per_w (1/W), n_zero slots at 0."""
    gain = scale_per_w * 10.0 ** rng.uniform(-2.0, 2.0, n_slots)
    gain[rng.choice(n_slots, n_zero, replace=False)] = 0.0
    return gain


def _assert_feasible(p, p_avg, p_max):
    assert np.all(p >= 0)
    assert np.all(p <= p_max * (1 + 1e-9))
    assert p.mean() <= p_avg * (1 + 1e-9)


@pytest.mark.parametrize("seed", range(8))
def test_water_filling_matches_cvxpy(seed):
    rng = np.random.default_rng(seed)
    n_slots = int(rng.integers(5, 60))
    if seed % 2 == 0:
        # low SNR at average power (1e-3 .. 10) and a tight peak: caps bind and slots go dark
        gain = 10.0 ** rng.uniform(-3.0, 1.0, n_slots) / P_AVG_W
        p_max = P_AVG_W * rng.uniform(1.05, 2.0)
    else:
        # SNR scales from 0.1 to 1e10 (raw gains of the paper's link budget)
        gain = _gains(rng, n_slots, scale_per_w=10.0 ** rng.uniform(-1, 10) / P_AVG_W)
        p_max = P_AVG_W * rng.uniform(1.05, 4.0)
    gain[rng.choice(n_slots, 2, replace=False)] = 0.0
    p_wf = water_filling(gain, P_AVG_W, p_max)
    p_cv = power_cvxpy(gain, P_AVG_W, p_max)
    _assert_feasible(p_wf, P_AVG_W, p_max)
    if seed % 2 == 0:
        useful = gain > 0
        assert np.any(p_wf == p_max) and np.any(p_wf[useful] == 0)
    r_wf = p1_objective_bps_hz(p_wf, gain)
    r_cv = p1_objective_bps_hz(p_cv, gain)
    assert r_wf >= r_cv - 1e-6 * max(1.0, r_cv)
    assert abs(r_wf - r_cv) <= 1e-6 * max(1.0, r_cv)
    # the optimum is unique on slots with positive gain (strictly concave there); the conic
    # solver's 1e-8 gap leaves ~sqrt(1e-8) in p where the rate is flat (high SNR)
    useful = gain > 0
    assert np.allclose(p_wf[useful], p_cv[useful], atol=2e-3 * P_AVG_W)
    assert np.all(p_wf[~useful] == 0)
    assert kkt_residuals(p_wf, gain, P_AVG_W, p_max).max() < 1e-9


def test_caps_bind_and_zero_power_slots_occur():
    rng = np.random.default_rng(11)
    gain = _gains(rng, 40, n_zero=3)
    gain[:5] *= 1e3   # very good slots hit the peak cap
    gain[5:10] *= 1e-6   # very bad slots get no power
    p = water_filling(gain, P_AVG_W, P_MAX_W)
    assert np.count_nonzero(p == P_MAX_W) >= 5
    assert np.count_nonzero(p[gain > 0] == 0) >= 5
    assert p.mean() == pytest.approx(P_AVG_W, rel=1e-12)
    r_cv = p1_objective_bps_hz(power_cvxpy(gain, P_AVG_W, P_MAX_W), gain)
    assert p1_objective_bps_hz(p, gain) == pytest.approx(r_cv, abs=1e-6)
    assert kkt_residuals(p, gain, P_AVG_W, P_MAX_W).max() < 1e-9


@pytest.mark.parametrize("seed", range(5))
def test_kkt_holds(seed):
    rng = np.random.default_rng(100 + seed)
    gain = _gains(rng, 200, n_zero=10)
    p = water_filling(gain, P_AVG_W, P_MAX_W)
    res = kkt_residuals(p, gain, P_AVG_W, P_MAX_W)
    assert res.multiplier_per_w > 0
    assert res.max() < 1e-9
    _assert_feasible(p, P_AVG_W, P_MAX_W)


def test_kkt_detects_a_suboptimal_allocation():
    rng = np.random.default_rng(3)
    gain = _gains(rng, 30)
    p = water_filling(gain, P_AVG_W, P_MAX_W)
    uniform = np.full_like(p, P_AVG_W)
    assert kkt_residuals(uniform, gain, P_AVG_W, P_MAX_W).max() > 1e-3
    moved = p.copy()
    i, j = np.argmax(gain), np.argmin(gain)
    moved[i], moved[j] = moved[i] - 0.1 * moved[i], moved[j] + 0.1 * moved[i]
    assert kkt_residuals(moved, gain, P_AVG_W, P_MAX_W).max() > 1e-3
    assert p1_objective_bps_hz(moved, gain) < p1_objective_bps_hz(p, gain)


def test_water_filling_beats_random_feasible_allocations():
    rng = np.random.default_rng(5)
    gain = _gains(rng, 25, n_zero=2)
    best = p1_objective_bps_hz(water_filling(gain, P_AVG_W, P_MAX_W), gain)
    for _ in range(200):
        q = rng.dirichlet(np.ones(gain.size)) * gain.size * P_AVG_W
        q = np.minimum(q, P_MAX_W)
        assert p1_objective_bps_hz(q, gain) <= best + 1e-12


def test_edge_cases():
    # zero gain everywhere: nothing to transmit
    assert np.all(water_filling(np.zeros(4), P_AVG_W, P_MAX_W) == 0)
    # all gains equal: uniform power at the budget
    p = water_filling(np.full(7, 3e9), P_AVG_W, P_MAX_W)
    assert np.allclose(p, P_AVG_W, rtol=1e-12)
    # one slot: the whole budget
    assert water_filling(np.array([2e10]), P_AVG_W, P_MAX_W) == pytest.approx([P_AVG_W], rel=1e-12)
    # p_max == p_avg: everything at the cap (the average constraint is then slack or tight)
    gain = _gains(np.random.default_rng(0), 9)
    assert np.all(water_filling(gain, P_AVG_W, P_AVG_W) == P_AVG_W)
    # peak cap below the average budget: every useful slot at the cap
    gain[0] = 0.0
    p = water_filling(gain, P_AVG_W, 0.5 * P_AVG_W)
    assert p[0] == 0 and np.all(p[1:] == 0.5 * P_AVG_W)
    # enough zero-gain slots that the useful ones all hit the cap
    gain = np.array([0.0, 0.0, 1e10, 2e10])
    assert np.array_equal(water_filling(gain, P_AVG_W, P_MAX_W), [0, 0, P_MAX_W, P_MAX_W])


def test_exact_for_large_raw_gains():
    # gains ~1e12 /W make 1/gain ~1e-12: the level must still meet the budget to rounding
    rng = np.random.default_rng(8)
    gain = _gains(rng, 50, scale_per_w=1e12)
    for p_avg in (1e-3, 1.0, 20.0):
        p = water_filling(gain, p_avg, 1.5 * p_avg)
        assert p.mean() == pytest.approx(p_avg, rel=1e-12)
        assert kkt_residuals(p, gain, p_avg, 1.5 * p_avg).max() < 1e-9


def test_hopeless_slots_do_not_spoil_the_level():
    # a few slots with SNR 1e-30 (floors 1e30) next to ordinary ones
    rng = np.random.default_rng(9)
    gain = _gains(rng, 30)
    gain[:3] = 1e-30
    p = water_filling(gain, P_AVG_W, P_MAX_W)
    assert np.all(p[:3] == 0)
    assert p.mean() == pytest.approx(P_AVG_W, rel=1e-12)
    assert kkt_residuals(p, gain, P_AVG_W, P_MAX_W).max() < 1e-9


def test_bad_inputs_raise():
    with pytest.raises(ConfigError):
        water_filling(np.array([1.0, -1.0]), P_AVG_W, P_MAX_W)
    with pytest.raises(ConfigError):
        water_filling(np.array([1.0, np.nan]), P_AVG_W, P_MAX_W)
    with pytest.raises(ConfigError):
        water_filling(np.array([1.0]), 0.0, P_MAX_W)
    with pytest.raises(ConfigError):
        water_filling(np.zeros((2, 2)), P_AVG_W, P_MAX_W)


def test_solver_failure_raises_solver_error():
    from irs_lib.core.errors import SolverError
    with pytest.raises(SolverError) as info:
        power_cvxpy(np.array([1.0, 2.0]), P_AVG_W, P_MAX_W, solver="OSQP")   # no exponential cone
    assert info.value.subproblem == "P1"
