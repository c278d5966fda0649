"""Tests of the structured interior-point solver of P2.5 (irs_lib.solvers.phases.ipm).

References are written here independently: P2.5 and its dual D2.5 in cvxpy (Clarabel, SCS), brute
force over the phases for n = 2, the closed form for B = 0, and random unit-modulus points.
Two values of the IPM, or one against an exact reference, agree to IPM_REL: each is a certified
upper bound within 10 tol of its primal value when the status is "optimal"
(tests/solvers/phases/tolerances.py).
"""

import cvxpy as cp
import numpy as np
import pytest

from benchmarks.bench_p2 import run, summary_table
from irs_lib.solvers.phases.ipm import (
    _certificate,
    _jamming_floor,
    _lower_bound,
    _upper_bound,
    solve_p25_ipm,
    solve_p25_ipm_batch,
    solve_p25_ipm_certified,
)
from tests.helpers.instances import blas_threads, los_instance, rayleigh_instance
from tests.solvers.phases.tolerances import IPM_REL, IPM_TOL

TOL = IPM_TOL


@pytest.fixture(autouse=True, scope="module")
def one_blas_thread():
    """n <= 101 kernels run faster on one BLAS thread, and much faster on a loaded machine."""
    with blas_threads(1):
        yield


def ratio(A, B, noise, V):
    """tr(A V) / (tr(B V) + noise) for Hermitian V (n, n) (the P2.4 objective)."""
    return np.real(np.trace(A @ V)) / (np.real(np.trace(B @ V)) + noise)


def unit_diag_psd(X):
    """Project a solver's X onto {V >= 0, diag(V) = 1}: clip negative eigenvalues, rescale."""
    lam, U = np.linalg.eigh(0.5 * (X + X.conj().T))
    X = (U * np.maximum(lam, 0.0)) @ U.conj().T
    s = 1.0 / np.sqrt(np.real(np.diag(X)))
    return X * s[:, None] * s[None, :]


def cvxpy_p25(A, B, noise, solver, **opts):
    """P2.5 in cvxpy on data divided by tr(B) + noise; returns (value, V with unit diagonal)."""
    n = A.shape[0]
    d = np.real(np.trace(B)) + noise
    X = cp.Variable((n, n), hermitian=True)
    k = cp.Variable(nonneg=True)
    cons = [cp.real(cp.diag(X)) == k, cp.real(cp.trace((B / d) @ X)) + k * noise / d == 1, X >> 0]
    prob = cp.Problem(cp.Maximize(cp.real(cp.trace((A / d) @ X))), cons)
    prob.solve(solver=solver, **opts)
    assert prob.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE), prob.status
    return prob.value, unit_diag_psd(X.value)


def cvxpy_d25(A, B, noise, solver, **opts):
    """The dual D2.5 (min t s.t. t B + diag(u) - A >= 0, noise t >= sum u), same scaling."""
    n = A.shape[0]
    d = np.real(np.trace(B)) + noise
    t = cp.Variable()
    u = cp.Variable(n)
    cons = [t * (B / d) + cp.diag(u) - A / d >> 0, (noise / d) * t - cp.sum(u) >= 0]
    prob = cp.Problem(cp.Minimize(t), cons)
    prob.solve(solver=solver, **opts)
    assert prob.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE), prob.status
    return prob.value


def instances():
    """(name, A, B, noise): i.i.d. Rayleigh ones (the L = 16, T = 20 ones are the hard, non-tight
    cases) and line-of-sight ones (rank-one dominated B), n = 5..17."""
    rng = np.random.default_rng(20240601)
    out = [
        ("rayleigh-L4", *rayleigh_instance(4, rng, T=40)),
        ("rayleigh-L9", *rayleigh_instance(9, rng, T=20)),
        ("hard-rayleigh-L16", *rayleigh_instance(16, rng, T=20)),
        ("hard-rayleigh-L16-low-noise", *rayleigh_instance(16, rng, T=20, noise=0.01)),
    ]
    for L in (4, 9, 16):
        out.append((f"los-L{L}", *los_instance(L, rng)))
    return out


INSTANCES = instances()
IDS = [name for name, *_ in INSTANCES]


@pytest.fixture(scope="module")
def solved():
    """IPM results and certificates of INSTANCES, keyed by name."""
    out = {}
    for name, A, B, noise in INSTANCES:
        (res,), (cert,) = solve_p25_ipm_certified(A, B, noise)
        out[name] = (res, cert)
    return out


