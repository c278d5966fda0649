"""The convex problem (P3.4) of one SCA step, with the S-procedure LMI of eq. (16): built once per
(N, case) with cvxpy Parameters and re-solved.

Compiled by cvxpy's COO backend and formatted for Clarabel by :mod:`irs_lib.solvers.conic`: with
Parameters of length N, the SCIPY backend's row selections (the LMI's stacking) and cvxpy's stock
cone formatting each cost O(N^2) time and memory; both are O(N) this way, with bit-identical
solver data.

What stays superlinear is Clarabel's own solve: it splits each 4x4 LMI into three 2x2 cones
(chordal decomposition), and its iterations then cost about N^1.7 (the factorisation is not the
cause, qdldl and faer take the same time). ``chordal_decomposition_enable=False`` solves the
undecomposed LMIs in time linear in N but moves the solutions by ~1e-7 (relative, the smoke
sweep's metrics), so the default is kept. Measured times: docs/algorithm2.md, "Measured costs".
"""

from __future__ import annotations

import warnings
from functools import lru_cache

import cvxpy as cp
import numpy as np

from irs_lib.core.errors import ConfigError, SolverError
from irs_lib.model.system import System
from irs_lib.solvers.conic import CLARABEL_LINEAR_FORMAT
from irs_lib.solvers.trajectory.bounds import (
    LENGTH_UNIT_M,
    SINR_SLACK_MAX,
    SLACK_MAX,
    P3Expansion,
    inv_square_tangent,
    product_lower_bound,
)

SPROCEDURE_FORMS = ("lmi", "soc")


# ----------------------------------------------------------------------------------------------
# The convex problem, built once per (N, case)


def sprocedure_constraints(wx, wy, wz, delta, e_lower, form: str = "lmi") -> list:
    """The S-procedure constraint of eq. (16) for each slot, batched: Theta[n] >= 0.

    Theta[n] = [[(1+delta) I_3, w], [w^T, E]] with w = q_c - q[n] (wx, wy, wz: (N,) expressions or
    arrays, L0 units), delta (N,) >= 0 and E (N,) (L0^2; E~ in P3.4). form 'lmi' is the paper's 4x4
    LMI (one batched PSD constraint); 'soc' is its Schur complement ||w||^2 <= (1 + delta) E, the
    rotated cone ||[2 w, 1 + delta - E]|| <= 1 + delta + E (equivalent because 1 + delta > 0).
    """
    n = delta.shape[0]
    one = 1.0 + delta
    wx, wy, wz = (cp.Constant(v) if isinstance(v, np.ndarray) else v for v in (wx, wy, wz))
    if form == "lmi":
        zero = cp.Constant(np.zeros(n))
        rows = [one, zero, zero, wx, zero, one, zero, wy, zero, zero, one, wz, wx, wy, wz, e_lower]
        theta = cp.reshape(cp.vstack(rows).T, (n, 4, 4), order="C")
        return [theta >> 0]
    if form == "soc":
        stacked = cp.vstack([2.0 * wx, 2.0 * wy, 2.0 * wz, one - e_lower])
        return [cp.SOC(one + e_lower, stacked, axis=0)]
    raise ConfigError(f"S-procedure form must be one of {SPROCEDURE_FORMS}, got {form!r}")


# Clarabel settings tried in turn: its defaults, then two settings that resolve the rare stalls
# ("AlmostSolved" one step short of the 1e-8 gap) seen on about 1 in 200 P3.4 instances. Only an
# OPTIMAL status is ever accepted.
CLARABEL_ATTEMPTS = ({}, {"equilibrate_max_iter": 50}, {"static_regularization_constant": 1e-9})


def _solve(problem: cp.Problem) -> int:
    """Solve with Clarabel (its cvxpy interface with the linear-cost formatting of
    :mod:`irs_lib.solvers.conic`); returns the number of retries used. Raises SolverError("P3", status) unless optimal.

    warm_start=False: cvxpy's default re-uses the previous Clarabel solver object (its update path),
    which changed results at 1e-12 and, through the accept/reject decisions, a design's numbers at
    1e-6 depending on which designs had run before in the same process. Every solve starts afresh."""
    status = "not_run"
    for attempt, options in enumerate(CLARABEL_ATTEMPTS):
        try:
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", message=".*dimension greater than 2.*")
                warnings.filterwarnings("ignore", message="Solution may be inaccurate.*")
                problem.solve(solver=CLARABEL_LINEAR_FORMAT, warm_start=False, canon_backend=cp.COO_CANON_BACKEND,
                              **options)
        except (cp.SolverError, ArithmeticError, ValueError) as exc:
            raise SolverError("P3", "solver_error", str(exc)) from exc
        status = str(problem.status)
        if status == cp.OPTIMAL:
            return attempt
        if status != cp.OPTIMAL_INACCURATE:
            break                       # infeasible or unbounded: another setting will not help
    raise SolverError("P3", status, f"after {attempt + 1} Clarabel attempt(s)")


