"""The IRS channel model as one concept: one class per model, chosen by ``System.channel_model``.

A channel model says how a node at x sees the L elements of the IRS: :meth:`ChannelModel.irs_channel`
maps positions (..., 3) metres to the channels h_xr (..., L) complex (the LoS scalar of eq. (6) times
the array's response). Every consumer takes the model from the system (:func:`channel_model_of`):
the gains and link vectors of eq. (9)-(10) (:mod:`irs_lib.model.gains`), the jamming samples of P2
(:func:`irs_lib.model.gains.factored_link_vectors`), P3's surrogates (:mod:`irs_lib.solvers.trajectory`)
and both evaluators. Two models:

- :class:`FarField` (``far_field``): eq. (7)-(8), each element's path expanded to first order about the
  reference element (a plane wave across the array): common amplitude sqrt(rho)/d_xr, steering phase.
  The paper's model and the default.
- :class:`Exact` (``exact``): the spherical wave, each element at its own distance d_l = |x - p_l|,
  amplitude sqrt(rho)/d_l and phase -2 pi d_l / lambda (:mod:`irs_lib.model.exact`).

Each model also names the admissible region it needs (:attr:`ChannelModel.exclusion`, the exclusion
balls of docs/admissible_region.md): under the far-field model the reflected jamming depends on the
jammer-IRS distance only through d_mr (one ball about q_r suffices); under the exact one it grows like
1 / d_mr,l next to every element, so the jammer is kept r_min from each. Adding a model is one subclass
registered in :data:`CHANNEL_MODELS` plus its bounds (docs/extending.md, "Adding a channel model").
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from irs_lib.core.errors import ConfigError
from irs_lib.model.channels import irs_channel
from irs_lib.model.exact import exact_irs_channel, exact_jamming_gain_upper_bound
from irs_lib.model.jammer import JammerRegion
from irs_lib.model.system import System


class ChannelModel:
    """One IRS channel model. ``name``: its parameter value (``scenario.channel_model``);
    ``exclusion``: the admissible region it needs (``reference_element`` or ``every_element``)."""

    name: str = ""
    exclusion: str = "reference_element"

    def irs_channel(self, node_m, system: System) -> np.ndarray:
        """h_xr between node(s) and each element: (..., 3) metres -> (..., L) complex."""
        raise NotImplementedError

    def jamming_gain_upper_bound(self, system: System, uav_m: np.ndarray, region: JammerRegion) -> np.ndarray:
        """Constructive upper bound on g_m[n] over every admissible jammer and any phases, (N,) linear:
        the direct and every reflected amplitude added in phase, each at its smallest distance over the
        region (the sampled evaluator's lower bound on the rate; docs/admissible_region.md)."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


class FarField(ChannelModel):
    """Eq. (7)-(8): sqrt(rho)/d_xr exp(-j 2 pi d_xr / lambda) times the UPA steering vector."""

    name = "far_field"
    exclusion = "reference_element"

    def irs_channel(self, node_m, system: System) -> np.ndarray:
        return irs_channel(node_m, system)

    def jamming_gain_upper_bound(self, system: System, uav_m: np.ndarray, region: JammerRegion) -> np.ndarray:
        """(sqrt(rho)/d_mu,min[n] + L rho / (d_mr,min d_ru[n]))^2: every element sees the jammer at d_mr,
        at least the region's closest distance to q_r."""
        uav = np.asarray(uav_m, dtype=float)
        d_mu = np.maximum(region.closest_distance_m(uav), 1e-12)
        amp = np.sqrt(system.rho) / d_mu
        if system.n_elements:
            d_ru = np.linalg.norm(uav - system.irs_m, axis=-1)
            with np.errstate(divide="ignore"):     # a region reaching the IRS (no exclusion): +inf, a valid bound
                amp = amp + system.n_elements * system.rho / (region.closest_irs_distance_m() * d_ru)
        return amp**2


class Exact(ChannelModel):
    """The spherical wave: sqrt(rho)/d_l exp(-j 2 pi d_l / lambda), d_l = |x - p_l| per element."""

    name = "exact"
    exclusion = "every_element"

    def irs_channel(self, node_m, system: System) -> np.ndarray:
        return exact_irs_channel(node_m, system)

    def jamming_gain_upper_bound(self, system: System, uav_m: np.ndarray, region: JammerRegion) -> np.ndarray:
        """Each element at its own distances (:func:`irs_lib.model.exact.exact_jamming_gain_upper_bound`)."""
        uav = np.asarray(uav_m, dtype=float)
        return exact_jamming_gain_upper_bound(system, uav, region.closest_distance_m(uav))


CHANNEL_MODELS: dict[str, ChannelModel] = {m.name: m for m in (FarField(), Exact())}
CHANNEL_MODEL_NAMES = tuple(CHANNEL_MODELS)


def channel_model_named(name: str) -> ChannelModel:
    """The model registered as ``name``; a ConfigError naming the allowed values otherwise."""
    try:
        return CHANNEL_MODELS[name]
    except KeyError:
        raise ConfigError(f"channel_model must be one of {', '.join(CHANNEL_MODEL_NAMES)}, got {name!r}") from None


def channel_model_of(system: System) -> ChannelModel:
    """The system's channel model (``System.channel_model``)."""
    return channel_model_named(system.channel_model)


def default_exclusion(channel_model: str) -> str:
    """The admissible region the model needs: its :attr:`ChannelModel.exclusion`."""
    return channel_model_named(channel_model).exclusion


def with_channel_model(system: System, channel_model: str, jammer_exclusion: str | None = None) -> System:
    """A copy of ``system`` under another channel model, on ``jammer_exclusion`` (default: the model's own
    region, :func:`default_exclusion`)."""
    exclusion = default_exclusion(channel_model) if jammer_exclusion is None else jammer_exclusion
    return replace(system, channel_model=channel_model_named(channel_model).name, jammer_exclusion=str(exclusion))