@pytest.mark.filterwarnings("ignore:Solution may be inaccurate")  # accuracy is checked below
@pytest.mark.parametrize("case", INSTANCES, ids=IDS)
def test_agrees_with_clarabel_and_scs(case, solved):
    name, A, B, noise = case
    res, cert = solved[name]
    assert res.status == "optimal"
    v_clar, V_clar = cvxpy_p25(A, B, noise, "CLARABEL")
    v_scs, V_scs = cvxpy_p25(A, B, noise, "SCS", eps=1e-10, max_iters=200_000)
    # the dual: Clarabel fails on it where noise/(tr B + noise) ~ 1e-7 (line of sight); SCS copes
    d_scs = cvxpy_d25(A, B, noise, "SCS", eps=1e-10, max_iters=200_000)
    for ref in (v_clar, v_scs, d_scs):
        assert abs(ref - res.value) <= 1e-6 * res.value
    assert abs(v_scs - res.value) <= IPM_REL * res.value  # SCS at eps 1e-10 is tighter still
    # any feasible V of the other solvers stays below the certified bound
    for V in (V_clar, V_scs):
        assert ratio(A, B, noise, V) <= res.value * (1 + 1e-12)


def test_hard_instances_are_not_tight(solved):
    """The hard cases have an SDR optimum far from rank one; line of sight gives rank one."""
    for name, A, _, _ in INSTANCES:
        V = solved[name][0].V
        top = np.linalg.eigvalsh(V)[-1] / A.shape[0]
        if name.startswith("hard"):
            assert top < 0.95
        if name.startswith("los"):
            assert top > 0.999


@pytest.mark.parametrize("case", INSTANCES, ids=IDS)
def test_primal_and_dual_certificates(case, solved):
    name, A, B, noise = case
    res, cert = solved[name]
    n = A.shape[0]
    V = res.V
    np.testing.assert_allclose(V, V.conj().T, atol=0)
    np.testing.assert_allclose(np.diag(V), np.ones(n), atol=1e-12)
    assert np.linalg.eigvalsh(V)[0] >= -1e-10
    primal = ratio(A, B, noise, V)
    assert primal == pytest.approx(cert.primal_value, rel=1e-12)
    # dual certificate: t B + diag(u) - A >= 0 and noise t >= sum(u)
    Z = cert.t * B + np.diag(cert.u) - A
    assert np.linalg.eigvalsh(Z)[0] >= -1e-12 * np.linalg.norm(Z, 2)
    assert noise * cert.t - cert.u.sum() >= -1e-12 * abs(noise * cert.t)
    assert cert.t == res.value
    # value equals the primal objective within the reported gap, and the gap is small
    assert -1e-13 * res.value <= res.value - primal <= (res.duality_gap + 1e-12) * res.value
    assert res.duality_gap <= 10 * TOL
    # the scaling bounds of the solver bracket the value
    args = (A[None], B[None], np.array([noise]))
    assert _lower_bound(*args)[0] <= primal * (1 + 1e-12)
    assert res.value <= _upper_bound(*args)[0] * (1 + 1e-12)
    # Charnes-Cooper scale: k = 1 / (tr(B V) + noise) at the optimum
    assert res.k * (np.real(np.trace(B @ V)) + noise) == pytest.approx(1.0, rel=1e-6)


@pytest.mark.parametrize("case", INSTANCES, ids=IDS)
def test_weak_duality_random_unit_modulus(case, solved):
    name, A, B, noise = case
    value = solved[name][0].value
    rng = np.random.default_rng(7)
    n = A.shape[0]
    s = np.exp(2j * np.pi * rng.random((2000, n)))
    num = np.real(np.einsum("ki,ij,kj->k", s.conj(), A, s))
    den = np.real(np.einsum("ki,ij,kj->k", s.conj(), B, s)) + noise
    assert np.max(num / den) <= value * (1 + 1e-12)
    # the phase-aligned point and the phases of V's top eigenvector as well
    top = np.linalg.eigh(solved[name][0].V)[1][:, -1]
    a_phase = np.exp(1j * np.angle(A[:, np.argmax(np.real(np.diag(A)))]))
    for v in (np.exp(1j * np.angle(top)), a_phase):
        assert ratio(A, B, noise, np.outer(v, v.conj())) <= value * (1 + 1e-12)


