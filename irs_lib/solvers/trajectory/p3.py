"""The trajectory sub-problem (P3): successive convex approximation with the S-procedure.

For fixed powers p (N,) and IRS phases theta (N, L) the paper's P3 maximises the average rate over
the trajectory Q. As the paper does, every channel phase is frozen at a previous trajectory q0 and
only the distances stay variable (the "frozen-phase model", :class:`FrozenModel`):

    signal amplitude    c1[n] / d_gu(q[n]) + c2[n] / d_ru(q[n]),   exact at q0,
    g0_frozen[n]      = z^T M_g z,   z = (1/d_gu, 1/d_ru),   M_g = Re([c1 c2]^H [c1 c2])   (P3.1 C1)
    jamming, D_m = 0:   g_m = z_m^T M_m z_m,  z_m = (1/d_mu, 1/d_ru), the jammer at its centre  (P3.1 C2)
    jamming, D_m > 0:   g_m = (sqrt(rho) / d_mu,min(q) + b4[n] / d_ru(q))^2                 (constructive)
    R_frozen(q)       = (1/N) sum_n log2(1 + p[n] g0_frozen / (p_m g_m + sigma^2)).

With the relative phase of the direct and reflected jamming unknown inside the uncertainty ball the
jamming term is bounded by the constructive sum of its amplitudes (triangle inequality); d_mu,min is
the distance to the closest point of the ball, handled by the S-procedure of eq. (15)-(16).

One SCA step solves the convex problem (P3.4) built at an expansion point q0 (all lengths in units
of ``LENGTH_UNIT_M``, every slack normalised by its value at q0 so the solver sees numbers near 1):

objective (P3.2)  (1/N) sum_n R0 + zeta1 (S - S0) + zeta2 (G - G0), the tangent of log2(1 + 1/(S G))
    (jointly convex for S, G > 0, so the tangent is a global lower bound), with S = S0 s,
    G = G0 g: (1/N) sum_n R0[n] - kappa[n] (s - 1) - kappa[n] (g - 1), kappa = log2(e) gamma/(1+gamma),
    gamma = 1/(S0 G0) the SINR at q0 (:func:`rate_tangent` gives R0, zeta1, zeta2).
C1 (signal)  1/s <= sum_i w_i t_i - 1, from z^T M_g z >= 2 (M_g z0).z - z0^T M_g z0 (tangent of a
    convex quadratic) = g0(q0) (sum_i w_i z_i / z0_i - 1) (:func:`quadratic_tangent_weights`);
    z_i / z0_i is replaced by a LOWER slack tL <= d0/d where w_i >= 0 and by an UPPER slack
    tU >= d0/d where w_i < 0, so the right side stays a lower bound of the signal.
lower slack (eq. 18, xi_1, xi_2)  F(q)/F(q0) <= 3 - 2 tL: the tangent of tL^{-2} at 1
    (:func:`inv_square_tangent`); since t^{-2} >= 3 - 2t for t > 0 this gives tL <= d0 / d.
upper slack (eq. 18, xi_4, sign corrected)  tU^{-2} <= F~(q)/F(q0), F~ the tangent of the convex
    squared distance F at q0 (F~ <= F), so tU >= d0 / d.
C2, D_m > 0  (a t3 + b tU_ru)^2 + sigma^2/G0 <= g, with t3 >= dmin0 / d_mu,min: t3^{-2} <= d / dmin0^2
    and d <= ||q - q_m||^2 for every q_m in the ball, by the S-procedure (eq. 16): the 4x4 LMI
    [[(1+delta) I, q_c - q], [(q_c - q)^T, E~]] >= 0, delta >= 0, with E[n] replaced by its lower
    bound E~ (||q - q_c||^2 replaced by its tangent at q0), which only shrinks the feasible set.
C2, D_m = 0  the normalised form t^T Mt t, Mt = p_m diag(z0) M_m diag(z0) / G0:
    if Mt12 >= 0 it is <= tU^T Mt tU (upper slacks, convex since Mt is PSD), written as
    (r11 tU_mu + r12 tU_ru)^2 + (r22 tU_ru)^2 with Mt = R^T R;
    if Mt12 < 0 the squares take upper slacks and the cross term lower slacks tL >= 0:
    2 Mt12 u v <= 2 Mt12 tL_mu tL_ru <= -2 |Mt12| (tL_mu + tL_ru - 1 - (tL_mu - tL_ru)^2 / 4)
    (:func:`product_lower_bound`, the tangent of ((a+b)^2 - (a-b)^2)/4 in a+b at a+b = 2).
mobility (eq. 3-4)  q[0] = q_start, q[N] = q_end, ||q[n] - q[n-1]|| <= D_max, and optionally
    ||q[n] - q0[n]|| <= trust_region_m.

Every bound is tight at q0, so q0 with the slacks at their exact values is feasible and the
surrogate there equals R_frozen(q0); each SCA step therefore cannot lower R_frozen below the value
at its expansion point. A slot with p[n] = 0 (or a zero signal) has rate 0 for every q: its C1/C2
are made vacuous (s = g = 1 at the optimum) instead of the infeasible 1/S <= 0.
All slacks are kept in a box (``SLACK_MAX`` and friends) so the problem stays bounded; the box
contains the expansion point and restricts the step only where a distance would shrink tenfold or
a squared distance grow 23-fold (3-fold for the lower slacks of a negative cross term).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from functools import lru_cache

import cvxpy as cp
import numpy as np

from irs_lib.core.errors import ConfigError, SolverError
from irs_lib.core.geometry import distance_m
from irs_lib.model.channels import los_channel
from irs_lib.model.gains import received_amplitude
from irs_lib.model.rate import average_rate_bps_hz, slot_rates_bps_hz
from irs_lib.model.system import System

LENGTH_UNIT_M = 100.0        # the solver's length unit: positions and distances in units of 100 m
SLACK_MAX = 10.0             # upper slacks t = xi / xi0 <= 10 (a distance may not shrink tenfold per step)
LOWER_SLACK_MIN = -10.0      # lower slacks >= -10 (F(q) <= 23 F(q0)); 0 where a product needs tL >= 0
SINR_SLACK_MAX = 1.0e3       # s = S/S0 and g = G/G0 at most 1e3 (30 dB) per step
SPROCEDURE_FORMS = ("lmi", "soc")
_LOG2E = float(np.log2(np.e))


# ----------------------------------------------------------------------------------------------
# The frozen-phase model


@dataclass(frozen=True)
class FrozenModel:
    """Channel phases frozen at a trajectory q0; only distances vary (the model P3 stands for).

    Attributes
    ----------
    q0_m: (N+1, 3) trajectory the phases were frozen at, metres.
    c1: (N,) complex direct GN amplitude times d_gu(q0[n]) (metres, sqrt(rho)-scaled): h_gu d_gu.
    c2: (N,) complex reflected GN amplitude times d_ru(q0[n]) (zero without an IRS).
    M_g: (N, 2, 2) real PSD, Re([c1 c2]^H [c1 c2]), so g0_frozen = z^T M_g z, z = (1/d_gu, 1/d_ru).
    robust: True when D_m > 0 (constructive jamming bound), False for a known jammer position.
    has_irs: whether an IRS is present (without one every d_ru term is absent).
    M_m: (N, 2, 2) real PSD, the jamming analogue of M_g with the jammer at its centre (D_m = 0),
        z_m = (1/d_mu, 1/d_ru); its off-diagonal may be negative (destructive combination). None if robust.
    b4: (N,) >= 0, max over the design's jammer samples of |reflected jamming amplitude| times
        d_ru(q0[n]) (metres, sqrt(rho)-scaled); None unless robust.
    """

    q0_m: np.ndarray
    c1: np.ndarray
    c2: np.ndarray
    M_g: np.ndarray
    robust: bool
    has_irs: bool
    M_m: np.ndarray | None = None
    b4: np.ndarray | None = None

    @property
    def n_slots(self) -> int:
        return int(self.c1.shape[0])


def _check_trajectory(system: System, q_m, n_slots: int | None = None) -> np.ndarray:
    q = np.asarray(q_m, dtype=float)
    n = system.n_slots if n_slots is None else n_slots
    if q.shape != (n + 1, 3):
        raise ConfigError(f"trajectory must have shape (N+1, 3) = ({n + 1}, 3), got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ConfigError("trajectory has non-finite entries")
    return q


def _gram(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Re([a b]^H [a b]) per slot: a, b (N,) complex -> (N, 2, 2) real PSD."""
    c = np.stack([a, b], axis=-1)                                   # (N, 2)
    return np.real(np.conj(c)[:, :, None] * c[:, None, :])