def sprocedure_max_d_m2(uav_m, center_m, radius_m: float, form: str = "lmi") -> np.ndarray:
    """Maximise d subject to the S-procedure LMI alone, UAV positions fixed: (K, 3) -> (K,) m^2.

    The exact E[n] of eq. (16) is used (the tangent E~ at the point itself). For a UAV above the
    uncertainty ball the S-lemma is lossless and the answer is (||q - q_c|| - D_m)^2. Solved in L0
    units with d normalised by ||q - q_c||^2.
    """
    uav = np.asarray(uav_m, dtype=float) / LENGTH_UNIT_M
    c = np.asarray(center_m, dtype=float) / LENGTH_UNIT_M
    w = c - uav
    r2 = np.einsum("nk,nk->n", w, w)
    k = uav.shape[0]
    d_hat = cp.Variable(k)
    delta = cp.Variable(k, nonneg=True)
    e = r2 - (radius_m / LENGTH_UNIT_M) ** 2 * delta - cp.multiply(r2, d_hat)
    problem = cp.Problem(cp.Maximize(cp.sum(d_hat)), sprocedure_constraints(w[:, 0], w[:, 1], w[:, 2], delta, e, form))
    _solve(problem)
    return d_hat.value * r2 * LENGTH_UNIT_M**2


