"""Tests of the phase design entry point (P2, Algorithm 1) on synthetic line-of-sight and i.i.d. data.

Tolerances: tests/solvers/phases/tolerances.py.
"""

import numpy as np
import pytest

import irs_lib.solvers.phases.algorithm1 as phases
from irs_lib.core.errors import ConfigError
from irs_lib.model.gains import unit_modulus_vector
from irs_lib.solvers.phases.algorithm1 import (
    design_phases,
    jamming_weights,
    sample_powers,
    weighted_jamming_matrix,
    worst_sample_rate_bps_hz,
)
from irs_lib.solvers.phases.bcd import solve_p23_bcd
from irs_lib.solvers.phases.sdr import recover_unit_modulus, solve_p25_cvxpy
from irs_lib.solvers.phases.settings import P2Settings
from irs_lib.solvers.phases.unit_modulus import ratio, signal_matrix
from tests.helpers.instances import (
    IRS_G_M,
    IRS_M_M,
    UAV_XY_M,
    jammer_ball_samples,
    los_p2_instance,
    paper_system,
    rayleigh_p2_instance,
)
from tests.solvers.phases.tolerances import CLARABEL_REL, IPM_REL, ROUNDING_BPS_HZ, sinr


def los_instance(rng, lx=4, lz=4, n_samples=20, irs=IRS_G_M, p_w=1.0, p_jam_w=1.0):
    """Paper geometry: UPA lx x lz IRS, GN, UAV at 100 m over the UAV_XY_M points, jammer samples
    uniform in the ball of radius 20 m around the nominal centre. Returns a, b, noise_w."""
    system = paper_system(lx, lz, irs)
    uav = np.column_stack([UAV_XY_M, np.full(len(UAV_XY_M), 100.0)])
    jammers = jammer_ball_samples(system, (len(uav), n_samples), rng)
    return los_p2_instance(system, uav, jammers, p_w, p_jam_w)


def rayleigh_instance(rng, n_slots, n_elements, n_samples, jam_scale=1.0):
    return rayleigh_p2_instance(rng, n_slots, n_elements, n_samples, amplitude=np.sqrt(2) * 1e-6, jam_scale=jam_scale,
                                noise_w=1e-12)


def _brute_force_max(a, B, points_per_phase):
    grid = np.linspace(0.0, 2 * np.pi, points_per_phase, endpoint=False)
    n_elements = a.size - 1
    theta = np.stack(np.meshgrid(*([grid] * n_elements), indexing="ij"), -1).reshape(-1, n_elements)
    return ratio(unit_modulus_vector(theta), signal_matrix(a), B, 1.0).max()


@pytest.mark.parametrize("irs", [IRS_G_M, IRS_M_M], ids=["IRS-G", "IRS-M"])
def test_bcd_reaches_the_sdr_bound_on_line_of_sight(irs):
    a, b, noise = los_instance(np.random.default_rng(0), irs=irs)
    design = design_phases(a, b, noise, P2Settings(method="bcd", sdr_slots=range(len(a))))
    achieved = sinr(design.objective_bps_hz)
    bound = sinr(design.sdr_bound_bps_hz)                 # P2.5 by Clarabel (bound_method "sdr")
    assert np.all(achieved <= bound * (1 + CLARABEL_REL))
    assert np.all(10 * np.log10(bound / achieved) <= 0.01)


