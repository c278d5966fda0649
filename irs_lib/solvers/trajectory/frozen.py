"""The frozen-phase model of P3: channel phases frozen at a trajectory q0, distances variable.

The model's coefficients are the system's own link vectors at q0 (:mod:`irs_lib.model.gains`, the channel
model of ``System.channel_model``), so it is exact at q0 under either model. In q only the direct
distances and the reference element's distance d_ru vary. Under the far-field model that is the whole
amplitude of the UAV-IRS link (every element at d_ru); under the exact model element l is at its own
d_ru,l, and the model keeps the ratios d_ru / d_ru,l at their values at q0: the neglected second-order
amplitude term is bounded by :func:`reference_scaling_error_bound` (docs/p3_trajectory.md, "P3 on the
exact channel"). The GN-IRS and jammer-IRS vectors do not depend on q under either model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irs_lib.core.errors import ConfigError
from irs_lib.core.geometry import distance_m
from irs_lib.model.channels import los_channel
from irs_lib.model.exact import element_positions
from irs_lib.model.gains import received_amplitude
from irs_lib.model.rate import average_rate_bps_hz, slot_rates_bps_hz
from irs_lib.model.system import System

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
        d_ru(q0[n]) (metres, sqrt(rho)-scaled); None unless robust. Several jammers: (K, N), jammer k's own.
    jammer_centers_m (K, 3), jammer_radii_m (K,), jammer_powers_w (K,): several jammers only (None for one):
        every jammer gets the constructive bound (robust is True), its own d_mu,min and b4 (docs/p3_trajectory.md,
        "Several jammers").
    """

    q0_m: np.ndarray
    c1: np.ndarray
    c2: np.ndarray
    M_g: np.ndarray
    robust: bool
    has_irs: bool
    M_m: np.ndarray | None = None
    b4: np.ndarray | None = None
    jammer_centers_m: np.ndarray | None = None
    jammer_radii_m: np.ndarray | None = None
    jammer_powers_w: np.ndarray | None = None

    @property
    def n_slots(self) -> int:
        return int(self.c1.shape[0])

    @property
    def n_jammers(self) -> int:
        return 1 if self.jammer_centers_m is None else int(len(self.jammer_centers_m))

    @property
    def jammer_robust(self) -> tuple:
        """Per jammer: whether its region has a radius (its S-procedure block) or is one point (several jammers)."""
        return tuple(bool(r > 0.0) for r in self.jammer_radii_m) if self.jammer_centers_m is not None else ()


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

    Returns the :class:`FrozenModel`; at q = q0 its signal gain equals :func:`irs_lib.model.gains.signal_gain`
    exactly, and so does its jamming gain for D_m = 0 (the jammer at the centre). For D_m > 0 the
    jamming term is the constructive bound (direct plus largest reflected amplitude), which is at
    least the gain of any design sample, not the gain at the centre.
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
    if system.n_jammers > 1:
        return _frozen_several(system, uav, theta, jammer_samples_m, d_ru, c1, c2, q0, has_irs)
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


def _frozen_several(system: System, uav, theta, groups, d_ru, c1, c2, q0, has_irs) -> FrozenModel:
    """frozen_coefficients with several jammers: groups, the K jammers' (T_k, 3) design samples; each jammer's
    b4 from its own samples (the constructive bound for every jammer, a known one's sample being its centre)."""
    views = system.jammer_views()
    if groups is None or len(groups) != len(views):
        raise ConfigError(f"several jammers: frozen_coefficients needs one (T_k, 3) sample array per jammer "
                          f"({len(views)})")
    n = uav.shape[0]
    b4 = np.zeros((len(views), n))
    for k, samples in enumerate(groups):
        samples = np.asarray(samples, dtype=float)
        if samples.ndim != 2 or samples.shape[1] != 3 or samples.shape[0] == 0:
            raise ConfigError(f"jammer_samples_m[{k}] must have shape (T, 3), got {samples.shape}")
        if has_irs:
            total = received_amplitude(system, uav, theta, samples)
            direct = los_channel(samples[None, :, :], uav[:, None, :], system.rho, system.wavelength_m)
            b4[k] = np.max(np.abs(total - direct), axis=1) * d_ru
    return FrozenModel(q0_m=q0, c1=c1, c2=c2, M_g=_gram(c1, c2), robust=True, has_irs=has_irs, b4=b4,
                       jammer_centers_m=np.array([v.jammer_center_m for v in views], dtype=float),
                       jammer_radii_m=np.array([v.jammer_radius_m for v in views], dtype=float),
                       jammer_powers_w=np.array([v.jammer_power_w for v in views], dtype=float))


