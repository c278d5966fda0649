"""The exact IRS channel (the spherical wave): every element at its own position, no far-field approximation.

Eq. (7)-(8) expand the path from a node to each element to first order about the reference element
(a plane wave across the array). Here each element has its own distance. Element (ix, iz), at the
0-based position l = ix * Lz + iz of every length-L vector, sits at

    p_l = q_r - d (ix, 0, iz)                                   (metres; the array spans -x and -z of q_r)

the layout whose first-order phases are eq. (8)'s (docs/model.md, "Which array the sign describes";
tests/model/test_channels.py::test_steering_phase_is_the_far_field_path_length_difference). The
channel between a node at x and element l is the line-of-sight channel of eq. (6) over that
element's own distance d_l = ||x - p_l||:

    h_xr,l = sqrt(rho) / d_l * exp(-j 2 pi d_l / lambda).

Far from the array (d_xr >> the aperture) d_l = d_xr - e . o_l + O(|o_l|^2 / d_xr), e the unit
vector from q_r to x and o_l = p_l - q_r, so h_xr,l -> eq. (7)-(8); the neglected terms are first
order in |o_l| / d_xr in the amplitude and k0 |o_l|^2 / (2 d_xr) in the phase. The elements are
isotropic (no element pattern), as in the far-field model.

:func:`exact_irs_channel` has the signature of :func:`irs_lib.model.channels.irs_channel`; the gains of
:mod:`irs_lib.model.gains` use it when ``System.channel_model`` is ``exact``;
:func:`exact_jamming_gain_upper_bound` is the constructive bound for this model.
"""

from __future__ import annotations

import numpy as np

from irs_lib.core.geometry import distance_m, hemisphere_closest_distance_m
from irs_lib.model.channels import element_indices, los_channel
from irs_lib.model.system import System


def element_offsets_m(lx: int, lz: int, spacing_m: float) -> np.ndarray:
    """o_l = p_l - q_r = -d (ix, 0, iz) of the L = lx * lz elements, (L, 3) metres; o_0 = 0 (the reference)."""
    ix, iz = element_indices(lx, lz)
    return -(spacing_m * np.stack([ix, np.zeros_like(ix), iz], axis=-1).astype(float))


def element_positions(system: System) -> np.ndarray:
    """p_l = q_r - d (ix, 0, iz) of the L elements, (L, 3) metres (empty without an IRS)."""
    if system.irs_m is None:
        return np.zeros((0, 3))
    return np.asarray(system.irs_m, dtype=float) + element_offsets_m(system.irs_lx, system.irs_lz,
                                                                     system.element_spacing_m)


def exact_irs_channel(node_m, system: System) -> np.ndarray:
    """Exact channel between a node and each IRS element, sqrt(rho)/d_l exp(-j 2 pi d_l / lambda):
    (..., 3) -> (..., L)."""
    node = np.asarray(node_m, dtype=float)
    pos = element_positions(system)
    if len(pos) == 0:
        return np.zeros(node.shape[:-1] + (0,), dtype=complex)
    return los_channel(node[..., None, :], pos, system.rho, system.wavelength_m)


def closest_element_distances_m(system: System) -> np.ndarray:
    """Lower bound on the distance from each element to any admissible jammer position, (L,) metres.

    The admissible region is the hemisphere minus the open balls of radius r_min
    (docs/admissible_region.md). For element l: at least the distance from p_l to the hemisphere, and,
    with one ball about q_r (``reference_element``), at least r_min - |p_l - q_r| (triangle inequality
    through q_r), zero where an element itself is admissible: that ball does not cover the far
    elements. With a ball about every element (``every_element``, the exact model's region) at least r_min.
    """
    pos = element_positions(system)
    d = hemisphere_closest_distance_m(pos, system.jammer_center_m, system.jammer_radius_m)
    if system.jammer_irs_min_distance_m > 0.0:
        own = 0.0 if system.jammer_exclusion == "every_element" else distance_m(pos, system.irs_m)
        d = np.maximum(d, system.jammer_irs_min_distance_m - own)
    return np.maximum(d, 0.0)


def exact_jamming_gain_upper_bound(system: System, uav_m: np.ndarray, closest_jammer_uav_m: np.ndarray) -> np.ndarray:
    """Certified upper bound on g_m[n] over all admissible jammers under the exact model, (N,).

    |h_mu + sum_l h_mr,l h_ru,l e^{j theta_l}| <= sqrt(rho)/d_mu,min[n] + sum_l rho / (d_mr,l,min ||q[n] - p_l||)
    (triangle inequality, any phases, either cascade convention), with d_mr,l,min from
    :func:`closest_element_distances_m` and d_mu,min = ``closest_jammer_uav_m`` (N,), the distance
    from the UAV to the region. Infinite when a jammer may sit on an element.
    """
    uav = np.asarray(uav_m, dtype=float)
    amp = np.sqrt(system.rho) / np.maximum(closest_jammer_uav_m, 1e-12)
    if system.n_elements:
        with np.errstate(divide="ignore"):
            inv_mr = 1.0 / closest_element_distances_m(system)                     # (L,), inf on an element
        d_ru = distance_m(uav[:, None, :], element_positions(system))               # (N, L)
        amp = amp + system.rho * np.sum(inv_mr / d_ru, axis=-1)
    return amp**2
