"""Tests of the trajectory sub-problem (P3): frozen-phase model, first-order bounds, S-procedure, SCA."""

from dataclasses import replace

import numpy as np
import pytest

from irs_lib.config.loading import load_params
from irs_lib.config.resolve import resolve
from irs_lib.core.errors import SolverError
from irs_lib.core.geometry import distance_m, step_lengths_m
from irs_lib.design.initial_trajectory import initial_trajectory, straight_line
from irs_lib.model.gains import aligned_phases, channel_gain, link_vectors, signal_gain
from irs_lib.model.jammer import design_samples
from irs_lib.model.rate import slot_rates_bps_hz
from irs_lib.solvers.trajectory.bounds import (
    LENGTH_UNIT_M,
    DistanceTangent,
    expand,
    inv_square_tangent,
    product_lower_bound,
    quadratic_tangent_weights,
    rate_tangent,
    sprocedure_max_d_closed_form_h2,
    surrogate_bps_hz,
)
from irs_lib.solvers.trajectory.frozen import (
    frozen_coefficients,
    frozen_gains,
    frozen_rate_bps_hz,
)
from irs_lib.solvers.trajectory.p34 import (
    SPROCEDURE_FORMS,
    p3_problem,
    sprocedure_max_d_m2,
)
from irs_lib.solvers.trajectory.sca import solve_p3

IRS_M = np.array([251.0, 50.0, 5.0])


@pytest.fixture(scope="module")
def smoke():
    """The smoke profile: N = 20 slots, a 2 x 2 IRS near the GN, D_m = 20 m."""
    return resolve(load_params("params/smoke.yaml"))


def gn_phases(system, q):
    """Phases that co-phase the reflected GN paths with the direct one at q (N+1, 3): (N, L)."""
    return aligned_phases(link_vectors(system, q[1:], system.gn_m))


def destructive_phases(system, q):
    """Phases that co-phase the reflected jamming paths with each other, opposite the direct path."""
    return np.mod(aligned_phases(link_vectors(system, q[1:], system.jammer_center_m)) + np.pi, 2 * np.pi)


def robust_case(system, rng):
    q0 = initial_trajectory(system, "via_gn")
    samples = design_samples(system, 40, int(rng.integers(1 << 30)))
    model = frozen_coefficients(system, q0, gn_phases(system, q0), samples)
    return q0, model, samples


def negative_cross_case(system):
    """IRS-M, D_m = 0, phases that make the reflected jamming destructive: M_m[0, 1] < 0."""
    sys_m = replace(system, irs_m=IRS_M, jammer_radius_m=0.0)
    q0 = straight_line(sys_m)
    model = frozen_coefficients(sys_m, q0, destructive_phases(sys_m, q0))
    return sys_m, q0, model


def powers(system, rng, n_silent=0):
    p = system.p_avg_w * rng.uniform(0.5, 1.5, system.n_slots)
    p[rng.choice(system.n_slots, n_silent, replace=False)] = 0.0
    return p


def assert_surrogate_tight_and_below(system, model, exp, q0, p, rng):
    """P3's surrogate of ``exp`` (expanded at q0) equals the frozen rate at q0 and lies below it at random
    trajectories 3, 15 and 40 m around q0."""
    assert surrogate_bps_hz(exp, q0) == pytest.approx(frozen_rate_bps_hz(system, model, q0, p), rel=1e-12)
    for spread_m in (3.0, 15.0, 40.0):
        for q in random_trajectories(system, q0, rng, 40, spread_m):
            value = surrogate_bps_hz(exp, q)
            # the surrogate's domain holds a neighbourhood of q0; farther out a linearised signal
            # bound can reach zero in some slot (value -inf), which is still a lower bound
            assert np.isfinite(value) or spread_m > 15.0
            assert value <= frozen_rate_bps_hz(system, model, q, p) + 1e-12


