"""Tests of the SDR (P2.5) through cvxpy and of the rank-one recovery.

Tolerances: tests/solvers/phases/tolerances.py.
"""

import numpy as np
import pytest
from scipy.optimize import minimize

from irs_lib.core.errors import SolverError
from irs_lib.model.gains import unit_modulus_vector
from irs_lib.solvers.phases.bcd import solve_p23_bcd
from irs_lib.solvers.phases.sdr import (
    _p25_problem,
    feasible_lower_bound,
    recover_unit_modulus,
    solve_p23_sdr,
    solve_p25_cvxpy,
)
from irs_lib.solvers.phases.unit_modulus import aligned_unit_modulus, ratio, signal_matrix
from tests.solvers.phases.tolerances import CLARABEL_REL, ROUNDING_REL


def _instance(rng, n_elements, n_samples, jam_scale=0.7, power_w=1.0):
    """One slot: i.i.d. CN(0, power_w) signal vector, jamming matrix of n_samples weighted vectors."""
    m = n_elements + 1
    a = np.sqrt(power_w / 2) * (rng.standard_normal(m) + 1j * rng.standard_normal(m))
    b = jam_scale * np.sqrt(power_w / 2) * (rng.standard_normal((n_samples, m))
                                            + 1j * rng.standard_normal((n_samples, m)))
    alpha = rng.dirichlet(np.ones(n_samples))
    return a, (np.conj(b).T * alpha) @ b


def _brute_force(a, B, noise, points_per_phase=128):
    n_elements = a.size - 1
    grid = np.linspace(0.0, 2 * np.pi, points_per_phase, endpoint=False)
    theta = np.stack(np.meshgrid(*([grid] * n_elements), indexing="ij"), -1).reshape(-1, n_elements)
    A = signal_matrix(a)
    values = ratio(unit_modulus_vector(theta), A, B, noise)
    best = int(np.argmax(values))
    polished = minimize(lambda t: -ratio(unit_modulus_vector(t), A, B, noise), theta[best],
                        method="BFGS", options={"gtol": 1e-12})
    return max(values[best], -polished.fun)


@pytest.mark.parametrize("n_elements", [1, 2, 3])
def test_sdr_bounds_brute_force_and_recovery_matches_it(n_elements):
    # L = 1: the SDR is always tight (a rank-one optimum exists when (rank)^2 <= #constraints = 3);
    # L = 2, 3: seeds where the relaxation is tight on i.i.d. channels (it is not always: 3 of 120
    # L = 3 slots were not); the bound must hold everywhere.
    rng = np.random.default_rng(20 + n_elements)
    for _ in range(4):
        a, B = _instance(rng, n_elements, 3)
        optimum = _brute_force(a, B, 1.0, points_per_phase=128 if n_elements < 3 else 64)
        result = solve_p25_cvxpy(signal_matrix(a), B, 1.0)
        assert result.value >= optimum * (1 - CLARABEL_REL)
        s = recover_unit_modulus(result.V, signal_matrix(a), B, 1.0, 20, rng)
        assert ratio(s, signal_matrix(a), B, 1.0) == pytest.approx(optimum, rel=1e-5)
        assert result.value == pytest.approx(optimum, rel=1e-5)


def test_result_satisfies_p25_in_caller_units():
    rng = np.random.default_rng(1)
    a, B = _instance(rng, 6, 5, power_w=1e-12)      # watts: the solver must see scaled data
    noise = 1e-13
    result = solve_p25_cvxpy(signal_matrix(a), B, noise)
    assert result.status == "optimal"
    V_tilde = result.k * result.V
    assert np.allclose(np.diag(result.V), 1.0, atol=1e-7)
    assert np.linalg.eigvalsh(result.V)[0] >= -1e-7
    assert np.real(np.trace(B @ V_tilde)) + result.k * noise == pytest.approx(1.0, rel=1e-6)
    assert np.real(np.trace(signal_matrix(a) @ V_tilde)) == pytest.approx(result.value, rel=1e-6)
    assert result.duality_gap < 1e-6
    assert result.value >= feasible_lower_bound(signal_matrix(a), B, noise) * (1 - CLARABEL_REL)
    # the bound is a property of the SINR: the same slot in SINR units gives the same value
    unit = solve_p25_cvxpy(signal_matrix(a) / noise, B / noise, 1.0)
    assert unit.value == pytest.approx(result.value, rel=1e-6)