@pytest.mark.parametrize("shape", [(1, 2), (1, 3)])
def test_bcd_and_sdr_match_brute_force_on_tiny_line_of_sight(shape):
    a, b, noise = los_instance(np.random.default_rng(1), *shape, n_samples=6, irs=IRS_M_M)
    a_n, b_n = a / np.sqrt(noise)[:, None], b / np.sqrt(noise)[:, None, None]
    s0 = unit_modulus_vector(np.zeros((len(a), a.shape[1] - 1)))
    B = weighted_jamming_matrix(b_n, jamming_weights(b_n, s0))
    bcd = solve_p23_bcd(a_n, B, 1.0)
    rng = np.random.default_rng(2)
    for n in range(len(a)):
        grid_best = _brute_force_max(a_n[n], B[n], 128 if shape[1] == 2 else 96)
        sdr = solve_p25_cvxpy(signal_matrix(a_n[n]), B[n], 1.0)
        s = recover_unit_modulus(sdr.V, signal_matrix(a_n[n]), B[n], 1.0, 20, rng)
        recovered = ratio(s, signal_matrix(a_n[n]), B[n], 1.0)
        assert sdr.value >= grid_best * (1 - CLARABEL_REL)         # a bound, to Clarabel's accuracy
        assert bcd.value[n] >= grid_best * (1 - 1e-9)               # no grid point is better (its tol)
        assert recovered >= grid_best * (1 - 1e-9)
        assert bcd.value[n] == pytest.approx(sdr.value, rel=1e-5)   # tight here


def test_algorithm1_terminates_weights_sum_to_one_and_is_deterministic():
    a, b, noise = los_instance(np.random.default_rng(3), irs=IRS_M_M)
    first = design_phases(a, b, noise, P2Settings(method="bcd"))
    second = design_phases(a, b, noise, P2Settings(method="bcd"))
    assert all(st == "converged" for st in first.status)
    assert np.all((first.alpha_iterations >= 1) & (first.alpha_iterations <= 50))
    assert np.allclose(first.alpha.sum(axis=1), 1.0, rtol=1e-12) and np.all(first.alpha >= 0)
    for field in ("theta", "s", "objective_bps_hz", "worst_sample_bps_hz", "alpha", "alpha_iterations"):
        assert np.array_equal(getattr(first, field), getattr(second, field)), field
    # the alpha of eq. (12) at a point weights every sample by its jamming power
    power = sample_powers(b, first.s)
    assert np.allclose(jamming_weights(b, first.s), power / power.sum(axis=1, keepdims=True))
    # the iteration cap is honoured and reported
    capped = design_phases(a, b, noise, P2Settings(method="bcd", mu1=1e-300, max_alpha_iterations=2))
    assert np.all(capped.alpha_iterations == 2) and set(capped.status) == {"iteration_cap"}


def test_algorithm1_improves_on_its_starting_point():
    a, b, noise = los_instance(np.random.default_rng(4), irs=IRS_M_M)
    bcd = design_phases(a, b, noise, P2Settings(method="bcd"))
    align = design_phases(a, b, noise, P2Settings(method="align"))
    random = design_phases(a, b, noise, P2Settings(method="random"), rng=np.random.default_rng(0))
    # with Algorithm 1's final weights its phases beat the aligned ones, from which BCD starts
    a_n, b_n = a / np.sqrt(noise)[:, None], b / np.sqrt(noise)[:, None, None]
    B = weighted_jamming_matrix(b_n, bcd.alpha)
    aligned = np.log2(1 + ratio(align.s, signal_matrix(a_n), B, 1.0))
    assert np.all(bcd.objective_bps_hz >= aligned - ROUNDING_BPS_HZ)
    assert np.mean(bcd.objective_bps_hz - aligned) > 1e-3
    assert np.mean(bcd.objective_bps_hz) > np.mean(random.objective_bps_hz)