def random_trajectories(system, q0, rng, count, spread_m):
    """Perturbed copies of q0 (endpoints kept, height kept): (count, N+1, 3)."""
    out = np.repeat(q0[None], count, axis=0)
    out[:, 1:-1, :2] += rng.normal(scale=spread_m, size=(count, system.n_slots - 1, 2))
    return out


def assert_feasible(system, q):
    assert q.shape == (system.n_slots + 1, 3)
    assert np.array_equal(q[0], system.q_start_m) and np.array_equal(q[-1], system.q_end_m)
    assert np.all(q[:, 2] == system.uav_height_m)
    assert np.all(step_lengths_m(q) <= system.d_max_m + 1e-6)


def assert_sca_chain(result, solver_tol=1e-7):
    """R(q_k) <= surrogate_{k+1} (to solver tolerance) <= R(q_{k+1}) (exact), and a non-decreasing surrogate."""
    rates = result.expansion_rates_bps_hz + [result.frozen_rate_bps_hz]
    for k, value in enumerate(result.surrogate_bps_hz):
        assert value >= rates[k] - solver_tol
        assert value <= rates[k + 1] + 1e-12
    assert np.all(np.diff(result.surrogate_bps_hz) >= -solver_tol)
    assert np.allclose(result.surrogate_bps_hz, result.solver_objective_bps_hz, rtol=0, atol=1e-6)


# ---------------------------------------------------------------------------------------------
# The frozen-phase model


def test_frozen_model_is_exact_at_q0_for_a_known_jammer(smoke):
    rng = np.random.default_rng(1)
    system = replace(smoke, jammer_radius_m=0.0)
    q0 = initial_trajectory(system, "via_gn")
    theta = rng.uniform(0, 2 * np.pi, (system.n_slots, system.n_elements))
    model = frozen_coefficients(system, q0, theta)
    g0, gm = frozen_gains(system, model, q0)
    true_g0 = signal_gain(system, q0[1:], theta)
    true_gm = channel_gain(system, q0[1:], theta, system.jammer_center_m)
    assert np.allclose(g0, true_g0, rtol=1e-12, atol=0)
    assert np.allclose(gm, true_gm, rtol=1e-12, atol=0)
    p = powers(system, rng)
    true_rate = np.mean(slot_rates_bps_hz(p, true_g0, true_gm, system.jammer_power_w, system.noise_w))
    assert frozen_rate_bps_hz(system, model, q0, p) == pytest.approx(true_rate, rel=1e-12)
    # random phases give cross terms of both signs: the case split of C1 and C2 is exercised
    assert np.any(model.M_m[:, 0, 1] < 0) and np.any(model.M_m[:, 0, 1] > 0)


def test_frozen_model_robust_lower_bounds_the_per_slot_worst_rate(smoke):
    rng = np.random.default_rng(2)
    q0, model, samples = robust_case(smoke, rng)
    theta = gn_phases(smoke, q0)
    p = powers(smoke, rng)
    _, gm = frozen_gains(smoke, model, q0)
    true_gm = channel_gain(smoke, q0[1:], theta, samples)                           # (N, T)
    assert np.all(gm >= true_gm.max(axis=1) * (1 - 1e-12))
    # b4 against an independent computation from the link vectors (reflected part = all but the last entry)
    w = link_vectors(smoke, q0[1:], samples)                                       # (N, T, L+1)
    reflected = np.abs(np.sum(w[..., :-1] * np.exp(1j * theta)[:, None, :], axis=-1))
    d_ru = distance_m(q0[1:], smoke.irs_m)
    assert np.allclose(model.b4, reflected.max(axis=1) * d_ru, rtol=1e-9, atol=0)
    g0 = signal_gain(smoke, q0[1:], theta)
    worst = np.mean(np.min(slot_rates_bps_hz(p[:, None], g0[:, None], true_gm, smoke.jammer_power_w,
                                             smoke.noise_w), axis=1))
    assert frozen_rate_bps_hz(smoke, model, q0, p) <= worst