def test_clarabel_and_scs_agree_at_l16():
    rng = np.random.default_rng(2)
    for _ in range(2):
        a, B = _instance(rng, 16, 20, jam_scale=0.3, power_w=1e-12)
        noise = 1e-12
        clarabel = solve_p25_cvxpy(signal_matrix(a), B, noise, solver="CLARABEL")
        scs = solve_p25_cvxpy(signal_matrix(a), B, noise, solver="SCS")
        assert clarabel.value == pytest.approx(scs.value, rel=1e-5)
        assert clarabel.value >= feasible_lower_bound(signal_matrix(a), B, noise) * (1 - CLARABEL_REL)


def test_problem_is_dpp_and_built_once_per_size():
    problem = _p25_problem(5)[0]
    assert problem.is_dcp(dpp=True)
    assert _p25_problem(5)[0] is problem
    assert _p25_problem(6)[0] is not problem


def test_recovery_of_a_rank_one_matrix_and_determinism():
    rng = np.random.default_rng(3)
    a, B = _instance(rng, 5, 4)
    v = unit_modulus_vector(rng.uniform(0, 2 * np.pi, 5)) * np.exp(0.7j)   # a global rotation
    s = recover_unit_modulus(np.outer(v, np.conj(v)), signal_matrix(a), B, 1.0, 0, None)
    assert np.allclose(s, v / v[-1], atol=1e-10)
    # randomisation: same seed, same answer; never worse than the eigenvector alone
    result = solve_p25_cvxpy(signal_matrix(a), B, 1.0)
    noisy_V = result.V + 0.3 * np.eye(6)
    s1 = recover_unit_modulus(noisy_V, signal_matrix(a), B, 1.0, 50, np.random.default_rng(9))
    s2 = recover_unit_modulus(noisy_V, signal_matrix(a), B, 1.0, 50, np.random.default_rng(9))
    s0 = recover_unit_modulus(noisy_V, signal_matrix(a), B, 1.0, 0, None)
    assert np.array_equal(s1, s2)
    assert ratio(s1, signal_matrix(a), B, 1.0) >= ratio(s0, signal_matrix(a), B, 1.0) * (1 - ROUNDING_REL)


def test_batched_sdr_matches_bcd_on_tight_slots():
    rng = np.random.default_rng(4)
    pairs = [_instance(rng, 2, 2) for _ in range(3)]
    a = np.stack([p[0] for p in pairs])
    B = np.stack([p[1] for p in pairs])
    s, results = solve_p23_sdr(a, B, 1.0, 10, rng)
    bcd = solve_p23_bcd(a, B, 1.0)
    values = ratio(s, signal_matrix(a), B, 1.0)
    assert np.all(values <= np.array([r.value for r in results]) * (1 + CLARABEL_REL))
    assert np.allclose(values, bcd.value, rtol=1e-5)
    assert np.all(values >= ratio(aligned_unit_modulus(a), signal_matrix(a), B, 1.0) * (1 - 1e-9))


@pytest.mark.filterwarnings("ignore:Solution may be inaccurate")
def test_non_optimal_status_raises():
    rng = np.random.default_rng(5)
    a, B = _instance(rng, 3, 2)
    with pytest.raises(SolverError) as info:
        solve_p25_cvxpy(signal_matrix(a), B, 1.0, solver="SCS", solver_options={"max_iters": 2})
    assert info.value.subproblem == "P2"