def frozen_coefficients(system: System, q0_m, theta, jammer_samples_m=None) -> FrozenModel:
    """Freeze the phases of eq. (6)-(10) at the trajectory q0 (P3's "(j-1)th iteration" channels).

    Parameters
    ----------
    q0_m: (N+1, 3) metres; slot n (1..N) is at q0[n].
    theta: (N, L) IRS phases, radians (the convention of :mod:`irs_lib.model.gains`).
    jammer_samples_m: (T, 3) the design's sampled jammer positions; needed when D_m > 0, where
        b4[n] = max_t |reflected jamming amplitude of sample t at q0[n]| * d_ru(q0[n]).

    Returns the :class:`FrozenModel`; at q = q0 its gains equal :func:`irs_lib.model.gains.channel_gain`
    (jammer at the centre) exactly.
    """
    q0 = _check_trajectory(system, q0_m)
    uav = q0[1:]
    n = uav.shape[0]
    has_irs = system.n_elements > 0
    theta = np.asarray(theta, dtype=float)
    if theta.shape != (n, system.n_elements):
        raise ConfigError(f"theta must have shape (N, L) = ({n}, {system.n_elements}), got {theta.shape}")
    robust = system.jammer_radius_m > 0.0
    d_ru = distance_m(uav, system.irs_m) if has_irs else None

    def split(tx_m):
        """(direct amplitude * d_xu, reflected amplitude * d_ru) for one transmitter, each (N,)."""
        direct = los_channel(tx_m, uav, system.rho, system.wavelength_m)
        reflected = received_amplitude(system, uav, theta, tx_m) - direct
        return direct * distance_m(uav, tx_m), (reflected * d_ru if has_irs else np.zeros(n, complex))

    c1, c2 = split(system.gn_m)
    M_m = b4 = None
    if robust:
        if jammer_samples_m is None:
            raise ConfigError("D_m > 0: frozen_coefficients needs the design's jammer samples (T, 3)")
        samples = np.asarray(jammer_samples_m, dtype=float)
        if samples.ndim != 2 or samples.shape[1] != 3 or samples.shape[0] == 0:
            raise ConfigError(f"jammer_samples_m must have shape (T, 3), got {samples.shape}")
        if has_irs:
            total = received_amplitude(system, uav, theta, samples)                       # (N, T)
            direct = los_channel(samples[None, :, :], uav[:, None, :], system.rho, system.wavelength_m)
            b4 = np.max(np.abs(total - direct), axis=1) * d_ru
        else:
            b4 = np.zeros(n)
    else:
        cm1, cm2 = split(system.jammer_center_m)
        M_m = _gram(cm1, cm2)
    return FrozenModel(q0_m=q0, c1=c1, c2=c2, M_g=_gram(c1, c2), robust=robust, has_irs=has_irs, M_m=M_m, b4=b4)


