"""Clarabel through cvxpy, with a constraint formatting whose cost is linear in the problem size.

A DPP problem compiles to a parameter-to-data tensor A of shape (m (n+1), p+1): m cone rows, n
variables, p parameter entries (the last column is the constant). Before a solve, cvxpy's
``ConicSolver.format_constraints`` reorders the cone rows into the solver's layout (the entries of
each second-order cone interleaved, the zero cone negated) by one sparse product
R @ A.reshape(m, (n+1)(p+1)). scipy's sparse product keeps work arrays as long as the number of
columns, (n+1)(p+1); when both the variables and the parameters grow with N (P3.4: about 25 N of
each) that is O(N^2) memory and time for a tensor with O(N) non-zeros (the measured cost:
docs/algorithm2.md, "Measured costs").

R is a signed permutation (one entry +-1 per column: identity for the linear and semidefinite cones,
-1 for the zero cone, a row interleaving for the other cones), so R applied to A only moves each
non-zero of A to another row and perhaps flips its sign: O(nnz(A)). :class:`LinearFormatClarabel`
gets R from cvxpy's own ``format_constraints`` run on an m x m identity (so no cone layout is
re-implemented here), then applies it to A's entries, in the order cvxpy's product emits them, so
the solver receives the same arrays as through ``cp.CLARABEL`` (tests/solvers/test_conic.py). A
restructuring that is not a signed permutation (no cone cvxpy has today) falls back to cvxpy's
product.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from cvxpy.reductions.dcp2cone.cone_matrix_stuffing import ParamConeProg
from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import CLARABEL


@dataclass(frozen=True)
class _NoVariables:
    """Stands in for the problem's variable vector when only the row restructuring is wanted."""

    size: int = 0


def restructuring_matrix(problem: ParamConeProg, exp_cone_order) -> sp.csc_array:
    """R (m', m) with which cvxpy's ``format_constraints`` reorders the m cone rows of ``problem``:
    cvxpy's own method applied to the m x m identity in place of the data tensor."""
    m = problem.A.shape[0] // (problem.x.size + 1)
    probe = copy.copy(problem)
    probe.A = sp.identity(m, format="csc")
    probe.x = _NoVariables()
    return sp.csc_array(CLARABEL.format_constraints(probe, exp_cone_order).A)


def restructure_tensor(A, R: sp.csc_array, n_var: int):
    """The tensor cvxpy's format_constraints forms, R applied to the rows of each variable block of
    A (m (n+1), p+1), for a signed permutation R (m', m); None when R is not one.

    The entries come out as cvxpy's sparse product emits them: by restructured cone row, then by
    the reshaped column j + (n+1) c (variable j, parameter column c) ascending, which keeps the
    order of any entries that are later summed.
    """
    if np.any(np.diff(R.indptr) != 1) or np.unique(R.indices).size != R.shape[1]:
        return None                                     # not one entry per column and per row
    m_new, m = R.shape
    A = sp.coo_array(A)
    j, i = np.divmod(A.row.astype(np.int64), m)        # tensor row = cone row i + m * variable column j
    row = R.indices[R.indptr[i]].astype(np.int64)       # the one entry of R's column i
    data = A.data * R.data[R.indptr[i]]
    wide_col = j + np.int64(n_var + 1) * A.col.astype(np.int64)
    keep = data != 0
    order = np.lexsort((wide_col[keep], row[keep]))
    row, wide_col, data = row[keep][order], wide_col[keep][order], data[keep][order]
    col, block = np.divmod(wide_col, n_var + 1)
    return sp.coo_array((data, (row + np.int64(m_new) * block, col)), shape=(m_new * (n_var + 1), A.shape[1]))


class LinearFormatClarabel(CLARABEL):
    """cvxpy's Clarabel interface with :func:`restructure_tensor` in place of the O(N^2) product."""

    def name(self):
        return "CLARABEL_LINEAR_FORMAT"

    @classmethod
    def format_constraints(cls, problem, exp_cone_order):
        A = restructure_tensor(problem.A, restructuring_matrix(problem, exp_cone_order), problem.x.size)
        if A is None:
            return super().format_constraints(problem, exp_cone_order)
        return ParamConeProg(problem.q, problem.x, A, problem.variables, problem.var_id_to_col, problem.constraints,
                             problem.parameters, problem.param_id_to_col, P=problem.P, formatted=True,
                             lower_bounds=problem.lower_bounds, upper_bounds=problem.upper_bounds,
                             lb_tensor=problem.lb_tensor, ub_tensor=problem.ub_tensor, dir_cones=problem.dir_cones)


#: one instance serves every solve (it holds no state)
CLARABEL_LINEAR_FORMAT = LinearFormatClarabel()
