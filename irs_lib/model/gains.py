"""Cascaded channel gains g0 and g_m, eq. (9)-(10), and the link vectors of P2.

For a transmitter at position x (the GN or a jammer) and the UAV at q[n] the received amplitude is
    h_xu[n] + h_xr^H Gamma[n] h_ru[n] = sum_l conj(h_xr,l) h_ru,l[n] e^{j theta_l[n]} + h_xu[n]
                                      = w[n] @ s[n],
with the link vector w = [c(h_xr) * h_ru, h_xu] in C^{L+1} and s = [e^{j theta}, 1] (the direct
path is the last entry). The gain is |w @ s|^2 (eq. 9 for the GN, eq. 10 for the jammer).

c(h_xr) is the transmitter-IRS factor of the cascade, :func:`cascade_factor`, set by
``System.cascade_convention``: ``paper`` (the default) is the printed form h_gr^H Gamma h_ru,
c = conj(h_xr), which fixes the sign convention of the phases; ``physical`` is c = h_xr, the two
path phases add (the wave accumulates -k0 (d_xr,l + d_ru,l)). For the GN alone the phases absorb
the difference (theta_phys = theta - 2 arg h_gr: the same achievable gains, the same optimum), but
not with a jammer: it rotates each element's reflected jamming by 2 (arg h_mr,l - arg h_gr,l), which
varies with the element and the jammer's position, so it changes the relative phase of direct and
reflected jamming (docs/model.md).

Every gain uses the system's IRS channel model, ``System.channel_model``
(:mod:`irs_lib.model.channel_model`): ``far_field`` (eq. 7-8, :func:`irs_lib.model.channels.irs_channel`)
or ``exact`` (each element at its own distance, :func:`irs_lib.model.exact.exact_irs_channel`). To
compare one design under both, evaluate it on :func:`irs_lib.model.channel_model.with_channel_model`'s copy.
"""

from __future__ import annotations

import numpy as np

from irs_lib.core.errors import ConfigError
from irs_lib.model.channel_model import channel_model_of
from irs_lib.model.channels import los_channel
from irs_lib.model.jamming_samples import FactoredJamming
from irs_lib.model.system import System

CASCADE_CONVENTIONS = ("paper", "physical")


def cascade_factor(system: System, h_xr: np.ndarray) -> np.ndarray:
    """c(h_xr), the transmitter-IRS factor of each element's cascaded coefficient c_l h_ru,l e^{j theta_l}:
    conj(h_xr) for ``paper`` (eq. 9-10 as printed), h_xr for ``physical``; (..., L) -> (..., L)."""
    if system.cascade_convention == "paper":
        return np.conj(h_xr)
    if system.cascade_convention == "physical":
        return h_xr
    raise ConfigError(f"cascade_convention must be one of {', '.join(CASCADE_CONVENTIONS)}, "
                      f"got {system.cascade_convention!r}")


def phases_for_convention(system: System, theta: np.ndarray, convention: str) -> np.ndarray:
    """The phases that give, under ``convention``, the GN's gains that ``theta`` gives under the system's
    own convention: theta -/+ 2 arg h_gr (paper -> physical / physical -> paper; h_gr of the system's model).
    theta (..., L) radians -> (..., L) in [0, 2 pi). The jammer's gains differ (module docstring)."""
    if convention not in CASCADE_CONVENTIONS or system.cascade_convention not in CASCADE_CONVENTIONS:
        raise ConfigError(f"cascade_convention must be one of {', '.join(CASCADE_CONVENTIONS)}, got {convention!r}")
    sign = {("paper", "physical"): -2.0, ("physical", "paper"): 2.0}.get((system.cascade_convention, convention), 0.0)
    h_gr = channel_model_of(system).irs_channel(system.gn_m, system)
    return np.mod(np.asarray(theta, dtype=float) + sign * np.angle(h_gr), 2.0 * np.pi)


def unit_modulus_vector(theta: np.ndarray) -> np.ndarray:
    """s = [e^{j theta_1}, ..., e^{j theta_L}, 1]; theta (..., L) -> (..., L+1)."""
    theta = np.asarray(theta, dtype=float)
    ones = np.ones(theta.shape[:-1] + (1,), dtype=complex)
    return np.concatenate([np.exp(1j * theta), ones], axis=-1)


def link_vectors(system: System, uav_m: np.ndarray, tx_m: np.ndarray) -> np.ndarray:
    """Link vectors w of a transmitter towards the UAV at each slot.

    uav_m: (N, 3) UAV positions q[1..N]. tx_m: (3,) one transmitter, (M, 3) transmitters shared by
    all slots, or (N, K, 3) per-slot transmitters. Returns (N, L+1), (N, M, L+1) or (N, K, L+1).
    """
    uav = np.asarray(uav_m, dtype=float)
    tx = np.asarray(tx_m, dtype=float)
    if tx.ndim == 1:
        uav_b, tx_b = uav, tx
    elif tx.ndim == 2:
        uav_b, tx_b = uav[:, None, :], tx[None, :, :]
    elif tx.ndim == 3:
        uav_b, tx_b = uav[:, None, :], tx
    else:
        raise ConfigError(f"tx_m must have shape (3,), (M, 3) or (N, K, 3), got {tx.shape}")
    channel = channel_model_of(system).irs_channel
    direct = los_channel(tx_b, uav_b, system.rho, system.wavelength_m)
    h_ru = channel(uav_b, system)              # (N, [1,] L)
    h_xr = channel(tx_b, system)               # ([N|1], [M|K], L) or (L,)
    shape = np.broadcast_shapes(h_xr.shape, h_ru.shape)
    w = np.empty(shape[:-1] + (shape[-1] + 1,), dtype=complex)     # written in place: no concatenated copy
    np.multiply(cascade_factor(system, h_xr), h_ru, out=w[..., :-1])
    w[..., -1] = direct
    return w