# ---------------------------------------------------------------------------------------------
# Every bound is a bound


def test_rate_tangent_is_a_global_lower_bound_of_a_jointly_convex_function():
    rng = np.random.default_rng(3)
    f = lambda s, g: np.log2(1 + 1 / (s * g))  # noqa: E731
    s0, g0 = 10 ** rng.uniform(-4, 3, (2, 500))
    s, g = 10 ** rng.uniform(-4, 3, (2, 500))
    f0, z1, z2 = rate_tangent(s0, g0)
    assert np.allclose(f0, f(s0, g0), rtol=1e-14)
    assert np.all(f(s, g) >= f0 + z1 * (s - s0) + z2 * (g - g0) - 1e-12 * np.abs(f(s, g)))
    # the coefficients are the partial derivatives (central differences)
    h = 1e-6
    assert np.allclose(z1, (f(s0 * (1 + h), g0) - f(s0 * (1 - h), g0)) / (2 * h * s0), rtol=1e-6)
    assert np.allclose(z2, (f(s0, g0 * (1 + h)) - f(s0, g0 * (1 - h))) / (2 * h * g0), rtol=1e-6)
    # joint convexity: the analytic Hessian of ln(1 + 1/(S G)) is PSD
    s, g = 10 ** rng.uniform(-4, 3, (2, 2000))
    u = 1 + s * g
    h_ss = (2 * s * g + 1) / (s**2 * u**2)
    h_gg = (2 * s * g + 1) / (g**2 * u**2)
    h_sg = 1 / u**2
    assert np.all(h_ss > 0) and np.all(h_ss * h_gg - h_sg**2 >= -1e-12 * h_ss * h_gg)
    # the same Hessian by finite differences at a few points
    for k in range(5):
        x = np.array([s[k], g[k]])
        hess = np.empty((2, 2))
        ln_f = lambda v: np.log(1 + 1 / (v[0] * v[1]))  # noqa: E731
        step = 1e-4 * x
        for i in range(2):
            for j in range(2):
                e_i, e_j = np.eye(2)[i] * step[i], np.eye(2)[j] * step[j]
                hess[i, j] = (ln_f(x + e_i + e_j) - ln_f(x + e_i - e_j) - ln_f(x - e_i + e_j)
                              + ln_f(x - e_i - e_j)) / (4 * step[i] * step[j])
        scale = np.sqrt(np.outer([h_ss[k], h_gg[k]], [h_ss[k], h_gg[k]]))    # compare in the diagonal's units
        assert np.allclose(hess / scale, np.array([[h_ss[k], h_sg[k]], [h_sg[k], h_gg[k]]]) / scale, atol=1e-5)


def test_inverse_square_tangent():
    t = np.concatenate([np.linspace(1e-3, 10, 4001), [1.0]])
    assert np.all(t**-2 >= inv_square_tangent(t))
    assert inv_square_tangent(1.0) == 1.0
    # lower slack: F(q) <= F(q0) (3 - 2 tL) implies tL <= sqrt(F(q0) / F(q)) (xi <= 1/d)
    ratio = np.linspace(1e-3, 3, 3000)
    t_max = (3 - ratio) / 2
    assert np.all(t_max <= ratio**-0.5 + 1e-15)


def test_squared_distance_tangent(smoke):
    rng = np.random.default_rng(4)
    q0 = rng.uniform([-50, -50], [450, 250], (200, 2))
    q = rng.uniform([-50, -50], [450, 250], (200, 2))
    for node in (smoke.gn_m, smoke.irs_m, smoke.jammer_center_m):
        tan = DistanceTangent.at(q0, node, smoke.uav_height_m)
        assert np.allclose(tan.ratio(q0), 1.0, rtol=1e-14)
        assert np.allclose(tan.tangent_ratio(q0), 1.0, rtol=1e-14)
        assert np.all(tan.tangent_ratio(q) <= tan.ratio(q) + 1e-14)
        truth = distance_m(np.c_[q, np.full(200, smoke.uav_height_m)], node) ** 2 / (tan.f0_h2 * LENGTH_UNIT_M**2)
        assert np.allclose(tan.ratio(q), truth, rtol=1e-12)
        # E~ of eq. (16): the tangent of ||q - q_c||^2 in metres^2
        e_tilde = tan.f0_h2 * tan.tangent_ratio(q) * LENGTH_UNIT_M**2
        assert np.all(e_tilde <= truth * tan.f0_h2 * LENGTH_UNIT_M**2 + 1e-9)