class P3Problem:
    """(P3.4) for N slots and one case, built once with cp.Parameter (DPP) and re-solved.

    Case: robust (D_m > 0, S-procedure) or not (D_m = 0, sign-split quadratic form), with or without
    an IRS, with or without a trust region, S-procedure form 'lmi' or 'soc'. Variables are in L0
    units (positions) or normalised (slacks); see the module docstring for every constraint. The
    solver maximises the sum over slots (coefficients near 1 per slot); :meth:`solve` returns the mean.
    """

    def __init__(self, n_slots: int, robust: bool, has_irs: bool, trust_region: bool, sprocedure: str = "lmi",
                 jammer_robust: tuple = ()):
        if sprocedure not in SPROCEDURE_FORMS:
            raise ConfigError(f"S-procedure form must be one of {SPROCEDURE_FORMS}, got {sprocedure!r}")
        n = int(n_slots)
        self.key = (n, robust, has_irs, trust_region, sprocedure) + ((tuple(jammer_robust),) if jammer_robust else ())
        self.jammer_robust = tuple(bool(r) for r in jammer_robust)    # several jammers: one C2 block each
        self.n_solves = 0
        self.n_retries = 0
        P = lambda shape=(), **kw: cp.Parameter(shape, **kw)  # noqa: E731
        self.q = cp.Variable((n + 1, 2), name="q_h")
        x = self.q[1:]
        self.par = {"start": P(2), "end": P(2), "dmax": P(nonneg=True)}
        cons = [self.q[0] == self.par["start"], self.q[n] == self.par["end"],
                cp.norm(self.q[1:] - self.q[:-1], 2, axis=1) <= self.par["dmax"]]
        if trust_region:
            self.par["tr_center"] = P((n, 2))
            self.par["tr_radius"] = P(nonneg=True)
            cons.append(cp.norm(x - self.par["tr_center"], 2, axis=1) <= self.par["tr_radius"])

        names = ["gn"] + (["irs"] if has_irs else []) + ([] if robust else ["jam"])
        self.lower, self.upper = {}, {}
        for name in names:
            pr = {"node": P(2), "dz2": P(nonneg=True), "f0": P(n, nonneg=True), "cx": P(n), "cy": P(n),
                  "off": P(n), "lmin": P(n)}
            self.par[name] = pr
            tl = cp.Variable(n, name=f"tl_{name}")
            tu = cp.Variable(n, name=f"tu_{name}")
            self.lower[name], self.upper[name] = tl, tu
            sq = cp.sum(cp.square(x - pr["node"]), axis=1) + pr["dz2"]             # F(q) / L0^2
            tangent = pr["off"] + cp.multiply(pr["cx"], x[:, 0]) + cp.multiply(pr["cy"], x[:, 1])
            cons += [sq <= cp.multiply(pr["f0"], inv_square_tangent(tl)), tl >= pr["lmin"],
                     cp.power(tu, -2) <= tangent, tu <= SLACK_MAX]

        self.s = cp.Variable(n, name="s")
        self.g = cp.Variable(n, name="g")
        sig_names = names[:2] if has_irs else names[:1]
        k = len(sig_names)
        self.par["wp"], self.par["wm"] = P((n, k), nonneg=True), P((n, k), nonneg=True)
        self.par["sig_off"], self.par["noise"] = P(n), P(n, nonneg=True)
        lin = sum(cp.multiply(self.par["wp"][:, i], self.lower[nm]) - cp.multiply(self.par["wm"][:, i], self.upper[nm])
                  for i, nm in enumerate(sig_names))
        cons += [cp.inv_pos(self.s) <= lin - self.par["sig_off"], self.s <= SINR_SLACK_MAX, self.g <= SINR_SLACK_MAX]

        if self.jammer_robust:
            self._several_jammers(n, x, has_irs, cons, sprocedure)
        elif robust:
            for key in ("a", "b", "dscale", "ex", "ey"):
                self.par[key] = P(n, nonneg=key in ("a", "b", "dscale"))
            self.par["eoff"] = P(n)
            self.par["center"], self.par["wz"], self.par["radius2"] = P(2), P(), P(nonneg=True)
            self.t3 = cp.Variable(n, name="t3")
            self.d = cp.Variable(n, name="d_hat")
            self.delta = cp.Variable(n, nonneg=True, name="delta")
            amp = cp.multiply(self.par["a"], self.t3)
            if has_irs:
                amp = amp + cp.multiply(self.par["b"], self.upper["irs"])
            e_lower = (self.par["eoff"] + cp.multiply(self.par["ex"], x[:, 0]) + cp.multiply(self.par["ey"], x[:, 1])
                       - self.par["radius2"] * self.delta - cp.multiply(self.par["dscale"], self.d))
            wz = self.par["wz"] * np.ones(n)
            cons += [self.par["noise"] + cp.square(amp) <= self.g, cp.power(self.t3, -2) <= self.d,
                     self.t3 <= SLACK_MAX]
            cons += sprocedure_constraints(self.par["center"][0] - x[:, 0], self.par["center"][1] - x[:, 1], wz,
                                           self.delta, e_lower, sprocedure)
        else:
            for key in ("r11", "r12", "r22", "mneg"):
                self.par[key] = P(n, nonneg=True)
            first = cp.multiply(self.par["r11"], self.upper["jam"])
            if has_irs:
                first = first + cp.multiply(self.par["r12"], self.upper["irs"])
            gm = cp.square(first)
            if has_irs:
                gm = gm + cp.square(cp.multiply(self.par["r22"], self.upper["irs"])) - 2.0 * cp.multiply(
                    self.par["mneg"], product_lower_bound(self.lower["jam"], self.lower["irs"]))
            cons.append(self.par["noise"] + gm <= self.g)

        self.par["const"], self.par["kappa"] = P(n), P(n, nonneg=True)
        # the sum over slots (not the mean): per-slot coefficients near 1 keep Clarabel's gap well scaled
        objective = cp.sum(self.par["const"]) - cp.sum(cp.multiply(self.par["kappa"], self.s + self.g))
        self.problem = cp.Problem(cp.Maximize(objective), cons)
        if not self.problem.is_dcp(dpp=True):
            raise RuntimeError("P3.4 is not DPP: a parameter enters non-affinely")

    def _several_jammers(self, n, x, has_irs, cons, sprocedure) -> None:
        """C2 with several jammers: sum_k (a_k t3_k + b_k tU_ru)^2 + sigma^2 / G0 <= g, each jammer with its own
        t3_k^{-2} <= d_k and its own S-procedure block (LMI of eq. 16 with its centre, radius, delta_k); a known
        jammer (radius 0) bounds d_k by the tangent of ||q - c_k||^2 instead (docs/p3_trajectory.md)."""
        P = lambda shape=(), **kw: cp.Parameter(shape, **kw)  # noqa: E731
        amps = []
        self.t3, self.d, self.delta = [], [], []
        self.par["jammers"] = []
        for k, robust_k in enumerate(self.jammer_robust):
            pr = {key: P(n, nonneg=key in ("a", "b", "dscale")) for key in ("a", "b", "dscale", "ex", "ey", "eoff")}
            pr["center"], pr["wz"], pr["radius2"] = P(2), P(), P(nonneg=True)
            self.par["jammers"].append(pr)
            t3 = cp.Variable(n, name=f"t3_{k}")
            d = cp.Variable(n, name=f"d_hat_{k}")
            amp = cp.multiply(pr["a"], t3)
            if has_irs:
                amp = amp + cp.multiply(pr["b"], self.upper["irs"])
            amps.append(amp)
            tangent = pr["eoff"] + cp.multiply(pr["ex"], x[:, 0]) + cp.multiply(pr["ey"], x[:, 1])
            cons += [cp.power(t3, -2) <= d, t3 <= SLACK_MAX]
            if robust_k:
                delta = cp.Variable(n, nonneg=True, name=f"delta_{k}")
                e_lower = tangent - pr["radius2"] * delta - cp.multiply(pr["dscale"], d)
                cons += sprocedure_constraints(pr["center"][0] - x[:, 0], pr["center"][1] - x[:, 1],
                                               pr["wz"] * np.ones(n), delta, e_lower, sprocedure)
                self.delta.append(delta)
            else:
                cons.append(cp.multiply(pr["dscale"], d) <= tangent)
                self.delta.append(None)
            self.t3.append(t3)
            self.d.append(d)
        cons.append(self.par["noise"] + sum(cp.square(a) for a in amps) <= self.g)

    def assign(self, system: System, exp: P3Expansion, trust_region_m: float | None) -> None:
        """Set every parameter from the expansion (and the system's endpoints and step limit)."""
        u = LENGTH_UNIT_M
        self.par["start"].value = system.q_start_m[:2] / u
        self.par["end"].value = system.q_end_m[:2] / u
        self.par["dmax"].value = system.d_max_m / u
        if "tr_center" in self.par:
            self.par["tr_center"].value = exp.q0_xy_h[1:]
            self.par["tr_radius"].value = float(trust_region_m) / u
        for name, node in exp.nodes().items():
            pr = self.par[name]
            pr["node"].value = node.node_h[:2]
            pr["dz2"].value = (node.height_h - node.node_h[2]) ** 2
            pr["f0"].value = node.f0_h2
            pr["cx"].value, pr["cy"].value = node.coef_h[:, 0], node.coef_h[:, 1]
            pr["off"].value = node.offset
            pr["lmin"].value = exp.lower_min[name]
        self.par["wp"].value, self.par["wm"].value = exp.sig_wp, exp.sig_wm
        self.par["sig_off"].value, self.par["noise"].value = exp.sig_offset, exp.jam_noise
        if self.jammer_robust:
            if len(exp.jammers) != len(self.jammer_robust):
                raise ConfigError(f"P3: the expansion has {len(exp.jammers)} jammers, the problem "
                                  f"{len(self.jammer_robust)}")
            for pr, blk in zip(self.par["jammers"], exp.jammers):
                jam = blk.jam
                pr["a"].value = blk.a
                pr["b"].value = blk.b if exp.has_irs else np.zeros(exp.n_slots)
                pr["dscale"].value = blk.dist_scale
                pr["ex"].value = jam.f0_h2 * jam.coef_h[:, 0]
                pr["ey"].value = jam.f0_h2 * jam.coef_h[:, 1]
                pr["eoff"].value = jam.f0_h2 * jam.offset
                pr["center"].value = jam.node_h[:2]
                pr["wz"].value = jam.node_h[2] - jam.height_h
                pr["radius2"].value = blk.radius_h**2
        elif exp.robust:
            jam = exp.jam
            self.par["a"].value = exp.jam_a
            self.par["b"].value = exp.jam_b if exp.has_irs else np.zeros(exp.n_slots)
            self.par["dscale"].value = exp.dist_scale
            self.par["ex"].value = jam.f0_h2 * jam.coef_h[:, 0]
            self.par["ey"].value = jam.f0_h2 * jam.coef_h[:, 1]
            self.par["eoff"].value = jam.f0_h2 * jam.offset
            self.par["center"].value = jam.node_h[:2]
            self.par["wz"].value = jam.node_h[2] - jam.height_h
            self.par["radius2"].value = exp.radius_h**2
        else:
            zeros = np.zeros(exp.n_slots)
            for key in ("r11", "r12", "r22", "mneg"):
                val = getattr(exp, key)
                self.par[key].value = zeros if val is None else val
        self.par["const"].value, self.par["kappa"].value = exp.obj_const, exp.obj_kappa

    def solve(self, system: System, exp: P3Expansion, trust_region_m: float | None = None) -> tuple[np.ndarray, float]:
        """One SCA step: returns (q (N+1, 3) metres, solver objective bit/s/Hz). Raises SolverError("P3", status)."""
        self.assign(system, exp, trust_region_m)
        self.n_retries += _solve(self.problem)
        self.n_solves += 1
        q = np.empty((self.key[0] + 1, 3))
        q[:, :2] = self.q.value * LENGTH_UNIT_M
        q[:, 2] = system.uav_height_m
        q[0], q[-1] = system.q_start_m, system.q_end_m
        return q, float(self.problem.value) / self.key[0]


@lru_cache(maxsize=4)      # a sweep alternates a few cases (schemes, K); more would hold memory for none
def p3_problem(n_slots: int, robust: bool, has_irs: bool, trust_region: bool, sprocedure: str = "lmi",
               jammer_robust: tuple = ()) -> P3Problem:
    """The cached :class:`P3Problem` of one (N, case): built on the first call, reused afterwards. jammer_robust:
    several jammers only, whether each has a radius (its S-procedure block) or is known."""
    return P3Problem(n_slots, robust, has_irs, trust_region, sprocedure, jammer_robust)