class SharedTransmitters:
    """M transmitters seen from every slot, with their IRS channels computed once.

    tx_m: (M, 3) positions, metres. :meth:`amplitude` of any subset of slots costs one matrix
    product (M, L) @ (L, n) for the reflected part, so no (n, M, L) array is formed and the (M, L)
    cascade factors c(h_xr) (:func:`cascade_factor`) are not recomputed per subset.
    The IRS channel is the system's model (:func:`irs_lib.model.channel_model.channel_model_of`).
    """

    def __init__(self, system: System, tx_m: np.ndarray):
        self.system = system
        self.tx_m = np.asarray(tx_m, dtype=float)
        self.channel = channel_model_of(system).irs_channel
        self.factor = cascade_factor(system, self.channel(self.tx_m, system)) if system.n_elements else None   # (M, L)

    def __len__(self) -> int:
        return self.tx_m.shape[0]

    def amplitude(self, uav_m: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """w @ s of every transmitter at each given slot: uav_m (n, 3), theta (n, L) -> (n, M) complex."""
        s = self.system
        uav = np.asarray(uav_m, dtype=float)
        direct = los_channel(self.tx_m[None, :, :], uav[:, None, :], s.rho, s.wavelength_m)     # (n, M)
        if self.factor is None:
            return direct
        c = np.exp(1j * np.asarray(theta, dtype=float)) * self.channel(uav, s)                  # (n, L)
        return direct + (self.factor @ c.T).T

    def gain(self, uav_m: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """|w @ s|^2 of every transmitter at each given slot, (n, M), linear."""
        amp = self.amplitude(uav_m, theta)
        return amp.real**2 + amp.imag**2


def received_amplitude(system: System, uav_m: np.ndarray, theta: np.ndarray, tx_m: np.ndarray) -> np.ndarray:
    """Complex amplitude w @ s per slot (and per transmitter), same shapes as :func:`link_vectors` less the last axis.

    For many transmitters shared by all slots ((M, 3)) the reflected part is one matrix product
    (M, L) @ (L, N) (:class:`SharedTransmitters`), so no (N, M, L) array is formed.
    """
    uav = np.asarray(uav_m, dtype=float)
    tx = np.asarray(tx_m, dtype=float)
    theta = np.asarray(theta, dtype=float)
    if tx.ndim == 2:
        return SharedTransmitters(system, tx).amplitude(uav, theta)
    w = link_vectors(system, uav, tx)
    s = unit_modulus_vector(theta)
    if tx.ndim == 3:
        s = s[:, None, :]
    return np.multiply(w, s, out=w).sum(axis=-1)           # w is this call's own array


def channel_gain(system: System, uav_m: np.ndarray, theta: np.ndarray, tx_m: np.ndarray) -> np.ndarray:
    """|h_xu + h_xr^H Gamma h_ru|^2, eq. (9)-(10): gain of each slot (and transmitter), linear."""
    amp = received_amplitude(system, uav_m, theta, tx_m)
    return amp.real**2 + amp.imag**2


def signal_gain(system: System, uav_m: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """g0[n] of eq. (9); uav_m (N, 3), theta (N, L) -> (N,)."""
    return channel_gain(system, uav_m, theta, system.gn_m)


def aligned_phases(w: np.ndarray) -> np.ndarray:
    """Phases that co-phase every reflected path with the direct one: theta_l = angle(w_L) - angle(w_l).

    w: (..., L+1) link vectors -> (..., L) radians in [0, 2 pi). They maximise |w @ s|^2 exactly
    (|w @ s| = sum_l |w_l|, the coherent sum of amplitudes).
    """
    w = np.asarray(w)
    theta = np.angle(w[..., -1:]) - np.angle(w[..., :-1])
    return np.mod(theta, 2.0 * np.pi)


def factored_link_vectors(system: System, uav_m: np.ndarray, tx_m: np.ndarray, scale: float = 1.0, outer_cache=None):
    """The (N, M, L+1) link vectors of M transmitters shared by all slots, times ``scale``, in factored
    form (:class:`irs_lib.model.jamming_samples.FactoredJamming`): equal to scale * link_vectors(system, uav_m, tx_m)
    without forming the array (the system's channel model and cascade convention).

    outer_cache: an optional list that calls with the same transmitters share, so that the
    slot-independent table of outer products of B (:meth:`FactoredJamming._outer_products`, T x L^2
    entries) is computed once for all of them."""

    uav = np.asarray(uav_m, dtype=float)
    tx = np.asarray(tx_m, dtype=float)
    h_mu = los_channel(tx[None, :, :], uav[:, None, :], system.rho, system.wavelength_m)    # (N, M)
    channel = channel_model_of(system).irs_channel
    return FactoredJamming(cascade_factor(system, channel(tx, system)), channel(uav, system), h_mu, scale,
                           _outer=outer_cache)