def test_quadratic_form_tangent():
    rng = np.random.default_rng(5)
    n = 500
    c = rng.normal(size=(n, 2)) + 1j * rng.normal(size=(n, 2))
    M = np.real(np.conj(c)[:, :, None] * c[:, None, :])
    z0 = rng.uniform(0.1, 2, (n, 2))
    z = rng.uniform(0.0, 3, (n, 2))
    w = quadratic_tangent_weights(M, z0)
    g00 = np.einsum("ni,nij,nj->n", z0, M, z0)
    assert np.allclose(w.sum(axis=1), 2.0)
    exact = np.einsum("ni,nij,nj->n", z, M, z)
    bound = g00 * (np.sum(w * z / z0, axis=1) - 1)
    assert np.all(exact >= bound - 1e-12 * np.abs(exact))
    assert np.allclose(g00 * (np.sum(w, axis=1) - 1), g00)
    assert np.any(w < 0)     # negative weights occur: they take the upper slack
    # sign-aware slack substitution keeps the bound: lower slack where w >= 0, upper where w < 0
    t_true = z / z0
    t_sub = np.where(w >= 0, t_true * rng.uniform(0, 1, (n, 2)), t_true * rng.uniform(1, 2, (n, 2)))
    assert np.all(exact >= g00 * (np.sum(w * t_sub, axis=1) - 1) - 1e-12 * np.abs(exact))


def test_product_lower_bound():
    rng = np.random.default_rng(6)
    a, b = rng.uniform(0, 3, (2, 5000))
    assert np.all(a * b >= product_lower_bound(a, b) - 1e-15)
    assert product_lower_bound(1.0, 1.0) == 1.0
    # the cross term with lower slacks 0 <= aL <= a, 0 <= bL <= b: a b >= aL bL >= bound(aL, bL)
    a_low, b_low = a * rng.uniform(0, 1, 5000), b * rng.uniform(0, 1, 5000)
    assert np.all(a * b >= product_lower_bound(a_low, b_low) - 1e-15)


@pytest.mark.parametrize("form", SPROCEDURE_FORMS)
def test_sprocedure_gives_the_closest_distance_to_the_ball(form):
    rng = np.random.default_rng(7)
    centre, radius = np.array([250.0, 50.0, 0.0]), 20.0
    uav = np.c_[rng.uniform(-100, 600, (30, 2)), rng.uniform(25, 150, 30)]       # above the ball's top
    exact = (distance_m(uav, centre) - radius) ** 2
    d_max = sprocedure_max_d_m2(uav, centre, radius, form)
    assert np.allclose(d_max, exact, rtol=1e-6, atol=0)
    closed = sprocedure_max_d_closed_form_h2(distance_m(uav, centre) ** 2 / LENGTH_UNIT_M**2,
                                                distance_m(uav, centre) / LENGTH_UNIT_M,
                                                radius / LENGTH_UNIT_M)
    assert np.allclose(closed * LENGTH_UNIT_M**2, exact, rtol=1e-12)