def _inverse_distances(system: System, model: FrozenModel, uav: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """z = (1/d_gu, 1/d_ru) and z_m = (1/d_mu or 1/d_mu,min, 1/d_ru), each (N, 2), 1/m (0 for absent links)."""
    inv_ru = 1.0 / distance_m(uav, system.irs_m) if model.has_irs else np.zeros(uav.shape[0])
    inv_gu = 1.0 / distance_m(uav, system.gn_m)
    to_centre = distance_m(uav, system.jammer_center_m)
    inv_mu = 1.0 / (to_centre - system.jammer_radius_m) if model.robust else 1.0 / to_centre
    return np.stack([inv_gu, inv_ru], axis=-1), np.stack([inv_mu, inv_ru], axis=-1)


def frozen_gains(system: System, model: FrozenModel, q_m) -> tuple[np.ndarray, np.ndarray]:
    """Signal and jamming gains of the frozen-phase model at the trajectory q (N+1, 3): two (N,) arrays.

    g0 = z^T M_g z; g_m = z_m^T M_m z_m (D_m = 0) or (sqrt(rho)/d_mu,min + b4/d_ru)^2 (D_m > 0), with
    d_mu,min = ||q - q_c|| - D_m the distance to the closest point of the uncertainty ball.
    """
    q = _check_trajectory(system, q_m, model.n_slots)
    z, z_m = _inverse_distances(system, model, q[1:])
    g0 = np.einsum("ni,nij,nj->n", z, model.M_g, z)
    if model.robust:
        gm = (np.sqrt(system.rho) * z_m[:, 0] + model.b4 * z_m[:, 1]) ** 2
    else:
        gm = np.einsum("ni,nij,nj->n", z_m, model.M_m, z_m)
    return g0, gm


def frozen_rate_bps_hz(system: System, model: FrozenModel, q_m, p_w) -> float:
    """R_frozen(q) = (1/N) sum_n log2(1 + p[n] g0 / (p_m g_m + sigma^2)), exact (no surrogate), bit/s/Hz.

    q_m: (N+1, 3) metres; p_w: (N,) watts, used at q[1..N].
    """
    g0, gm = frozen_gains(system, model, q_m)
    rates = slot_rates_bps_hz(np.asarray(p_w, dtype=float), g0, gm, system.jammer_power_w, system.noise_w)
    return float(average_rate_bps_hz(rates))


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
    if model.robust:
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
        r11=r11, r12=r12, r22=r22, mneg=mneg, obj_const=obj_const, obj_kappa=kappa,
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
    if exp.robust:
        jam = exp.jam
        e_corner = jam.f0_h2 * jam.tangent_ratio(xy)
        dist = np.sqrt(jam.ratio(xy) * jam.f0_h2)
        d_h = sprocedure_max_d_closed_form_h2(e_corner, dist, exp.radius_h) / exp.dist_scale
        ok &= d_h > 0
        t3 = 1.0 / np.sqrt(np.where(d_h > 0, d_h, 1.0))
        ok &= t3 <= SLACK_MAX
        amp = exp.jam_a * t3 + (exp.jam_b * upper["irs"] if exp.has_irs else 0.0)
        g = exp.jam_noise + amp**2
    else:
        g = exp.jam_noise + (exp.r11 * upper["jam"] + (exp.r12 * upper["irs"] if exp.has_irs else 0.0)) ** 2
        if exp.has_irs:
            g = g + (exp.r22 * upper["irs"]) ** 2 - 2.0 * exp.mneg * product_lower_bound(lower["jam"], lower["irs"])
    ok &= (s <= SINR_SLACK_MAX) & (g <= SINR_SLACK_MAX)
    if not np.all(ok):
        return float("-inf")
    return float(np.mean(exp.obj_const - exp.obj_kappa * (s + g)))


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
    """Solve with Clarabel; returns the number of retries used. Raises SolverError("P3", status) unless optimal."""
    status = "not_run"
    for attempt, options in enumerate(CLARABEL_ATTEMPTS):
        try:
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", message=".*dimension greater than 2.*")
                warnings.filterwarnings("ignore", message="Solution may be inaccurate.*")
                problem.solve(solver=cp.CLARABEL, canon_backend=cp.SCIPY_CANON_BACKEND, **options)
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

    def __init__(self, n_slots: int, robust: bool, has_irs: bool, trust_region: bool, sprocedure: str = "lmi"):
        if sprocedure not in SPROCEDURE_FORMS:
            raise ConfigError(f"S-procedure form must be one of {SPROCEDURE_FORMS}, got {sprocedure!r}")
        n = int(n_slots)
        self.key = (n, robust, has_irs, trust_region, sprocedure)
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

        if robust:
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
        if exp.robust:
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


@lru_cache(maxsize=32)
def p3_problem(n_slots: int, robust: bool, has_irs: bool, trust_region: bool, sprocedure: str = "lmi") -> P3Problem:
    """The cached :class:`P3Problem` of one (N, case): built on the first call, reused afterwards."""
    return P3Problem(n_slots, robust, has_irs, trust_region, sprocedure)


# ----------------------------------------------------------------------------------------------
# The SCA loop


@dataclass(frozen=True)
class P3Result:
    """Outcome of :func:`solve_p3`.

    q: (N+1, 3) trajectory, metres. surrogate_bps_hz: the (P3.4) objective (:func:`surrogate_bps_hz`)
    at each step's solution, one entry per SCA step, non-decreasing. frozen_rate_bps_hz: R_frozen at q.
    status: the last solver status. solve_time_s: wall time of all steps (building the problem
    included when this call built it). iterations: SCA steps taken. solver_objective_bps_hz: the
    solver's own objective value at each step (agrees with surrogate_bps_hz to solver tolerance).
    expansion_rates_bps_hz: R_frozen at each step's expansion point, so that
    expansion_rates[k] <= surrogate[k] (to solver tolerance) <= expansion_rates[k+1] (exactly).
    """

    q: np.ndarray
    surrogate_bps_hz: list
    frozen_rate_bps_hz: float
    status: str
    solve_time_s: float
    iterations: int
    solver_objective_bps_hz: list
    expansion_rates_bps_hz: list


def solve_p3(system: System, q0, p_w, model: FrozenModel, *, trust_region_m: float | None = None,
             max_sca_iterations: int = 3, sprocedure: str = "lmi", tol_bps_hz: float = 1e-6) -> P3Result:
    """Sub-problem (P3) by SCA: solve (P3.4) at q0, re-expand at its solution, repeat.

    Parameters
    ----------
    q0: (N+1, 3) feasible starting trajectory (metres), the first expansion point.
    p_w: (N,) powers (W), fixed. model: the :class:`FrozenModel` (phases frozen, e.g. at q0).
    trust_region_m: optional ||q[n] - q_exp[n]|| <= trust_region_m per step (None: the paper's form).
    max_sca_iterations: at most this many SCA steps; stops earlier when the surrogate gains
        less than tol_bps_hz over the previous step's R_frozen.
    sprocedure: 'lmi' (eq. 16) or 'soc' (its Schur complement, same feasible set).

    Each step's surrogate at its solution is >= R_frozen at its expansion point (up to the solver's
    tolerance) and <= R_frozen at the solution. Raises SolverError("P3", status) on any status other
    than optimal.
    """
    if max_sca_iterations < 1:
        raise ConfigError(f"max_sca_iterations must be >= 1, got {max_sca_iterations}")
    if trust_region_m is not None and not (np.isfinite(trust_region_m) and trust_region_m > 0):
        raise ConfigError(f"trust_region_m must be None or > 0, got {trust_region_m}")
    q = _check_trajectory(system, q0, model.n_slots)
    start = time.perf_counter()
    problem = p3_problem(model.n_slots, model.robust, model.has_irs, trust_region_m is not None, sprocedure)
    surrogates, objectives, expansion_rates = [], [], []
    rate = frozen_rate_bps_hz(system, model, q, p_w)
    status = "not_run"
    for _ in range(max_sca_iterations):
        exp = expand(system, model, q, p_w)
        q, objective = problem.solve(system, exp, trust_region_m)
        status = str(problem.problem.status)
        expansion_rates.append(rate)
        surrogates.append(surrogate_bps_hz(exp, q))
        objectives.append(objective)
        rate = frozen_rate_bps_hz(system, model, q, p_w)
        if surrogates[-1] - expansion_rates[-1] <= tol_bps_hz:
            break
    return P3Result(q=q, surrogate_bps_hz=surrogates, frozen_rate_bps_hz=rate, status=status,
                    solve_time_s=time.perf_counter() - start, iterations=len(surrogates),
                    solver_objective_bps_hz=objectives, expansion_rates_bps_hz=expansion_rates)