@pytest.mark.parametrize("scale", [1e-12, 1e6])
def test_scaling_invariance(scale):
    rng = np.random.default_rng(3)
    for A, B, noise in (rayleigh_instance(16, rng), los_instance(25, rng)):
        ref = solve_p25_ipm(A, B, noise)
        scaled = solve_p25_ipm(A * scale, B * scale, noise * scale)
        assert scaled.status == "optimal"
        assert scaled.value == pytest.approx(ref.value, rel=IPM_REL)
        assert scaled.k * scale == pytest.approx(ref.k, rel=1e-6)


def test_no_jamming_closed_form():
    """B = 0: value = max |sum a_i s_i|^2 / noise = (sum |a_i|)^2 / noise, V = s s^H."""
    rng = np.random.default_rng(11)
    for n in (2, 6, 30, 65):
        a = rng.standard_normal(n) + 1j * rng.standard_normal(n)
        noise = 10.0 ** rng.uniform(-3, 3)
        res = solve_p25_ipm(np.outer(a.conj(), a), np.zeros((n, n)), noise)
        assert res.status == "optimal"
        assert res.value == pytest.approx(np.sum(np.abs(a)) ** 2 / noise, rel=IPM_REL)
        s = np.exp(-1j * np.angle(a))
        assert np.linalg.norm(res.V - np.outer(s, s.conj())) <= 1e-3 * n


def test_two_elements_brute_force():
    """n = 2: the SDR is tight (linear-fractional in V_12 over the unit disk), so its value is
    the maximum over one phase difference, found by a dense grid and golden-section refinement."""
    rng = np.random.default_rng(5)
    for _ in range(5):
        a = rng.standard_normal(2) + 1j * rng.standard_normal(2)
        b = rng.standard_normal((3, 2)) + 1j * rng.standard_normal((3, 2))
        A = np.outer(a.conj(), a)
        B = b.conj().T @ b
        noise = 0.3

        def f(theta):
            s = np.stack([np.ones_like(theta), np.exp(1j * theta)], axis=-1)
            num = np.real(np.einsum("...i,ij,...j->...", s.conj(), A, s))
            return num / (np.real(np.einsum("...i,ij,...j->...", s.conj(), B, s)) + noise)

        grid = np.linspace(0, 2 * np.pi, 20001)
        th = grid[np.argmax(f(grid))]
        lo, hi = th - 2e-3, th + 2e-3
        g = (np.sqrt(5) - 1) / 2
        for _ in range(80):
            m1, m2 = hi - g * (hi - lo), lo + g * (hi - lo)
            lo, hi = (m1, hi) if f(np.array(m1)) < f(np.array(m2)) else (lo, m2)
        best = float(f(np.array(0.5 * (lo + hi))))
        res = solve_p25_ipm(A, B, noise)
        assert res.status == "optimal"
        assert res.value == pytest.approx(best, rel=IPM_REL)


def test_ritz_and_eigen_step_rules_agree():
    """n = 65 uses the Krylov step estimate; the full-eigendecomposition rule gives the same."""
    rng = np.random.default_rng(8)
    for A, B, noise in (rayleigh_instance(64, rng), los_instance(64, rng)):
        (r_ritz,), _ = solve_p25_ipm_certified(A, B, noise, step_rule="ritz")
        (r_eig,), _ = solve_p25_ipm_certified(A, B, noise, step_rule="eig")
        assert r_ritz.status == r_eig.status == "optimal"
        assert r_ritz.value == pytest.approx(r_eig.value, rel=IPM_REL)
        assert r_ritz.duality_gap <= 10 * TOL


def test_batch_equals_single_and_is_deterministic():
    rng = np.random.default_rng(9)
    cases = [rayleigh_instance(36, rng) for _ in range(2)]
    cases += [los_instance(36, rng) for _ in range(2)]
    A = np.stack([c[0] for c in cases])
    B = np.stack([c[1] for c in cases])
    noise = np.array([c[2] for c in cases])
    batch = solve_p25_ipm_batch(A, B, noise)
    again = solve_p25_ipm_batch(A, B, noise)
    for i, (Ai, Bi, ni) in enumerate(cases):
        single = solve_p25_ipm(Ai, Bi, ni)
        assert batch[i].status == single.status == "optimal"
        assert batch[i].value == pytest.approx(single.value, rel=IPM_REL)
        assert again[i].value == batch[i].value
        np.testing.assert_array_equal(again[i].V, batch[i].V)