def test_outputs_are_consistent_with_the_raw_data():
    a, b, noise = los_instance(np.random.default_rng(5), irs=IRS_M_M)
    design = design_phases(a, b, noise, P2Settings(method="bcd"))
    assert design.theta.shape == (len(a), a.shape[1] - 1) and design.theta.dtype == np.float64
    assert np.all((design.theta >= 0) & (design.theta < 2 * np.pi))
    assert np.allclose(design.s, unit_modulus_vector(design.theta), atol=1e-12)
    signal = np.abs(np.sum(a * design.s, axis=1)) ** 2
    power = sample_powers(b, design.s)
    expected = np.log2(1 + signal / (np.sum(design.alpha * power, axis=1) + noise))
    worst = np.log2(1 + signal / (power.max(axis=1) + noise))
    assert np.allclose(design.objective_bps_hz, expected, rtol=1e-10)
    assert np.allclose(design.worst_sample_bps_hz, worst, rtol=1e-10)
    assert np.allclose(worst_sample_rate_bps_hz(a, b, noise, design.s), worst, rtol=1e-10)
    assert np.all(design.worst_sample_bps_hz <= design.objective_bps_hz + ROUNDING_BPS_HZ)
    assert np.all(np.isnan(design.sdr_bound_bps_hz)) and design.time_s > 0


def test_design_is_scale_free():
    a, b, noise = los_instance(np.random.default_rng(6))
    base = design_phases(a, b, noise, P2Settings(method="bcd"))
    scaled = design_phases(a * 1e5, b * 1e5, noise * 1e10, P2Settings(method="bcd"))
    assert np.allclose(np.exp(1j * scaled.theta), np.exp(1j * base.theta), atol=1e-8)
    assert np.allclose(scaled.objective_bps_hz, base.objective_bps_hz, rtol=1e-10)


def test_maxmin_is_never_worse_than_algorithm1_on_the_worst_sample():
    rng = np.random.default_rng(7)
    instances = [rayleigh_instance(rng, 4, 6, 8, jam_scale=1.5), los_instance(rng, irs=IRS_M_M)]
    gains = []
    for a, b, noise in instances:
        paper = design_phases(a, b, noise, P2Settings(method="bcd", max_alpha_iterations=10))
        maxmin = design_phases(a, b, noise, P2Settings(method="maxmin", max_alpha_iterations=10))
        # never worse by construction; the rates are recomputed from phases that went through angle()
        assert np.all(maxmin.worst_sample_bps_hz >= paper.worst_sample_bps_hz - ROUNDING_BPS_HZ)
        gains.append(maxmin.worst_sample_bps_hz - paper.worst_sample_bps_hz)
    # on i.i.d. channels with many samples the alpha-weighted design leaves a lot on the table
    assert np.mean(gains[0]) > 0.1


def test_maxmin_reaches_the_brute_force_max_min_for_two_elements():
    rng = np.random.default_rng(8)
    a, b, noise = rayleigh_instance(rng, 4, 2, 4, jam_scale=0.8)
    # (P2-mm) has local maxima on i.i.d. channels: the extra starts find the global one here
    design = design_phases(a, b, noise, P2Settings(method="maxmin", maxmin_extra_starts=4))
    grid = np.linspace(0.0, 2 * np.pi, 256, endpoint=False)
    s = unit_modulus_vector(np.stack(np.meshgrid(grid, grid, indexing="ij"), -1).reshape(-1, 2))
    for n in range(len(a)):
        signal = np.abs(s @ a[n]) ** 2
        jamming = np.max(np.abs(s @ b[n].T) ** 2, axis=1)
        best = np.log2(1 + signal / (jamming + noise[n])).max()
        assert design.worst_sample_bps_hz[n] >= best - 1e-3


def test_alignment_is_optimal_without_reflected_jamming():
    a, b, noise = los_instance(np.random.default_rng(9))
    b[..., :-1] = 0.0            # jamming through the direct path only: independent of the phases
    align = design_phases(a, b, noise, P2Settings(method="align"))
    bcd = design_phases(a, b, noise, P2Settings(method="bcd"))
    assert np.allclose(bcd.objective_bps_hz, align.objective_bps_hz, rtol=1e-9)
    assert np.allclose(np.abs(np.sum(a * align.s, axis=1)), np.abs(a).sum(axis=1), rtol=1e-12)
    assert set(align.status) == {"closed_form"} and np.all(align.alpha_iterations == 0)


