"""Tests of the exact coordinate ascent for (P2.3) and the unit-modulus helpers.

Tolerances: tests/solvers/phases/tolerances.py.
"""

import numpy as np
import pytest
from scipy.linalg import eigh
from scipy.optimize import minimize

from irs_lib.model.gains import unit_modulus_vector
from irs_lib.solvers.phases.bcd import (
    ExplicitJamming,
    bcd_continue,
    bcd_maximise_ratio,
    best_phase_of_ratio,
    generalised_eigen_start,
    solve_p23_bcd,
    solve_p23_bcd_chunked,
)
from irs_lib.solvers.phases.sdr import solve_p25_cvxpy
from irs_lib.solvers.phases.unit_modulus import (
    aligned_unit_modulus,
    phases_of,
    project_unit_modulus,
    ratio,
    signal_matrix,
)
from tests.solvers.phases.tolerances import CLARABEL_REL, ROUNDING_REL


def _rayleigh(rng, n_slots, n_elements, n_samples, jam_scale=0.7):
    """i.i.d. CN(0, 1) signal vectors a (N, M) and a weighted jamming matrix B (N, M, M) of
    n_samples jammer vectors with Dirichlet weights; noise 1 (SINR units)."""
    m = n_elements + 1
    a = (rng.standard_normal((n_slots, m)) + 1j * rng.standard_normal((n_slots, m))) / np.sqrt(2)
    b = jam_scale * (rng.standard_normal((n_slots, n_samples, m))
                     + 1j * rng.standard_normal((n_slots, n_samples, m))) / np.sqrt(2)
    alpha = rng.dirichlet(np.ones(n_samples), size=n_slots)
    B = np.einsum("nti,nt,ntj->nij", np.conj(b), alpha, b)
    return a, B


def _brute_force_max(a, B, points_per_phase):
    """Global maximum of P2.3 for tiny L: the best point of a full phase grid, polished by BFGS."""
    n_elements = a.size - 1
    grid = np.linspace(0.0, 2 * np.pi, points_per_phase, endpoint=False)
    theta = np.stack(np.meshgrid(*([grid] * n_elements), indexing="ij"), -1).reshape(-1, n_elements)
    A = signal_matrix(a)
    values = ratio(unit_modulus_vector(theta), A, B, 1.0)
    best = int(np.argmax(values))
    polished = minimize(lambda t: -ratio(unit_modulus_vector(t), A, B, 1.0), theta[best],
                        method="BFGS", options={"gtol": 1e-12})
    return values[best], max(values[best], -polished.fun)


def test_exact_update_equals_dense_grid_maximum():
    rng = np.random.default_rng(0)
    theta = np.linspace(0.0, 2 * np.pi, 400_001)
    for _ in range(60):
        z1, z2 = rng.standard_normal(2) + 1j * rng.standard_normal(2)
        z1 *= rng.uniform(0, 3)
        c1 = abs(z1) + rng.uniform(0.0, 2.0)            # numerator >= 0
        c2 = abs(z2) + 10.0 ** rng.uniform(-3, 1)       # denominator > 0
        e, value = best_phase_of_ratio(c1, z1, c2, z2)
        f = (c1 + np.real(z1 * np.exp(1j * theta))) / (c2 + np.real(z2 * np.exp(1j * theta)))
        assert abs(abs(e) - 1.0) < 1e-12
        direct = (c1 + np.real(z1 * e)) / (c2 + np.real(z2 * e))
        assert value == pytest.approx(direct, rel=1e-12)
        assert value >= f.max() * (1 - 1e-12)           # no grid point beats the closed form
        assert value <= f.max() * (1 + 1e-6)            # and the grid gets within its resolution


