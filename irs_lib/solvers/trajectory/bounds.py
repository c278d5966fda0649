"""First-order bounds of P3 (each a bound, tight at its expansion point) and the expansion one SCA
step needs (:func:`expand`): every number of P3.4 at an expansion point q0."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irs_lib.core.errors import ConfigError
from irs_lib.model.system import System
from irs_lib.solvers.trajectory.frozen import (
    FrozenModel,
    _check_trajectory,
    _inverse_distances,
    frozen_gains,
    several_inverse_distances,
)

LENGTH_UNIT_M = 100.0        # the solver's length unit: positions and distances in units of 100 m
SLACK_MAX = 10.0             # upper slacks t = xi / xi0 <= 10 (a distance may not shrink tenfold per step)
LOWER_SLACK_MIN = -10.0      # lower slacks >= -10 (F(q) <= 23 F(q0)); 0 where a product needs tL >= 0
SINR_SLACK_MAX = 1.0e3       # s = S/S0 and g = G/G0 at most 1e3 (30 dB) per step
_LOG2E = float(np.log2(np.e))


# ----------------------------------------------------------------------------------------------
# First-order bounds (each is a bound and tight at its expansion point; see tests/test_trajectory.py)


def rate_tangent(S0, G0):
    """Tangent of f(S, G) = log2(1 + 1/(S G)) at (S0, G0) > 0 (P3.2): returns (f0, zeta1, zeta2).

    f(S, G) >= f0 + zeta1 (S - S0) + zeta2 (G - G0) for all S, G > 0 (f is jointly convex), with the
    corrected coefficients zeta1 = -log2(e) / (S0 + S0^2 G0), zeta2 = -log2(e) / (G0 + G0^2 S0)
    (the paper prints -log2(e / (...))). Arrays broadcast.
    """
    S0 = np.asarray(S0, dtype=float)
    G0 = np.asarray(G0, dtype=float)
    f0 = np.log2(1.0 + 1.0 / (S0 * G0))
    return f0, -_LOG2E / (S0 + S0**2 * G0), -_LOG2E / (G0 + G0**2 * S0)


def inv_square_tangent(t):
    """Tangent of t^{-2} at t = 1, i.e. 3 - 2 t (normalised slack t = xi / xi0; eq. 18's xi~_1, xi~_2).

    t^{-2} >= 3 - 2 t for every t > 0 (convexity); works on numpy arrays and cvxpy expressions.
    """
    return 3.0 - 2.0 * t


def product_lower_bound(a, b):
    """Concave lower bound of a b, tight at a = b = 1: a + b - 1 - (a - b)^2 / 4.

    a b = ((a+b)^2 - (a-b)^2)/4 and (a+b)^2 >= 4 (a+b) - 4 (tangent at a+b = 2), so
    a b - bound = ((a+b)/2 - 1)^2 >= 0. Works on numpy arrays and cvxpy expressions.
    """
    return a + b - 1.0 - (a - b) ** 2 / 4.0


def quadratic_tangent_weights(M, z0) -> np.ndarray:
    """Weights w of the tangent of the convex quadratic z^T M z at z0 (C1.2), normalised by z0.

    M: (N, K, K) PSD; z0: (N, K) > 0. With g00 = z0^T M z0 > 0 and t = z / z0 (elementwise),
    z^T M z >= 2 (M z0).z - g00 = g00 (sum_i w_i t_i - 1),  w_i = 2 (M z0)_i z0_i / g00,  sum_i w_i = 2.
    Returns w (N, K). Rows with g00 = 0 get w = 0.
    """
    M = np.asarray(M, dtype=float)
    z0 = np.asarray(z0, dtype=float)
    Mz = np.einsum("nij,nj->ni", M, z0)
    g00 = np.einsum("ni,ni->n", z0, Mz)
    safe = np.where(g00 > 0, g00, 1.0)
    return np.where((g00 > 0)[:, None], 2.0 * Mz * z0 / safe[:, None], 0.0)


@dataclass(frozen=True)
class DistanceTangent:
    """Squared distance F(q) = ||q - r||^2 (q at the UAV height, only x, y vary) expanded at q0, in L0 units.

    Attributes
    ----------
    node_h: (3,) the other end r / L0.
    f0_h2: (N,) F(q0[n]) / L0^2.
    coef_h: (N, 2) and offset: (N,) with F~(q) / F(q0) = offset + coef_h . q_xy / L0, F~ the tangent
        of F at q0 (F~ <= F, eq. 18's F~_2 corrected: the exact first-order expansion).
    height_h: UAV height / L0.
    """

    node_h: np.ndarray
    f0_h2: np.ndarray
    coef_h: np.ndarray
    offset: np.ndarray
    height_h: float

    @classmethod
    def at(cls, q0_xy_m: np.ndarray, node_m: np.ndarray, height_m: float) -> "DistanceTangent":
        """Expansion at the slot positions q0_xy_m (N, 2) metres towards node_m (3,) metres."""
        q0 = np.asarray(q0_xy_m, dtype=float) / LENGTH_UNIT_M
        r = np.asarray(node_m, dtype=float) / LENGTH_UNIT_M
        h = height_m / LENGTH_UNIT_M
        diff = q0 - r[:2]
        f0 = np.einsum("nk,nk->n", diff, diff) + (h - r[2]) ** 2
        coef = 2.0 * diff / f0[:, None]
        offset = 1.0 - np.einsum("nk,nk->n", coef, q0)
        return cls(node_h=r, f0_h2=f0, coef_h=coef, offset=offset, height_h=h)

    def ratio(self, q_xy_m: np.ndarray) -> np.ndarray:
        """F(q) / F(q0), (N,) for q_xy_m (N, 2) metres."""
        diff = np.asarray(q_xy_m, dtype=float) / LENGTH_UNIT_M - self.node_h[:2]
        return (np.einsum("nk,nk->n", diff, diff) + (self.height_h - self.node_h[2]) ** 2) / self.f0_h2

    def tangent_ratio(self, q_xy_m: np.ndarray) -> np.ndarray:
        """F~(q) / F(q0) <= F(q) / F(q0), (N,), equal at q0."""
        return self.offset + np.einsum("nk,nk->n", self.coef_h, np.asarray(q_xy_m, dtype=float) / LENGTH_UNIT_M)


# ----------------------------------------------------------------------------------------------
# The expansion: every number one SCA step needs


@dataclass(frozen=True)
class JammerBlock:
    """One jammer's part of C2 with several jammers (all (N,) unless noted): jam, the tangent of its centre's
    distance; a = sqrt(p_k rho / G0) / dmin0_k, b = sqrt(p_k / G0) b4_k / d_ru0; dist_scale = dmin0_k^2 / L0^2;
    radius_h = D_k / L0 (0: a known jammer, whose d is bounded by the tangent of ||q - c_k||^2, no S-procedure)."""

    jam: DistanceTangent
    a: np.ndarray
    b: np.ndarray
    dist_scale: np.ndarray
    radius_h: float


@dataclass(frozen=True)
class P3Expansion:
    """Data of (P3.4) at an expansion point q0 (all (N,) unless noted; dimensionless, L0 units).

    gn, irs, jam: :class:`DistanceTangent` of the GN, IRS (None without one) and jammer-centre distances.
    lower_min: dict node name -> (N,) lower bound of that node's lower slack.
    sig_wp, sig_wm: (N, K) positive and negative parts of the C1 weights (columns gn[, irs]).
    sig_offset: 1 for a slot with a signal (C1: 1/s <= w.t - 1), -1 for a silent slot (vacuous C1).
    jam_noise: sigma^2 / G0 (1 for a silent slot).
    jam_a, jam_b: robust C2 amplitudes sqrt(p_m rho / G0)/dmin0 and sqrt(p_m / G0) b4 / d_ru0.
    dist_scale: dmin0^2 / L0^2, so d = dist_scale * d_hat (L0^2) with d_hat = 1 at q0.
    radius_h: D_m / L0.
    r11, r12, r22, mneg: D_m = 0 C2: Mt = R^T R where Mt12 >= 0 (mneg = 0); R = diag(sqrt(Mt11),
        sqrt(Mt22)) and mneg = |Mt12| where Mt12 < 0.
    obj_const, obj_kappa: objective (1/N) sum (obj_const - obj_kappa (s + g)), obj_const = R0 + 2 kappa.
    jammers: several jammers only (empty for one): per jammer k a :class:`JammerBlock` (its own centre tangent,
        C2 amplitudes and S-procedure scale); C2 is then sum_k (a_k t3_k + b_k tU_ru)^2 + sigma^2/G0 <= g.
    """

    robust: bool
    has_irs: bool
    q0_xy_h: np.ndarray
    gn: DistanceTangent
    irs: DistanceTangent | None
    jam: DistanceTangent
    lower_min: dict
    sig_wp: np.ndarray
    sig_wm: np.ndarray
    sig_offset: np.ndarray
    jam_noise: np.ndarray
    jam_a: np.ndarray | None
    jam_b: np.ndarray | None
    dist_scale: np.ndarray | None
    radius_h: float
    r11: np.ndarray | None
    r12: np.ndarray | None
    r22: np.ndarray | None
    mneg: np.ndarray | None
    obj_const: np.ndarray
    obj_kappa: np.ndarray
    jammers: tuple = ()

    @property
    def n_slots(self) -> int:
        return int(self.obj_const.shape[0])

    def nodes(self) -> dict:
        """The distances that carry slacks: gn, irs (if any), jam (D_m = 0 only)."""
        out = {"gn": self.gn}
        if self.has_irs:
            out["irs"] = self.irs
        if not self.robust:
            out["jam"] = self.jam
        return out


def expand(system: System, model: FrozenModel, q_m, p_w) -> P3Expansion:
    """Coefficients of (P3.4) at the expansion point q (N+1, 3) metres for powers p (N,) watts."""
    q = _check_trajectory(system, q_m, model.n_slots)
    p = np.asarray(p_w, dtype=float)
    n = model.n_slots
    if p.shape != (n,) or np.any(p < 0) or not np.all(np.isfinite(p)):
        raise ConfigError(f"p_w must be a finite, non-negative (N,) = ({n},) array, got shape {p.shape}")
    uav = q[1:]
    xy = uav[:, :2]
    h = system.uav_height_m
    g0, gm = frozen_gains(system, model, q)
    G0 = system.jammer_power_w * gm + system.noise_w                         # W
    active = (p > 0) & (g0 > 0)
    S0 = 1.0 / np.where(active, p * g0, 1.0)                                 # placeholder 1 when silent
    f0, zeta1, _ = rate_tangent(S0, G0)
    kappa = np.where(active, -zeta1 * S0, 1.0)                               # = log2(e) gamma/(1+gamma)
    obj_const = np.where(active, f0 + 2.0 * kappa, 2.0)

    gn = DistanceTangent.at(xy, system.gn_m, h)
    irs = DistanceTangent.at(xy, system.irs_m, h) if model.has_irs else None
    jam = DistanceTangent.at(xy, system.jammer_center_m, h)
    z, z_m = _inverse_distances(system, model, uav)
    k = 2 if model.has_irs else 1
    w = quadratic_tangent_weights(model.M_g[:, :k, :k], z[:, :k])
    w = np.where(active[:, None], w, 0.0)
    lower_min = {name: np.full(n, LOWER_SLACK_MIN) for name in ("gn", "irs", "jam")}
    noise = np.where(active, system.noise_w / G0, 1.0)
    on = active.astype(float)
    amp = np.sqrt(system.jammer_power_w / G0) * on

    jam_a = jam_b = dist_scale = r11 = r12 = r22 = mneg = None
    blocks = ()
    if model.n_jammers > 1:
        inv_min = several_inverse_distances(system, model, uav)                        # (K, N)
        blocks = tuple(
            JammerBlock(jam=DistanceTangent.at(xy, c, h),
                        a=np.sqrt(p_k / G0) * on * np.sqrt(system.rho) * inv_min[k],
                        b=np.sqrt(p_k / G0) * on * model.b4[k] * z_m[:, 1],
                        dist_scale=(1.0 / (inv_min[k] * LENGTH_UNIT_M)) ** 2,
                        radius_h=float(r) / LENGTH_UNIT_M)
            for k, (c, r, p_k) in enumerate(zip(model.jammer_centers_m, model.jammer_radii_m, model.jammer_powers_w)))
        jam_a, jam_b, dist_scale = blocks[0].a, blocks[0].b, blocks[0].dist_scale
    elif model.robust:
        jam_a = amp * np.sqrt(system.rho) * z_m[:, 0]
        jam_b = amp * model.b4 * z_m[:, 1]
        dist_scale = (1.0 / (z_m[:, 0] * LENGTH_UNIT_M)) ** 2
    else:
        mt = model.M_m[:, :k, :k] * (amp[:, None, None] ** 2) * z_m[:, :k, None] * z_m[:, None, :k]
        r11 = np.sqrt(mt[:, 0, 0])
        if model.has_irs:
            cross = mt[:, 0, 1]
            pos = cross >= 0
            safe = np.where(r11 > 0, r11, 1.0)
            r12 = np.where(pos & (r11 > 0), cross / safe, 0.0)
            r22 = np.sqrt(np.maximum(np.where(pos, mt[:, 1, 1] - r12**2, mt[:, 1, 1]), 0.0))
            mneg = np.where(pos, 0.0, -cross)
            need = mneg > 0
            lower_min["jam"] = np.where(need, 0.0, LOWER_SLACK_MIN)
            lower_min["irs"] = np.where(need, 0.0, LOWER_SLACK_MIN)
    return P3Expansion(
        robust=model.robust, has_irs=model.has_irs, q0_xy_h=q[:, :2] / LENGTH_UNIT_M,
        gn=gn, irs=irs, jam=jam, lower_min=lower_min,
        sig_wp=np.maximum(w, 0.0), sig_wm=np.maximum(-w, 0.0), sig_offset=np.where(active, 1.0, -1.0),
        jam_noise=noise, jam_a=jam_a, jam_b=jam_b, dist_scale=dist_scale,
        radius_h=system.jammer_radius_m / LENGTH_UNIT_M,
        r11=r11, r12=r12, r22=r22, mneg=mneg, obj_const=obj_const, obj_kappa=kappa, jammers=blocks,
    )


def sprocedure_max_d_closed_form_h2(e_corner_h2, dist_h, radius_h):
    """Largest d (L0^2) allowed by the LMI of eq. (16) for a fixed UAV position, in closed form.

    The LMI holds iff E - ||w||^2 / (1 + delta) >= 0 (Schur complement) with E = e_corner - D^2 delta - d,
    w = q - q_c; the best delta >= 0 minimises D^2 delta + ||w||^2 / (1 + delta): 1 + delta = ||w|| / D
    when ||w|| >= D, giving d_max = e_corner - 2 D ||w|| + D^2 (= (||w|| - D)^2 if e_corner = ||w||^2),
    otherwise delta = 0 and d_max = e_corner - ||w||^2. All arguments (N,) or scalars, L0 units.
    """
    r = np.asarray(dist_h, dtype=float)
    penalty = np.where(r >= radius_h, 2.0 * radius_h * r - radius_h**2, r**2)
    return np.asarray(e_corner_h2, dtype=float) - penalty


def _robust_jamming_amplitude(jam, xy, radius_h, dist_scale, a, b, upper_irs):
    """One jammer's robust amplitude bound at the trajectory ``xy``: the S-procedure's largest squared distance
    (closed form) turned into the slack t3 = 1 / sqrt(d), then a t3 + b * (the IRS slack's upper value, where
    there is an IRS). Returns (amplitude (N,), feasible (N,) bool: d > 0 and t3 within SLACK_MAX)."""
    e_corner = jam.f0_h2 * jam.tangent_ratio(xy)
    dist = np.sqrt(jam.ratio(xy) * jam.f0_h2)
    d_h = sprocedure_max_d_closed_form_h2(e_corner, dist, radius_h) / dist_scale
    t3 = 1.0 / np.sqrt(np.where(d_h > 0, d_h, 1.0))
    feasible = (d_h > 0) & (t3 <= SLACK_MAX)
    return a * t3 + (b * upper_irs if upper_irs is not None else 0.0), feasible


def surrogate_bps_hz(exp: P3Expansion, q_m) -> float:
    """The (P3.4) objective at a trajectory q (N+1, 3) with every slack at its best value, bit/s/Hz.

    For fixed q each slack of (P3.4) is bounded on one side by a function of q and the objective is
    monotone in it (the lower slacks of a negative cross term stay in [0, 1.5], where the product bound
    increases in both), so the partial maximum over the slacks is explicit. Returns -inf when q lies
    outside the surrogate's domain (a slack outside its box). The mobility constraints are not checked.
    Lower bound of :func:`frozen_rate_bps_hz` for every q; equal to it at the expansion point.
    """
    q = np.asarray(q_m, dtype=float)
    xy = q[1:, :2]
    ok = np.ones(exp.n_slots, dtype=bool)
    lower, upper = {}, {}
    for name, node in exp.nodes().items():
        lower[name] = (3.0 - node.ratio(xy)) / 2.0                 # inverse of inv_square_tangent
        ok &= lower[name] >= exp.lower_min[name]
        tr = node.tangent_ratio(xy)
        ok &= tr > 0
        upper[name] = 1.0 / np.sqrt(np.where(tr > 0, tr, 1.0))
        ok &= upper[name] <= SLACK_MAX
    names = ["gn", "irs"] if exp.has_irs else ["gn"]
    lin = sum(exp.sig_wp[:, i] * lower[nm] - exp.sig_wm[:, i] * upper[nm] for i, nm in enumerate(names))
    lin = lin - exp.sig_offset
    ok &= lin > 0
    s = 1.0 / np.where(lin > 0, lin, 1.0)
    upper_irs = upper["irs"] if exp.has_irs else None
    if exp.jammers:
        g = exp.jam_noise.copy()
        for blk in exp.jammers:
            amp, feasible = _robust_jamming_amplitude(blk.jam, xy, blk.radius_h, blk.dist_scale, blk.a, blk.b,
                                                      upper_irs)
            ok &= feasible
            g = g + amp**2
    elif exp.robust:
        amp, feasible = _robust_jamming_amplitude(exp.jam, xy, exp.radius_h, exp.dist_scale, exp.jam_a, exp.jam_b,
                                                  upper_irs)
        ok &= feasible
        g = exp.jam_noise + amp**2
    else:
        g = exp.jam_noise + (exp.r11 * upper["jam"] + (exp.r12 * upper["irs"] if exp.has_irs else 0.0)) ** 2
        if exp.has_irs:
            g = g + (exp.r22 * upper["irs"]) ** 2 - 2.0 * exp.mneg * product_lower_bound(lower["jam"], lower["irs"])
    ok &= (s <= SINR_SLACK_MAX) & (g <= SINR_SLACK_MAX)
    if not np.all(ok):
        return float("-inf")
    return float(np.mean(exp.obj_const - exp.obj_kappa * (s + g)))
