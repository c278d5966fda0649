"""P3 on the exact channel: the frozen-phase model built from the exact link vectors, its surrogate and
robust bound, and the bound on the amplitude term it neglects (docs/p3_trajectory.md, "P3 on the exact
channel"). The same checks as the far-field ones in test_p3.py: exact at q0, the surrogate tight at the
expansion point and a lower bound at random points, the SCA chain monotone."""

from dataclasses import replace

import numpy as np
import pytest

from irs_lib.config.loading import load_params
from irs_lib.config.resolve import resolve
from irs_lib.design.initial_trajectory import initial_trajectory, straight_line
from irs_lib.model.channel_model import with_channel_model
from irs_lib.model.exact import element_positions, exact_irs_channel
from irs_lib.model.gains import aligned_phases, cascade_factor, channel_gain, link_vectors, signal_gain
from irs_lib.model.jammer import JammerRegion, design_samples
from irs_lib.model.rate import slot_rates_bps_hz
from irs_lib.solvers.trajectory.bounds import expand, surrogate_bps_hz
from irs_lib.solvers.trajectory.frozen import (
    frozen_coefficients,
    frozen_gains,
    frozen_rate_bps_hz,
    reference_scaling_error_bound,
)
from irs_lib.solvers.trajectory.sca import solve_p3
from tests.solvers.trajectory.test_p3 import assert_feasible, assert_sca_chain, powers, random_trajectories

IRS_M = np.array([251.0, 50.0, 5.0])


@pytest.fixture(scope="module")
def exact():
    """The smoke profile on the exact channel with a 4 x 4 IRS (offsets up to 0.84 m), IRS-G, D_m = 20 m."""
    params = load_params("params/smoke.yaml", ["scenario.channel_model=exact", "scenario.irs.lx=4",
                                               "scenario.irs.lz=4"])
    return resolve(params)


def _theta(system, q, rng, kind):
    if kind == "gn":
        return aligned_phases(link_vectors(system, q[1:], system.gn_m))
    return rng.uniform(0, 2 * np.pi, (system.n_slots, system.n_elements))


@pytest.mark.parametrize("irs", ["irs_g", "irs_m"])
def test_the_frozen_model_is_the_exact_channel_at_q0(exact, irs):
    """Known jammer: signal and jamming gains at q0 are the exact gains (and differ from the far-field ones on
    the near-field link: the GN of IRS-G, the jammer of IRS-M)."""
    rng = np.random.default_rng(1)
    system = replace(exact, jammer_radius_m=0.0, **({"irs_m": IRS_M} if irs == "irs_m" else {}))
    q0 = initial_trajectory(system, "via_gn")
    theta = _theta(system, q0, rng, "random")
    model = frozen_coefficients(system, q0, theta)
    g0, gm = frozen_gains(system, model, q0)
    assert np.allclose(g0, signal_gain(system, q0[1:], theta), rtol=1e-12, atol=0)
    assert np.allclose(gm, channel_gain(system, q0[1:], theta, system.jammer_center_m), rtol=1e-12, atol=0)
    far = with_channel_model(system, "far_field")                  # the near-field link is not the far-field one
    near, near_far = (g0, signal_gain(far, q0[1:], theta)) if irs == "irs_g" else \
        (gm, channel_gain(far, q0[1:], theta, system.jammer_center_m))
    assert np.max(np.abs(near / near_far - 1.0)) > 1e-3
    p = powers(system, rng)
    rate = np.mean(slot_rates_bps_hz(p, g0, gm, system.jammer_power_w, system.noise_w))
    assert frozen_rate_bps_hz(system, model, q0, p) == pytest.approx(rate, rel=1e-12)


def test_the_robust_frozen_jamming_bounds_every_exact_sample(exact):
    """D_m > 0: the constructive frozen jamming at q0 is at least the exact gain of every design sample,
    and b4 is the largest exact reflected amplitude times d_ru, computed here from the element channels."""
    rng = np.random.default_rng(2)
    system = replace(exact, irs_m=IRS_M)
    q0 = initial_trajectory(system, "via_gn")
    theta = _theta(system, q0, rng, "gn")
    samples = design_samples(system, 60, 5)
    assert np.all(JammerRegion.from_system(system).admissible(samples))     # r_min from every element
    model = frozen_coefficients(system, q0, theta, samples)
    _, gm = frozen_gains(system, model, q0)
    assert np.all(gm >= channel_gain(system, q0[1:], theta, samples).max(axis=1) * (1 - 1e-12))
    h_mr, h_ru = exact_irs_channel(samples, system), exact_irs_channel(q0[1:], system)     # (T, L), (N, L)
    reflected = np.abs((cascade_factor(system, h_mr)[None] * (h_ru * np.exp(1j * theta))[:, None]).sum(axis=-1))
    d_ru = np.linalg.norm(q0[1:] - system.irs_m, axis=1)
    assert np.allclose(model.b4, reflected.max(axis=1) * d_ru, rtol=1e-9, atol=0)