def test_exact_update_special_cases():
    # no phase dependence in the denominator: maximise the numerator, c1 + |z1|
    e, value = best_phase_of_ratio(1.0, 0.5 * np.exp(0.3j), 2.0, 0.0)
    assert value == pytest.approx(1.5 / 2.0) and np.angle(e) == pytest.approx(-0.3)
    # constant numerator: minimise the denominator, c2 - |z2|
    e, value = best_phase_of_ratio(1.0, 0.0, 2.0, 1.5 * np.exp(-1.1j))
    assert value == pytest.approx(1.0 / 0.5) and np.angle(e) == pytest.approx(1.1 + np.pi - 2 * np.pi)
    # constant ratio: any phase, value unchanged, e stays on the unit circle
    e, value = best_phase_of_ratio(1.0, 0.0, 2.0, 0.0)
    assert value == pytest.approx(0.5) and abs(e) == 1.0


@pytest.mark.parametrize("n_elements", [1, 2])
def test_bcd_matches_brute_force_on_tiny_rayleigh_instances(n_elements):
    # L = 1 is one exact coordinate step; on L = 2 i.i.d. instances BCD found the global maximum
    # in all seeds tried (on L = 3 i.i.d. instances it stopped at a local maximum in 2 of 120:
    # L = 3 is tested on line-of-sight instances in test_algorithm1.py)
    rng = np.random.default_rng(10 + n_elements)
    a, B = _rayleigh(rng, 6, n_elements, 3)
    result = solve_p23_bcd(a, B, 1.0)
    assert np.all(result.converged)
    for n in range(len(a)):
        grid_best, optimum = _brute_force_max(a[n], B[n], 128)
        assert result.value[n] >= grid_best * (1 - 1e-9)
        assert result.value[n] == pytest.approx(optimum, rel=1e-6)


def test_bcd_is_monotone_and_keeps_unit_modulus():
    rng = np.random.default_rng(2)
    a, B = _rayleigh(rng, 5, 12, 6)
    A = signal_matrix(a)
    s = unit_modulus_vector(rng.uniform(0, 2 * np.pi, (5, 12)))
    previous = ratio(s, A, B, 1.0)
    for _ in range(15):
        result = bcd_maximise_ratio(a, B, 1.0, s, tol=0.0, max_sweeps=1)
        assert np.all(result.value >= previous * (1 - ROUNDING_REL))
        assert np.allclose(np.abs(result.s), 1.0, atol=1e-14)
        assert np.all(result.s[:, -1] == 1.0)
        assert np.allclose(result.value, ratio(result.s, A, B, 1.0), rtol=1e-12)
        previous, s = result.value, result.s
    # one sweep from a random point improves every slot
    first = bcd_maximise_ratio(a, B, 1.0, unit_modulus_vector(np.zeros((5, 12))), max_sweeps=1)
    assert np.all(first.value > ratio(unit_modulus_vector(np.zeros((5, 12))), A, B, 1.0))


def test_bcd_never_exceeds_the_sdr_bound():
    rng = np.random.default_rng(3)
    a, B = _rayleigh(rng, 4, 6, 8, jam_scale=1.5)
    result = solve_p23_bcd(a, B, 1.0)
    for n in range(len(a)):
        bound = solve_p25_cvxpy(signal_matrix(a[n]), B[n], 1.0).value
        # Clarabel (gap tolerance 1e-7) stops up to ~1e-6 below the true SDR optimum
        assert result.value[n] <= bound * (1 + CLARABEL_REL)