def test_random_phases_are_seeded():
    a, b, noise = los_instance(np.random.default_rng(10))
    one = design_phases(a, b, noise, P2Settings(method="random"), rng=np.random.default_rng(1))
    same = design_phases(a, b, noise, P2Settings(method="random"), rng=np.random.default_rng(1))
    other = design_phases(a, b, noise, P2Settings(method="random"), rng=np.random.default_rng(2))
    assert np.array_equal(one.theta, same.theta)
    assert not np.allclose(one.theta, other.theta)


def test_no_irs_calls_no_solver(monkeypatch):
    def forbidden(*args, **kwargs):
        raise AssertionError("no solver may run without an IRS")
    monkeypatch.setattr(phases, "solve_p23_bcd", forbidden)
    monkeypatch.setattr(phases, "solve_p23_sdr", forbidden)
    monkeypatch.setattr(phases, "design_maxmin_batched", forbidden)
    rng = np.random.default_rng(11)
    a, b, noise = rayleigh_instance(rng, 3, 0, 5)
    for method in phases.METHODS:
        design = design_phases(a, b, noise, P2Settings(method=method, sdr_slots=[0]))
        assert design.theta.shape == (3, 0) and np.all(design.s == 1)
        power = np.abs(b[:, :, 0]) ** 2
        alpha = power / power.sum(axis=1, keepdims=True)
        expected = np.log2(1 + np.abs(a[:, 0]) ** 2 / ((alpha * power).sum(axis=1) + noise))
        assert np.allclose(design.objective_bps_hz, expected, rtol=1e-12)
        assert np.all(design.alpha_iterations == 0) and set(design.status) == {"no_irs"}


def test_sdr_method_matches_bcd_and_records_bounds():
    a, b, noise = los_instance(np.random.default_rng(12), 2, 2, n_samples=8, irs=IRS_M_M)
    a, b, noise = a[:3], b[:3], noise[:3]
    sdr = design_phases(a, b, noise, P2Settings(method="sdr"), rng=np.random.default_rng(0))
    bcd = design_phases(a, b, noise, P2Settings(method="bcd"))
    assert np.allclose(sdr.objective_bps_hz, bcd.objective_bps_hz, rtol=1e-5)
    assert np.all(np.isfinite(sdr.sdr_bound_bps_hz))
    assert np.all(sinr(sdr.objective_bps_hz) <= sinr(sdr.sdr_bound_bps_hz) * (1 + CLARABEL_REL))


def test_sdr_fast_dispatch():
    pytest.importorskip("irs_lib.solvers.phases.ipm")
    a, b, noise = los_instance(np.random.default_rng(13), 2, 2, n_samples=8, irs=IRS_M_M)
    fast = design_phases(a, b, noise, P2Settings(method="sdr_fast"), rng=np.random.default_rng(0))
    bcd = design_phases(a, b, noise, P2Settings(method="bcd"))
    assert np.allclose(fast.objective_bps_hz, bcd.objective_bps_hz, rtol=1e-5)
    assert np.all(sinr(fast.objective_bps_hz) <= sinr(fast.sdr_bound_bps_hz) * (1 + IPM_REL))


@pytest.mark.slow
def test_bcd_reaches_the_sdr_bound_at_l100():
    pytest.importorskip("irs_lib.solvers.phases.ipm")
    for irs in (IRS_G_M, IRS_M_M):
        a, b, noise = los_instance(np.random.default_rng(16), 10, 10, irs=irs)
        design = design_phases(a, b, noise, P2Settings(method="bcd", sdr_slots=range(len(a)), bound_method="sdr_fast"))
        achieved = sinr(design.objective_bps_hz)
        bound = sinr(design.sdr_bound_bps_hz)             # certified by the IPM
        assert np.all(achieved <= bound * (1 + IPM_REL))
        assert np.all(10 * np.log10(bound / achieved) <= 0.01)