@pytest.mark.parametrize("case", ["robust", "negative_cross", "mixed_cross"])
def test_surrogate_is_tight_at_q0_and_a_lower_bound_elsewhere(smoke, case):
    rng = np.random.default_rng(8)
    if case == "robust":
        system = smoke
        q0, model, _ = robust_case(system, rng)
    elif case == "negative_cross":
        system, q0, model = negative_cross_case(smoke)
        assert np.all(model.M_m[:, 0, 1] < 0)
    else:
        system = replace(smoke, jammer_radius_m=0.0)
        q0 = initial_trajectory(system, "via_gn")
        model = frozen_coefficients(system, q0, rng.uniform(0, 2 * np.pi, (system.n_slots, system.n_elements)))
        assert np.any(model.M_m[:, 0, 1] < 0) and np.any(model.M_m[:, 0, 1] > 0)
        assert np.any(model.M_g[:, 0, 1] < 0)
    p = powers(system, rng, n_silent=2)
    assert_surrogate_tight_and_below(system, model, expand(system, model, q0, p), q0, p, rng)


# ---------------------------------------------------------------------------------------------
# The SCA solver


def test_p3_robust_is_feasible_monotone_and_improves(smoke):
    rng = np.random.default_rng(9)
    q0, model, _ = robust_case(smoke, rng)
    p = powers(smoke, rng, n_silent=3)
    result = solve_p3(smoke, q0, p, model, max_sca_iterations=3)
    assert result.status == "optimal" and result.iterations == len(result.surrogate_bps_hz) >= 2
    assert_feasible(smoke, result.q)
    assert_sca_chain(result)
    assert result.frozen_rate_bps_hz > frozen_rate_bps_hz(smoke, model, q0, p) + 1e-3
    again = solve_p3(smoke, q0, p, model, max_sca_iterations=3)
    assert np.array_equal(again.q, result.q)                          # deterministic and reused
    assert p3_problem(smoke.n_slots, True, True, False, "lmi").n_solves >= 2 * result.iterations


def test_p3_lmi_and_soc_forms_agree(smoke):
    rng = np.random.default_rng(10)
    q0, model, _ = robust_case(smoke, rng)
    p = powers(smoke, rng)
    lmi = solve_p3(smoke, q0, p, model, max_sca_iterations=2, sprocedure="lmi")
    soc = solve_p3(smoke, q0, p, model, max_sca_iterations=2, sprocedure="soc")
    assert np.allclose(lmi.surrogate_bps_hz, soc.surrogate_bps_hz, rtol=0, atol=1e-6)
    assert np.max(np.abs(lmi.q - soc.q)) < 1e-2


def test_p3_known_jammer_with_destructive_irs(smoke):
    rng = np.random.default_rng(11)
    system, q0, model = negative_cross_case(smoke)
    p = powers(system, rng, n_silent=1)
    exp = expand(system, model, q0, p)
    assert np.all(exp.mneg[p > 0] > 0) and np.all(exp.lower_min["jam"][p > 0] == 0)
    result = solve_p3(system, q0, p, model, max_sca_iterations=3)
    assert_feasible(system, result.q)
    assert_sca_chain(result)
    assert result.frozen_rate_bps_hz > frozen_rate_bps_hz(system, model, q0, p)


def test_p3_mixed_cross_signs_and_no_irs(smoke):
    rng = np.random.default_rng(12)
    system = replace(smoke, jammer_radius_m=0.0)
    q0 = initial_trajectory(system, "via_gn")
    theta = rng.uniform(0, 2 * np.pi, (system.n_slots, system.n_elements))
    model = frozen_coefficients(system, q0, theta)
    p = powers(system, rng)
    exp = expand(system, model, q0, p)
    assert np.any(exp.mneg > 0) and np.any(exp.r12 > 0) and np.any(exp.sig_wm > 0)
    result = solve_p3(system, q0, p, model, max_sca_iterations=2)
    assert_feasible(system, result.q)
    assert_sca_chain(result)
    for radius in (0.0, 20.0):
        bare = replace(smoke, irs_m=None, irs_lx=0, irs_lz=0, jammer_radius_m=radius)
        model = frozen_coefficients(bare, q0, np.zeros((bare.n_slots, 0)), design_samples(bare, 5, 0))
        result = solve_p3(bare, q0, p, model, max_sca_iterations=2)
        assert_feasible(bare, result.q)
        assert_sca_chain(result)


