"""The linear-cost constraint formatting of :mod:`irs_lib.solvers.conic` against cvxpy's own."""

import cvxpy as cp
import numpy as np
import pytest
import scipy.sparse as sp

from irs_lib.config.loading import load_params
from irs_lib.config.resolve import resolve
from irs_lib.design.initial_trajectory import initial_trajectory
from irs_lib.model.gains import aligned_phases, link_vectors
from irs_lib.model.jammer import design_samples
from irs_lib.solvers.conic import (
    CLARABEL_LINEAR_FORMAT,
    restructure_tensor,
    restructuring_matrix,
)
from irs_lib.solvers.trajectory.bounds import expand
from irs_lib.solvers.trajectory.frozen import frozen_coefficients
from irs_lib.solvers.trajectory.p34 import P3Problem


def _with_values(problem, seed=0):
    rng = np.random.default_rng(seed)
    for par in problem.parameters():
        par.value = np.abs(rng.normal(size=par.shape)) + 0.1 if par.shape else 1.0
    return problem


def _rows_in_order(tensor):
    """(row, col, data) of a COO tensor grouped by row, keeping each row's entry order."""
    t = tensor.tocoo()
    k = np.argsort(t.row, kind="stable")
    return t.row[k], t.col[k], t.data[k]


@pytest.mark.parametrize("case", [(True, True, True, "lmi"), (False, True, True, "lmi"), (True, False, False, "soc"),
                                  (False, False, True, "lmi")])
def test_solver_data_equal_cvxpy_clarabel(case):
    """The P3.4 problems (every case): the same solver arrays, bit for bit, as cvxpy's CLARABEL with
    its SCIPY backend (the formatting this replaces), and the same entries in each tensor row, in
    the same order (the order of any later sums)."""
    problem = _with_values(P3Problem(12, *case).problem)
    ref, _, _ = problem.get_problem_data(cp.CLARABEL, canon_backend=cp.SCIPY_CANON_BACKEND)
    new, _, _ = problem.get_problem_data(CLARABEL_LINEAR_FORMAT, canon_backend=cp.COO_CANON_BACKEND)
    for key in ("indptr", "indices", "data"):
        assert np.array_equal(getattr(ref["A"], key), getattr(new["A"], key))
    assert np.array_equal(ref["b"], new["b"]) and np.array_equal(ref["c"], new["c"])
    for a, b in zip(_rows_in_order(ref["param_prob"].A), _rows_in_order(new["param_prob"].A)):
        assert np.array_equal(a, b)


def test_restructuring_of_p3_is_a_signed_permutation():
    problem = _with_values(P3Problem(5, True, True, True, "lmi").problem)
    data, _, _ = problem.get_problem_data(CLARABEL_LINEAR_FORMAT, canon_backend=cp.COO_CANON_BACKEND)
    R = restructuring_matrix(data["param_prob"], [0, 1, 2])     # the cone layout depends only on the constraints
    assert R.shape[0] == R.shape[1]
    assert np.all(np.diff(R.indptr) == 1) and set(np.abs(R.data)) == {1.0}


def test_a_restructuring_that_is_not_a_signed_permutation_is_declined():
    R = sp.csc_array(np.array([[1.0, 1.0], [0.0, 1.0]]))
    A = sp.coo_array(np.ones((4, 3)))                             # 2 cone rows, 1 variable, 2 parameters + constant
    assert restructure_tensor(A, R, n_var=1) is None


def test_a_p3_step_is_unchanged():
    """One SCA step of the smoke profile through the replacement and through cvxpy's CLARABEL (SCIPY
    backend): the same status, objective and trajectory, bit for bit."""
    system = resolve(load_params("params/smoke.yaml"))
    q = initial_trajectory(system, "via_gn")
    theta = aligned_phases(link_vectors(system, q[1:], system.gn_m))
    model = frozen_coefficients(system, q, theta, design_samples(system, 20, 0))
    exp = expand(system, model, q, np.full(system.n_slots, system.p_avg_w))
    p3 = P3Problem(system.n_slots, model.robust, model.has_irs, True)
    p3.assign(system, exp, 20.0)
    results = []
    for solver, backend in ((cp.CLARABEL, cp.SCIPY_CANON_BACKEND), (CLARABEL_LINEAR_FORMAT, cp.COO_CANON_BACKEND)):
        p3.problem.solve(solver=solver, canon_backend=backend)
        results.append((p3.problem.status, p3.problem.value, p3.q.value.copy()))
    assert results[0][0] == cp.OPTIMAL and results[0][:2] == results[1][:2]
    assert np.array_equal(results[0][2], results[1][2])