def several_inverse_distances(system: System, model: FrozenModel, uav: np.ndarray) -> np.ndarray:
    """1 / d_mu,min,k = 1 / (||q - c_k|| - D_k) of every jammer, (K, N), 1/m (several jammers)."""
    return np.stack([1.0 / (distance_m(uav, c) - r) for c, r in zip(model.jammer_centers_m, model.jammer_radii_m)])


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
    d_mu,min = ||q - q_c|| - D_m the distance to the closest point of the uncertainty ball. Several jammers:
    g_m is the effective gain at jammer 0's power, sum_k (p_k / p_0) (sqrt(rho)/d_mu,min,k + b4_k/d_ru)^2.
    """
    q = _check_trajectory(system, q_m, model.n_slots)
    z, z_m = _inverse_distances(system, model, q[1:])
    g0 = np.einsum("ni,nij,nj->n", z, model.M_g, z)
    if model.n_jammers > 1:                  # the effective gain at jammer 0's power: sum_k (p_k / p_0) g_k
        inv_min = several_inverse_distances(system, model, q[1:])                 # (K, N)
        g_k = (np.sqrt(system.rho) * inv_min + model.b4 * z_m[None, :, 1]) ** 2
        rel = model.jammer_powers_w / system.jammer_power_w
        return g0, np.sum(rel[:, None] * g_k, axis=0)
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


def reference_scaling_error_bound(system: System, q0_m, radius_m: float) -> np.ndarray:
    """Bound on the amplitude term the frozen model neglects under the exact channel, per slot, (N,).

    The exact frozen-phase reflected amplitude of a transmitter at slot n is sum_l C_l / d_ru,l(q), the
    model's (1 / d_ru(q)) sum_l C_l rho_l(q0) with rho_l = d_ru / d_ru,l (exact at q0). For every q with
    |q - q0[n]| <= radius_m and every element, |rho_l(q) / rho_l(q0) - 1| <= exp(eps[n]) - 1, returned, with

        eps[n] = radius_m * max_l |o_l| / d_min[n]^2,   d_min[n] = d_ru(q0[n]) - radius_m - max_l |o_l|,

    o_l = p_l - q_r: grad log rho_l = (q - q_r) / d_ru^2 - (q - p_l) / d_ru,l^2, and x / |x|^2 has gradient
    norm 1 / |x|^2, so |grad log rho_l| <= |o_l| / d_min^2 on the segment from q - q_r to q - p_l
    (docs/p3_trajectory.md). The error of the reflected amplitude is then at most that times
    (1 / d_ru(q)) sum_l |C_l| rho_l(q0). Zero under the far-field model (every rho_l = 1) and without an
    IRS; infinite where the ball reaches the array (d_min <= 0).
    """
    q0 = _check_trajectory(system, q0_m)
    n = system.n_slots
    if system.n_elements == 0 or system.channel_model == "far_field":
        return np.zeros(n)
    reach = float(np.max(distance_m(element_positions(system), system.irs_m)))
    d_min = distance_m(q0[1:], system.irs_m) - float(radius_m) - reach
    with np.errstate(divide="ignore", over="ignore"):
        eps = np.where(d_min > 0, float(radius_m) * reach / np.where(d_min > 0, d_min, 1.0) ** 2, np.inf)
        return np.expm1(eps)