def test_p3_trust_region_is_respected(smoke):
    rng = np.random.default_rng(13)
    q0, model, _ = robust_case(smoke, rng)
    p = powers(smoke, rng)
    free = solve_p3(smoke, q0, p, model, max_sca_iterations=1)
    assert np.max(distance_m(free.q, q0)) > 10.0
    boxed = solve_p3(smoke, q0, p, model, max_sca_iterations=1, trust_region_m=5.0)
    assert np.max(distance_m(boxed.q, q0)) <= 5.0 + 1e-6
    assert boxed.surrogate_bps_hz[0] <= free.surrogate_bps_hz[0] + 1e-7
    assert_sca_chain(boxed)


def test_p3_matches_brute_force_on_one_free_point(smoke):
    """N = 2: only q[1] is free, in the lens |q1 - q_start| <= D_max, |q1 - q_end| <= D_max."""
    system = replace(smoke, n_slots=2, q_start_m=np.array([150.0, 60.0, 100.0]),
                     q_end_m=np.array([190.0, 80.0, 100.0]))
    q0 = np.array([system.q_start_m, (system.q_start_m + system.q_end_m) / 2, system.q_end_m])
    model = frozen_coefficients(system, q0, gn_phases(system, q0), design_samples(system, 20, 3))
    p = np.array([1.0, 1.2])
    exp = expand(system, model, q0, p)
    result = solve_p3(system, q0, p, model, max_sca_iterations=1)
    best = result.surrogate_bps_hz[0]

    def grid_max(centre, half_width_m, step_m):
        xs = np.arange(-half_width_m, half_width_m + step_m / 2, step_m)
        pts = centre[:2] + np.stack(np.meshgrid(xs, xs, indexing="ij"), axis=-1).reshape(-1, 2)
        inside = (np.linalg.norm(pts - system.q_start_m[:2], axis=1) <= system.d_max_m) & \
                 (np.linalg.norm(pts - system.q_end_m[:2], axis=1) <= system.d_max_m)
        pts = pts[inside]
        q = np.repeat(q0[None], len(pts), axis=0)
        q[:, 1, :2] = pts
        values = np.array([surrogate_bps_hz(exp, qi) for qi in q])
        return pts, values

    pts, values = grid_max(q0[1], 32.0, 1.0)
    pts, values = grid_max(np.r_[pts[np.argmax(values)], 0.0], 1.5, 0.05)
    assert best >= values.max() - 1e-7                              # the solver is optimal
    # and the grid's best point is the solver's point, to the fine grid's resolution (0.05 m)
    assert np.linalg.norm(pts[np.argmax(values)] - result.q[1, :2]) <= 2 * 0.05 * np.sqrt(2)


def test_p3_moves_towards_the_gn_when_jamming_is_negligible(smoke):
    rng = np.random.default_rng(15)
    system = smoke.with_jammer(jammer_power_w=1e-9)                    # -60 dBm
    q0 = straight_line(system)
    model = frozen_coefficients(system, q0, gn_phases(system, q0), design_samples(system, 20, 5))
    p = powers(system, rng)
    result = solve_p3(system, q0, p, model, max_sca_iterations=3)
    assert_feasible(system, result.q)
    assert_sca_chain(result)
    before = distance_m(q0[1:], system.gn_m).mean()
    after = distance_m(result.q[1:], system.gn_m).mean()
    assert after < before - 5.0


def test_p3_raises_solver_error_when_infeasible(smoke):
    rng = np.random.default_rng(16)
    q0, model, _ = robust_case(smoke, rng)
    slow = replace(smoke, v_max_mps=1.0)                              # 0.5 m a slot: q_end unreachable
    with pytest.raises(SolverError) as info:
        solve_p3(slow, q0, powers(smoke, rng), model, max_sca_iterations=1)
    assert info.value.subproblem == "P3" and info.value.status != "optimal"