@pytest.mark.parametrize("case", ["robust_irs_g", "robust_irs_m", "known_random", "known_destructive"])
def test_the_exact_surrogate_is_tight_at_q0_and_a_lower_bound_elsewhere(exact, case):
    rng = np.random.default_rng(8)
    system = exact
    if case == "robust_irs_m":
        system = replace(exact, irs_m=IRS_M)
    if case.startswith("known"):
        system = replace(exact, irs_m=IRS_M, jammer_radius_m=0.0)
    q0 = initial_trajectory(system, "via_gn") if case != "known_destructive" else straight_line(system)
    if case == "known_destructive":
        theta = np.mod(aligned_phases(link_vectors(system, q0[1:], system.jammer_center_m)) + np.pi, 2 * np.pi)
    else:
        theta = _theta(system, q0, rng, "gn" if case.startswith("robust") else "random")
    samples = design_samples(system, 40, 3) if system.jammer_radius_m > 0 else None
    model = frozen_coefficients(system, q0, theta, samples)
    if case == "known_destructive":
        assert np.all(model.M_m[:, 0, 1] < 0)
    p = powers(system, rng, n_silent=2)
    exp = expand(system, model, q0, p)
    assert surrogate_bps_hz(exp, q0) == pytest.approx(frozen_rate_bps_hz(system, model, q0, p), rel=1e-12)
    for spread_m in (3.0, 15.0):
        for q in random_trajectories(system, q0, rng, 40, spread_m):
            value = surrogate_bps_hz(exp, q)
            assert np.isfinite(value) or spread_m > 3.0
            assert value <= frozen_rate_bps_hz(system, model, q, p) + 1e-12


def test_p3_on_the_exact_channel_is_feasible_monotone_and_improves(exact):
    rng = np.random.default_rng(9)
    system = replace(exact, irs_m=IRS_M)
    q0 = initial_trajectory(system, "via_gn")
    model = frozen_coefficients(system, q0, _theta(system, q0, rng, "gn"), design_samples(system, 40, 4))
    p = powers(system, rng, n_silent=1)
    result = solve_p3(system, q0, p, model, trust_region_m=20.0, max_sca_iterations=3)
    assert result.status == "optimal"
    assert_feasible(system, result.q)
    assert np.all(np.linalg.norm(result.q[1:-1] - q0[1:-1], axis=1) <= 20.0 * result.iterations + 1e-6)  # per step
    assert_sca_chain(result)
    assert result.frozen_rate_bps_hz > frozen_rate_bps_hz(system, model, q0, p) + 1e-4


@pytest.mark.parametrize("profile, overrides", [("smoke.yaml", ["scenario.irs.lx=4", "scenario.irs.lz=4"]),
                                                ("paper.yaml", [])])
def test_the_neglected_amplitude_term_is_within_its_bound(profile, overrides):
    """Random UAV positions within the trust radius of q0: every element's ratio rho_l = d_ru / d_ru,l moves
    by at most exp(eps) - 1 (reference_scaling_error_bound), so the exact frozen-phase amplitude
    sum_l C_l / d_ru,l(q) is the model's within that fraction of the incoherent sum. The bound vanishes
    with the radius (tight at q0) and is within a factor of 20 of the largest ratio change found."""
    rng = np.random.default_rng(11)
    system = resolve(load_params(f"params/{profile}", ["scenario.channel_model=exact", *overrides]))
    q0 = initial_trajectory(system, "via_gn")
    uav, pos = q0[1:], element_positions(system)
    theta = rng.uniform(0, 2 * np.pi, (system.n_slots, system.n_elements))
    d0l = np.linalg.norm(uav[:, None] - pos, axis=-1)
    d0 = np.linalg.norm(uav - system.irs_m, axis=1)
    C = cascade_factor(system, exact_irs_channel(system.gn_m, system)) * exact_irs_channel(uav, system) * d0l \
        * np.exp(1j * theta)                                                     # (N, L): phases frozen at q0
    assert np.all(reference_scaling_error_bound(with_channel_model(system, "far_field"), q0, 20.0) == 0.0)
    bounds = {}
    for radius in (20.0, 2.0, 0.2):
        bound = reference_scaling_error_bound(system, q0, radius)
        bounds[radius] = bound
        largest = 0.0
        for _ in range(100):
            v = rng.normal(size=(system.n_slots, 3))
            v *= radius * rng.uniform(0, 1, (system.n_slots, 1)) ** (1 / 3) / np.linalg.norm(v, axis=1, keepdims=True)
            q = uav + v
            dl = np.linalg.norm(q[:, None] - pos, axis=-1)
            d = np.linalg.norm(q - system.irs_m, axis=1)
            ratio = np.abs((d[:, None] / dl) / (d0[:, None] / d0l) - 1.0)                # (N, L)
            assert np.all(ratio.max(axis=1) <= bound)
            largest = max(largest, float(np.max(ratio.max(axis=1) / bound)))
            err = np.abs(np.sum(C / dl, axis=1) - np.sum(C * (d0[:, None] / d0l), axis=1) / d)
            assert np.all(err <= bound * np.sum(np.abs(C) * d0[:, None] / d0l, axis=1) / d)
        assert largest > 0.05
    assert np.allclose(bounds[2.0] / bounds[0.2], 10.0, rtol=0.05)
    if profile == "paper.yaml":
        assert bounds[20.0].max() < 0.011                # at most 1.1 % over the paper's 20 m trust region