def test_starting_points():
    rng = np.random.default_rng(4)
    a, B = _rayleigh(rng, 3, 7, 4)
    # aligned phases maximise |a@s|^2 = (sum |a_l|)^2
    s = aligned_unit_modulus(a)
    assert np.allclose(np.abs(np.sum(a * s, axis=1)), np.abs(a).sum(axis=1), rtol=1e-12)
    # the generalised eigenvector (B + noise/M I)^{-1} conj(a) is the top eigenvector of the pencil
    noise, m = 1.0, a.shape[1]
    for n in range(len(a)):
        C = B[n] + noise / m * np.eye(m)
        top = eigh(signal_matrix(a[n]), C, eigvals_only=True)[-1]
        x = np.linalg.solve(C, np.conj(a[n]))
        quotient = np.real(np.conj(x) @ signal_matrix(a[n]) @ x) / np.real(np.conj(x) @ C @ x)
        assert quotient == pytest.approx(top, rel=1e-10)
        assert np.allclose(generalised_eigen_start(a[n:n + 1], B[n:n + 1], noise)[0],
                           project_unit_modulus(x), atol=1e-12)
    # the solver starts from the better candidate and never decreases, so it is never below either
    # start (up to the rounding of two different evaluations of the ratio)
    result = solve_p23_bcd(a, B, noise)
    for start in (aligned_unit_modulus(a), generalised_eigen_start(a, B, noise)):
        assert np.all(result.value >= ratio(start, signal_matrix(a), B, noise) * (1 - ROUNDING_REL))


def test_phase_helpers_round_trip():
    rng = np.random.default_rng(5)
    theta = rng.uniform(0, 2 * np.pi, (4, 9))
    s = unit_modulus_vector(theta)
    assert s.shape == (4, 10) and np.all(s[:, -1] == 1)
    assert np.allclose(np.exp(1j * phases_of(s)), np.exp(1j * theta), atol=1e-12)
    rotated = s * np.exp(1j * rng.uniform(0, 2 * np.pi, (4, 1))) * 3.0
    assert np.allclose(project_unit_modulus(rotated), s, atol=1e-12)
    assert np.all((phases_of(rotated) >= 0) & (phases_of(rotated) < 2 * np.pi))


def test_chunked_solve_equals_one_batch():
    """130 slots in chunks of 64 (64 + 64 + 2), each chunk's B formed only for its slots: every output
    identical to one solve of all slots (slots that converge first keep sweeping in one batch; the
    chunks that stop early get the missing sweeps)."""
    rng = np.random.default_rng(8)
    a, B = _rayleigh(rng, 130, 6, 9)
    s_warm = unit_modulus_vector(rng.uniform(0, 2 * np.pi, (130, 6)))
    whole = solve_p23_bcd(a, B, 1.0, s_warm=s_warm, tol=1e-12)
    chunks = [slice(0, 64), slice(64, 128), slice(128, 130)]
    parts = solve_p23_bcd_chunked(a, lambda sl: B[sl], 1.0, s_warm, chunks, tol=1e-12)
    ran = [int(whole.sweeps[sl].max()) for sl in chunks]
    assert len(set(ran)) > 1                       # the chunks alone would stop at different sweeps
    for name in ("s", "value", "sweeps", "converged"):
        assert np.array_equal(getattr(whole, name), getattr(parts, name)), name


def test_continuing_equals_running_longer():
    rng = np.random.default_rng(9)
    a, B = _rayleigh(rng, 5, 4, 6)
    s0 = aligned_unit_modulus(a)
    long = bcd_maximise_ratio(a, B, 1.0, s0, tol=0.0, max_sweeps=7)
    short = bcd_maximise_ratio(a, B, 1.0, s0, tol=0.0, max_sweeps=3)
    more = bcd_continue(a, B, 1.0, short, 4, tol=0.0)
    for name in ("s", "value", "sweeps", "converged"):
        assert np.array_equal(getattr(long, name), getattr(more, name)), name


def test_explicit_operator_is_the_explicit_arithmetic():
    """An (N, M, M) array and ExplicitJamming wrapping it give the same result bit for bit."""
    rng = np.random.default_rng(10)
    a, B = _rayleigh(rng, 7, 5, 8)
    s0 = aligned_unit_modulus(a)
    r1 = bcd_maximise_ratio(a, B, 1.0, s0)
    r2 = bcd_maximise_ratio(a, ExplicitJamming(B), 1.0, s0)
    assert np.array_equal(r1.s, r2.s) and np.array_equal(r1.value, r2.value)