def test_certificate_repair_makes_dual_feasible():
    """An infeasible dual point is shifted into feasibility (the repair path of the wrapper)."""
    rng = np.random.default_rng(12)
    A, B, noise = rayleigh_instance(8, rng)
    d = np.real(np.trace(B)) + noise
    A, B, sig = A / d, B / d, noise / d
    t, u, repaired = _certificate(0.5, np.zeros(A.shape[0]), A, B, sig)
    assert repaired
    assert np.linalg.eigvalsh(t * B + np.diag(u) - A)[0] >= 0.0
    assert sig * t - u.sum() >= 0.0


def test_rejects_bad_input():
    A = np.eye(3)
    with pytest.raises(ValueError):
        solve_p25_ipm(A, np.eye(3), 0.0)
    with pytest.raises(ValueError):
        solve_p25_ipm(A, np.eye(4), 1.0)
    with pytest.raises(ValueError):
        solve_p25_ipm(A, np.full((3, 3), np.nan), 1.0)


def test_regimes_all_certified_optimal():
    """Noise from negligible to dominant, weak jamming, signal-free elements, many jammer
    samples, n = 17..65 (both step rules' ranges): every slot ends certified optimal."""
    rng = np.random.default_rng(13)
    cases = []
    for L in (16, 36, 64):
        cases.append(los_instance(L, rng, T=100))
        A, B, noise = los_instance(L, rng)
        cases.append((A, B, noise * 1e3))
        cases.append(rayleigh_instance(L, rng, noise=1e-4))
        A, B, noise = rayleigh_instance(L, rng)
        cases.append((A, B * 1e-6, noise))
        A, B, noise = rayleigh_instance(L, rng)
        dead = rng.random(L + 1) < 0.3
        A = A.copy()
        A[dead, :] = 0.0
        A[:, dead] = 0.0
        cases.append((A, B, noise))
    for A, B, noise in cases:
        (res,), (cert,) = solve_p25_ipm_certified(A, B, noise)
        assert res.status == "optimal"
        assert res.duality_gap <= 10 * TOL
        assert cert.primal_value <= res.value * (1 + 1e-12)


def test_benchmark_smoke():
    """benchmarks.bench_p2.run on one tiny L: every solver present, same values to solver accuracy."""
    df = run(Ls=(4,), n_slots=1, repeats=1)
    assert {"clarabel", "scs", "ipm", "ipm_batch"} <= set(df.solver)
    assert (df[df.solver.str.startswith("ipm")].statuses == "optimal").all()
    assert (df[df.solver != "bcd"].max_rel_diff_vs_ipm < 1e-5).all()
    table = summary_table(df)
    assert (table["speedup_ipm"] > 0).all()


def test_certificate_repair_by_raising_t_is_tight():
    """Near the optimum Z is singular: a dual point with t slightly too small is repaired by
    raising t, not by the uniform shift of u (which would cost n * deficit / noise)."""
    rng = np.random.default_rng(14)
    A, B, noise = los_instance(16, rng)
    (res,), (cert,) = solve_p25_ipm_certified(A, B, noise)
    t_bad = cert.t * (1 - 1e-6)
    Z_bad = t_bad * B + np.diag(cert.u) - A
    assert np.linalg.eigvalsh(Z_bad)[0] < 0
    t, u, repaired = _certificate(t_bad, cert.u, A, B, noise)
    assert repaired
    np.testing.assert_array_equal(u, cert.u)  # the t-repair was chosen
    assert np.linalg.eigvalsh(t * B + np.diag(u) - A)[0] >= 0.0
    assert noise * t - u.sum() >= 0.0
    assert t_bad < t <= cert.t * (1 + 1e-6)


def test_jamming_floor_bounds_every_unit_diagonal_v():
    """tr B - sum_{i != j} |B_ij| <= tr(B V) for V >= 0, diag(V) = 1; positive in line of sight."""
    rng = np.random.default_rng(15)
    A, B, noise = los_instance(16, rng)
    floor = _jamming_floor(B[None])[0]
    assert floor > 0.5 * np.real(B[-1, -1])  # the direct jammer path dominates
    n = B.shape[0]
    for _ in range(200):
        G = rng.standard_normal((n, 3)) + 1j * rng.standard_normal((n, 3))
        G /= np.linalg.norm(G, axis=1, keepdims=True)  # rows of unit norm: V = G G^H
        assert np.real(np.trace(B @ G @ G.conj().T)) >= floor * (1 - 1e-12)
    _, B_ray, _ = rayleigh_instance(16, rng, T=20)
    assert _jamming_floor(B_ray[None])[0] == 0.0