def test_invalid_inputs_raise():
    a, b, noise = rayleigh_instance(np.random.default_rng(14), 2, 3, 2)
    with pytest.raises(ConfigError):
        design_phases(a, b[:, :, :-1], noise, P2Settings())
    with pytest.raises(ConfigError):
        design_phases(a, b, -noise, P2Settings())
    with pytest.raises(ConfigError, match=r"P2Settings.sdr_slots must lie in \[0, N\) = \[0, 2\)"):
        design_phases(a, b, noise, P2Settings(sdr_slots=[5]))
    with pytest.raises(ConfigError, match="settings must be a P2Settings"):
        design_phases(a, b, noise, "bcd")


@pytest.mark.parametrize("field, value, message", [
    ("method", "nope", "P2Settings.method must be one of"),
    ("bound_method", "cvx", "P2Settings.bound_method must be one of"),
    ("mu1", 0.0, "P2Settings.mu1 must be a finite number > 0"),
    ("mu1", float("nan"), "P2Settings.mu1 must be a finite number > 0"),
    ("max_alpha_iterations", 0, "P2Settings.max_alpha_iterations must be an integer >= 1"),
    ("max_alpha_iterations", 2.5, "P2Settings.max_alpha_iterations must be an integer >= 1"),
    ("n_randomisations", -1, "P2Settings.n_randomisations must be an integer >= 0"),
    ("bcd_tol", -1e-9, "P2Settings.bcd_tol must be a finite number >= 0"),
    ("bcd_max_sweeps", 0, "P2Settings.bcd_max_sweeps must be an integer >= 1"),
    ("maxmin_extra_starts", -1, "P2Settings.maxmin_extra_starts must be an integer >= 0"),
    ("sdr_solver", "NOT_A_SOLVER", "P2Settings.sdr_solver must be an installed cvxpy solver"),
    ("sdr_slots", [-1], "P2Settings.sdr_slots must be slot indices >= 0"),
])
def test_settings_name_the_bad_field_and_its_range(field, value, message):
    with pytest.raises(ConfigError, match=message):
        P2Settings(**{field: value})


def test_settings_are_frozen_and_hold_the_slots_as_a_tuple():
    settings = P2Settings(sdr_slots=range(3))
    assert settings.sdr_slots == (0, 1, 2) and P2Settings().sdr_slots is None
    with pytest.raises(AttributeError):
        settings.method = "sdr"


def test_without_jamming_samples_every_method_aligns():
    rng = np.random.default_rng(15)
    a, _, noise = rayleigh_instance(rng, 3, 4, 1)
    b = np.zeros((3, 0, 5), dtype=complex)
    optimum = np.log2(1 + np.abs(a).sum(axis=1) ** 2 / noise)     # |a@s| <= sum |a_l|
    for method in ("bcd", "maxmin", "sdr", "align"):
        design = design_phases(a, b, noise, P2Settings(method=method, sdr_slots=[0]))
        assert np.allclose(design.objective_bps_hz, optimum, rtol=1e-9), method
        assert np.allclose(design.worst_sample_bps_hz, optimum, rtol=1e-9), method
        # the recorded bound: P2.5 by Clarabel ("sdr"; also bound_method "sdr"), closed form for "maxmin"
        assert sinr(design.sdr_bound_bps_hz[0]) == pytest.approx(sinr(optimum[0]), rel=CLARABEL_REL)


def test_a_slot_without_signal_keeps_valid_phases():
    # water-filling gives 0 W to hopeless slots, so a[n] = 0 does occur
    a, b, noise = los_instance(np.random.default_rng(17), 2, 2, n_samples=5)
    a[1] = 0.0
    for method in ("bcd", "maxmin", "sdr", "align"):
        design = design_phases(a, b, noise, P2Settings(method=method))
        assert np.allclose(np.abs(design.s), 1.0) and np.all(np.isfinite(design.theta)), method
        assert design.objective_bps_hz[1] == 0 and design.worst_sample_bps_hz[1] == 0, method
